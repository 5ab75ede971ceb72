#include "bench/live_estimators.h"

#include <cmath>
#include <limits>

namespace tvac::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

LiveEstimators::LiveEstimators(const campaign::Campaign& c, bool opens_with_soak)
    : model_(c.model.model),
      soak_(c.model.model, c.estimator.kalman.pressure_exponent,
            opens_with_soak && c.estimator.soak_offsets && c.model.model.size() == 4),
      primary_{"", estimator::makeEstimator(c.estimator, c.model.model, c.payload_period_s),
               estimator::TestMetricsAccumulator(c.settle_s), kNaN},
      raw_(c.settle_s),
      clock_(c.payload_period_s) {
  for (const auto& k : c.companions) {
    companions_.push_back({k.label,
                           estimator::makeEstimator(k.settings, c.model.model, c.payload_period_s),
                           estimator::TestMetricsAccumulator(c.settle_s), kNaN});
  }
  if (soak_.active()) {
    primary_.est->awaitSensorOffsets();
    for (auto& k : companions_) k.est->awaitSensorOffsets();
  }
}

long LiveEstimators::placeFrame(const drivers::payload::Frame& f, double t_s) {
  placed_ = clock_.place(f.payload_time_ms, t_s);
  if (!have_frame_) placed_.missed = 0;
  have_frame_ = true;
  return placed_.missed;
}

double LiveEstimators::step(const drivers::payload::Frame& f, double pressure_kpa, double t_s,
                            int segment, double reference_c) {
  flags_.clear();
  const Eigen::Vector4d y(f.node_c[0], f.node_c[1], f.node_c[2], f.node_c[3]);
  if (const auto told = soak_.take(segment, t_s, f.heater_w, y, reference_c, pressure_kpa)) {
    // What the soak told, taken off from its first frame (run again), or the model's kept.
    const auto offsets = told->measured() ? told->applied_c : estimator::sensorOffsets(model_);
    primary_.est->setSensorOffsets(offsets);
    for (auto& k : companions_) k.est->setSensorOffsets(offsets);
    flags_.push_back(told->text(model_));
  }
  stepOne(primary_, y, f.heater_w, pressure_kpa);
  for (auto& k : companions_) stepOne(k, y, f.heater_w, pressure_kpa);
  last_y_ = y;
  return primary_.last;
}

double LiveEstimators::stepOne(Running& r, const Eigen::Vector4d& y, double heater_w,
                               double pressure_kpa) {
  auto& e = *r.est;
  // A restart starts the estimators again; a gap is one long step (the heater held at its last
  // reported power, as the payload's telemetry means it).
  if (placed_.missed < 0) e.reset();
  r.last = placed_.dt_s > 0.0 ? e.stepAfter(placed_.dt_s, heater_w, y, pressure_kpa)
                              : e.step(heater_w, y, pressure_kpa);
  r.sd = e.sd();
  for (const auto& flag : e.takeFlags())
    flags_.push_back(r.label.empty() ? flag : "[" + r.label + "] " + flag);
  return r.last;
}

void LiveEstimators::score(double t_s, int segment, double reference_c, double raw_c) {
  raw_.add(t_s, segment, reference_c, raw_c);
  primary_.acc.add(t_s, segment, reference_c, primary_.last);
  for (auto& k : companions_) {
    if (std::isfinite(k.last)) k.acc.add(t_s, segment, reference_c, k.last);
  }
}

std::vector<std::pair<std::string, double>> LiveEstimators::companionEstimates() const {
  std::vector<std::pair<std::string, double>> out;
  out.reserve(companions_.size());
  for (const auto& k : companions_) out.emplace_back(k.label, k.last);
  return out;
}

std::map<std::string, estimator::TestMetrics> LiveEstimators::companions() const {
  std::map<std::string, estimator::TestMetrics> out;
  for (const auto& k : companions_) out[k.label] = k.acc.result();
  return out;
}

}  // namespace tvac::bench
