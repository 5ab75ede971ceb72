#include "estimator/sensor_offsets.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace tvac::estimator {
namespace {

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

/// The heater's steady warming of each node per watt at an air factor f: K^-1 e_h with
/// K = L + f diag(g4) (the air at one temperature drops out: L 1 = 0).
Eigen::VectorXd heaterResponse(const ThermalParameters& p, double f) {
  const Eigen::MatrixXd k = conductanceLaplacian(p.conductance_w_per_k) +
                            Eigen::MatrixXd((f * p.air_conductance_w_per_k).asDiagonal());
  Eigen::VectorXd e = Eigen::VectorXd::Zero(k.rows());
  e[p.heater_node] = 1.0;
  return k.partialPivLu().solve(e);
}

/// Each offset shrunk toward 0 by its own uncertainty (SoakOffsets::applied_c).
Eigen::VectorXd shrunk(const Eigen::VectorXd& offset_c, const Eigen::VectorXd& sd_c) {
  Eigen::VectorXd out(offset_c.size());
  for (Eigen::Index i = 0; i < offset_c.size(); ++i) {
    const double o = offset_c[i];
    const double keep = o != 0.0 ? std::max(0.0, 1.0 - (sd_c[i] * sd_c[i]) / (o * o)) : 0.0;
    out[i] = std::clamp(o * keep, -kMaxSensorOffsetC, kMaxSensorOffsetC);
  }
  return out;
}

}  // namespace

std::string SoakOffsets::text(const ThermalModel& model) const {
  if (!measured()) return "no sensor offsets from the soak: " + problem;
  std::string out = "sensor offsets from the soak (" + fixed(span_s, 0) + " s, " +
                    std::to_string(samples) + " frames):";
  for (int i = 0; i < model.size(); ++i) {
    out += std::string(i ? "," : "") + " " + model.nodeName(i) + " " +
           (offset_c[i] >= 0.0 ? "+" : "") + fixed(offset_c[i], 3) + " +- " + fixed(sd_c[i], 3) +
           " K";
    if (applied_c[i] != offset_c[i]) {
      out += applied_c[i] == 0.0 ? " (not applied: within its noise)"
                                 : " (applied " + fixed(applied_c[i], 3) + ")";
    }
  }
  return out;
}

SoakOffsetMeter::SoakOffsetMeter(const ThermalModel& model, double pressure_exponent)
    : model_(model),
      law_(model.parameters().air_law.value_or(AirLaw{pressure_exponent, 0.0})),
      sums_(static_cast<std::size_t>(model.size())) {}

void SoakOffsetMeter::add(double t_s, double heater_w,
                          const Eigen::Ref<const Eigen::VectorXd>& node_c, double reference_c,
                          double pressure_kpa) {
  if (node_c.size() != model_.size()) {
    throw std::invalid_argument("soak offsets: " + std::to_string(node_c.size()) +
                                " readings for a model of " + std::to_string(model_.size()) +
                                " nodes");
  }
  if (std::isfinite(pressure_kpa)) last_pressure_kpa_ = pressure_kpa;
  if (!std::isfinite(reference_c) || !std::isfinite(t_s)) return;
  if (count_ == 0) t0_ = t_s;
  ++count_;
  t_last_ = t_s;
  // The heater's warming is taken off at the end, by the mean power: a heater that pulses is
  // smoothed by the nodes' capacities, so one frame's power says little about its warming.
  heater_j_ += std::isfinite(heater_w) ? heater_w : 0.0;
  pressure_sum_kpa_ += last_pressure_kpa_;
  const double t = t_s - t0_;
  for (int i = 0; i < model_.size(); ++i) {
    if (!std::isfinite(node_c[i])) continue;
    const double r = node_c[i] - reference_c;
    auto& s = sums_[static_cast<std::size_t>(i)];
    ++s.n;
    s.t += t;
    s.tt += t * t;
    s.r += r;
    s.rr += r * r;
    s.tr += t * r;
  }
}

SoakOffsets SoakOffsetMeter::result() const {
  SoakOffsets out;
  const int n = model_.size();
  out.offset_c = out.sd_c = out.applied_c = Eigen::VectorXd::Zero(n);
  out.samples = count_;
  out.span_s = count_ ? t_last_ - t0_ : 0.0;
  if (count_ < kMinFrames || out.span_s < kMinSpanS) {
    out.problem = "the soak gave " + std::to_string(count_) + " frame(s) with a reference over " +
                  fixed(out.span_s, 0) + " s; at least " + std::to_string(kMinFrames) + " over " +
                  fixed(kMinSpanS, 0) + " s are needed";
    return out;
  }
  const double frames = static_cast<double>(count_);
  const Eigen::VectorXd rise =
      (heater_j_ / frames) *
      heaterResponse(model_.parameters(), law_.factor(pressure_sum_kpa_ / frames));
  if (rise.cwiseAbs().maxCoeff() > kMaxHeaterRiseK) {
    out.problem = "the heater was at work in the soak (" + fixed(heater_j_ / frames, 3) +
                  " W on average, warming a node by " + fixed(rise.cwiseAbs().maxCoeff(), 2) +
                  " K by the model: more than an offset can be told from the model's error in "
                  "it); soak above the heater's set point";
    return out;
  }
  for (int i = 0; i < n; ++i) {
    const auto& s = sums_[static_cast<std::size_t>(i)];
    const double m = static_cast<double>(s.n);
    if (s.n < kMinFrames) {
      out.problem = model_.nodeName(i) + " was read in " + std::to_string(s.n) +
                    " frame(s) of the soak; at least " + std::to_string(kMinFrames) + " are needed";
      return out;
    }
    const double mean_r = s.r / m, mean_t = s.t / m;
    const double stt = s.tt - m * mean_t * mean_t;
    const double str = s.tr - m * mean_t * mean_r;
    const double srr = std::max(0.0, s.rr - m * mean_r * mean_r);
    const double var = srr / (m - 1.0);
    // The drift: the least-squares slope over the soak, against what noise alone would give.
    const double slope = stt > 0.0 ? str / stt : 0.0;
    const double drift = std::abs(slope) * out.span_s;
    const double resid = std::max(0.0, srr - (stt > 0.0 ? str * str / stt : 0.0)) / (m - 2.0);
    const double drift_sd = stt > 0.0 ? std::sqrt(resid / stt) * out.span_s : 0.0;
    if (drift > kMaxDriftK && drift > 4.0 * drift_sd) {
      out.problem = model_.nodeName(i) + " moved " + fixed(drift, 2) +
                    " K against the reference over the soak's " + fixed(out.span_s, 0) +
                    " s: the payload was not at the air's temperature yet; lengthen the soak";
      return out;
    }
    out.offset_c[i] = mean_r - rise[i];
    out.sd_c[i] = std::sqrt(var / m + kSoakSdK * kSoakSdK);
  }
  out.applied_c = shrunk(out.offset_c, out.sd_c);
  return out;
}

OpeningSoak::OpeningSoak(const ThermalModel& model, double pressure_exponent,
                         bool opens_with_soak) {
  if (opens_with_soak) meter_.emplace(model, pressure_exponent);
}

std::optional<SoakOffsets> OpeningSoak::take(int segment, double t_s, double heater_w,
                                             const Eigen::Ref<const Eigen::VectorXd>& node_c,
                                             double reference_c, double pressure_kpa) {
  if (!meter_ || done_) return std::nullopt;
  if (segment == 0) {
    meter_->add(t_s, heater_w, node_c, reference_c, pressure_kpa);
    return std::nullopt;
  }
  return finish();
}

std::optional<SoakOffsets> OpeningSoak::finish() {
  if (!meter_ || done_) return std::nullopt;
  done_ = true;
  return meter_->result();
}

SoakOffsets combineSoakOffsets(const std::vector<SoakOffsets>& soaks) {
  SoakOffsets out;
  std::vector<const SoakOffsets*> measured;
  for (const auto& s : soaks) {
    if (s.measured()) {
      measured.push_back(&s);
    } else {
      out.problem += (out.problem.empty() ? "" : "; ") + s.problem;
    }
  }
  if (measured.empty()) {
    if (out.problem.empty()) out.problem = "no soak";
    if (!soaks.empty()) out.offset_c = out.sd_c = out.applied_c = soaks.front().offset_c * 0.0;
    return out;
  }
  out.problem.clear();
  const auto n = measured.front()->offset_c.size();
  out.offset_c = out.sd_c = Eigen::VectorXd::Zero(n);
  constexpr double kFloor2 = SoakOffsetMeter::kSoakSdK * SoakOffsetMeter::kSoakSdK;
  for (Eigen::Index i = 0; i < n; ++i) {
    double w_sum = 0.0, wo_sum = 0.0;
    for (const auto* s : measured) {
      const double noise2 = std::max(s->sd_c[i] * s->sd_c[i] - kFloor2, 1e-12);
      w_sum += 1.0 / noise2;
      wo_sum += s->offset_c[i] / noise2;
    }
    const double mean = wo_sum / w_sum;
    double chi2 = 0.0;
    for (const auto* s : measured) {
      const double noise2 = std::max(s->sd_c[i] * s->sd_c[i] - kFloor2, 1e-12);
      chi2 += (s->offset_c[i] - mean) * (s->offset_c[i] - mean) / noise2;
    }
    const double birge2 =
        measured.size() > 1 ? std::max(1.0, chi2 / static_cast<double>(measured.size() - 1)) : 1.0;
    out.offset_c[i] = mean;
    out.sd_c[i] = std::sqrt(birge2 / w_sum + kFloor2);
  }
  out.applied_c = shrunk(out.offset_c, out.sd_c);
  for (const auto* s : measured) {
    out.samples += s->samples;
    out.span_s += s->span_s;
  }
  return out;
}

Eigen::VectorXd sensorOffsets(const ThermalModel& model) {
  const auto& o = model.parameters().sensor_offset_c;
  return o.size() == model.size() ? o : Eigen::VectorXd::Zero(model.size());
}

ThermalModel withSensorOffsets(const ThermalModel& model, const SoakOffsets& offsets) {
  auto p = model.parameters();
  p.sensor_offset_c = offsets.applied_c;
  p.sensor_offset_sd_c = offsets.sd_c;
  return ThermalModel(std::move(p));
}

OffsetCorrected::OffsetCorrected(std::unique_ptr<Estimator> inner, Eigen::VectorXd offset_c)
    : inner_(std::move(inner)) {
  setSensorOffsets(offset_c);
}

void OffsetCorrected::setSensorOffsets(const Eigen::VectorXd& offset_c) {
  if (!offset_c.allFinite()) throw std::invalid_argument("sensor offsets must be finite");
  if (offset_c.size() != offset_c_.size() && offset_c_.size() != 0) {
    throw std::invalid_argument("sensor offsets: " + std::to_string(offset_c.size()) +
                                " for an estimator of " + std::to_string(offset_c_.size()) +
                                " nodes");
  }
  const bool changed = offset_c.size() != offset_c_.size() || offset_c != offset_c_;
  offset_c_ = offset_c;
  any_ = offset_c_.size() > 0 && (offset_c_.array() != 0.0).any();
  buffer_.resize(offset_c_.size());
  const bool rerun = changed && keeping_ && !overflowed_ && !kept_.empty() && inner_->lagS() <= 0.0;
  keeping_ = overflowed_ = false;
  if (rerun) {
    // The kept frames again, from a fresh start, their readings corrected; what the estimator
    // noticed on them the first time was said then.
    inner_->reset();
    const auto n = offset_c_.size();
    const auto stride = static_cast<std::size_t>(n) + 3;
    for (std::size_t at = 0; at + stride <= kept_.size(); at += stride) {
      const double dt = kept_[at], heater = kept_[at + 1], pressure = kept_[at + 2];
      const Eigen::Map<const Eigen::VectorXd> y(kept_.data() + at + 3, n);
      const Eigen::VectorXd& in = corrected(y);
      if (std::isnan(dt)) {
        inner_->step(heater, in, pressure);
      } else {
        inner_->stepAfter(dt, heater, in, pressure);
      }
    }
    (void)inner_->takeFlags();
  }
  kept_.clear();
  kept_.shrink_to_fit();
}

void OffsetCorrected::awaitSensorOffsets() {
  keeping_ = true;
  overflowed_ = false;
  kept_.clear();
}

void OffsetCorrected::reset() {
  inner_->reset();
  kept_.clear();  // a start over: the frames before it are not run again
}

void OffsetCorrected::keep(double dt_s, double heater_w,
                           const Eigen::Ref<const Eigen::VectorXd>& node_c, double pressure_kpa) {
  if (!keeping_ || overflowed_) return;
  const auto stride = static_cast<std::size_t>(node_c.size()) + 3;
  if (kept_.size() / stride >= kMaxKeptFrames) {
    overflowed_ = true;
    kept_.clear();
    kept_.shrink_to_fit();
    return;
  }
  kept_.push_back(dt_s);
  kept_.push_back(heater_w);
  kept_.push_back(pressure_kpa);
  kept_.insert(kept_.end(), node_c.data(), node_c.data() + node_c.size());
}

const Eigen::VectorXd& OffsetCorrected::corrected(const Eigen::Ref<const Eigen::VectorXd>& node_c) {
  if (node_c.size() != offset_c_.size()) {
    throw std::invalid_argument("sensor offsets: " + std::to_string(node_c.size()) +
                                " readings for " + std::to_string(offset_c_.size()) + " offsets");
  }
  buffer_ = node_c - offset_c_;  // a NaN reading (not measured) stays NaN
  return buffer_;
}

double OffsetCorrected::step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                             double pressure_kpa) {
  keep(std::numeric_limits<double>::quiet_NaN(), heater_w, node_c, pressure_kpa);
  return any_ ? inner_->step(heater_w, corrected(node_c), pressure_kpa)
              : inner_->step(heater_w, node_c, pressure_kpa);
}

double OffsetCorrected::stepAfter(double dt_s, double heater_w,
                                  const Eigen::Ref<const Eigen::VectorXd>& node_c,
                                  double pressure_kpa) {
  keep(dt_s, heater_w, node_c, pressure_kpa);
  return any_ ? inner_->stepAfter(dt_s, heater_w, corrected(node_c), pressure_kpa)
              : inner_->stepAfter(dt_s, heater_w, node_c, pressure_kpa);
}

}  // namespace tvac::estimator
