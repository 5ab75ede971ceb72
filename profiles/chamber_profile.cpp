#include "profiles/chamber_profile.h"

#include <cmath>

namespace tvac::profiles {

const char* segmentKindName(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::kRamp:
      return "ramp";
    case SegmentKind::kSoak:
      return "soak";
    case SegmentKind::kGuaranteedSoak:
      return "guaranteed_soak";
    case SegmentKind::kHold:
      return "hold";
  }
  return "?";
}

double Profile::nominalDuration_s() const {
  double total = 0.0;
  for (const auto& s : segments) total += s.duration_s;
  return total;
}

ProfileRunner::ProfileRunner(const Profile& profile) : profile_(&profile) {}

double ProfileRunner::startTemperature(std::size_t i) const {
  return i == 0 ? profile_->start_temperature_c : profile_->segments[i - 1].temperature_c;
}

double ProfileRunner::startPressure(std::size_t i) const {
  return i == 0 ? profile_->start_pressure_kpa : profile_->segments[i - 1].pressure_kpa;
}

SetPoint ProfileRunner::current() const {
  const auto& segs = profile_->segments;
  SetPoint sp;
  if (segs.empty()) {
    sp.temperature_c = profile_->start_temperature_c;
    sp.pressure_kpa = profile_->start_pressure_kpa;
    sp.finished = true;
    return sp;
  }
  const std::size_t i = std::min(index_, segs.size() - 1);
  const Segment& s = segs[i];
  sp.segment = static_cast<int>(i);
  sp.finished = index_ >= segs.size() || s.kind == SegmentKind::kHold;
  sp.holding = holding_;
  if (s.kind == SegmentKind::kRamp && index_ < segs.size()) {
    const double f = s.duration_s > 0.0 ? std::min(1.0, elapsed_s_ / s.duration_s) : 1.0;
    sp.temperature_c = startTemperature(i) + f * (s.temperature_c - startTemperature(i));
    sp.pressure_kpa = startPressure(i) + f * (s.pressure_kpa - startPressure(i));
  } else {
    sp.temperature_c = s.temperature_c;
    sp.pressure_kpa = s.pressure_kpa;
  }
  return sp;
}

SetPoint ProfileRunner::advance(double dt_s, double air_temperature_c) {
  const auto& segs = profile_->segments;
  double left = dt_s;
  while (index_ < segs.size() && left > 0.0) {
    const Segment& s = segs[index_];
    if (s.kind == SegmentKind::kHold) break;
    if (s.kind == SegmentKind::kGuaranteedSoak) {
      // An unknown air temperature (NaN: no fresh reading) is not within the band.
      holding_ = !(std::abs(air_temperature_c - s.temperature_c) <= s.band_c);
      if (holding_) break;
    } else {
      holding_ = false;
    }
    const double need = s.duration_s - elapsed_s_;
    if (left < need) {
      elapsed_s_ += left;
      left = 0.0;
    } else {
      left -= need;
      ++index_;
      elapsed_s_ = 0.0;
      holding_ = false;
    }
  }
  return current();
}

std::vector<std::pair<double, SetPoint>> sampleNominal(const Profile& profile, double step_s) {
  std::vector<std::pair<double, SetPoint>> out;
  ProfileRunner runner(profile);
  const double end = profile.nominalDuration_s();
  const auto steps = static_cast<long>(std::ceil(end / step_s - 1e-9));
  SetPoint sp = runner.current();
  out.emplace_back(0.0, sp);
  double t = 0.0;
  for (long k = 1; k <= steps; ++k) {
    const double next = std::min(end, static_cast<double>(k) * step_s);
    // The air is taken to be on target, so guaranteed soaks never wait.
    sp = runner.advance(next - t, sp.temperature_c);
    t = next;
    out.emplace_back(t, sp);
  }
  return out;
}

}  // namespace tvac::profiles
