#include "bench/live_estimators.h"

#include <cmath>
#include <limits>

namespace tvac::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

LiveEstimators::LiveEstimators(const campaign::Campaign& c)
    : period_s_(c.payload_period_s),
      primary_{"", estimator::makeEstimator(c.estimator, c.model.model, c.payload_period_s),
               estimator::TestMetricsAccumulator(c.settle_s), kNaN},
      raw_(c.settle_s) {
  for (const auto& k : c.companions) {
    companions_.push_back({k.label,
                           estimator::makeEstimator(k.settings, c.model.model, c.payload_period_s),
                           estimator::TestMetricsAccumulator(c.settle_s), kNaN});
  }
}

long LiveEstimators::placeFrame(const drivers::payload::Frame& f) {
  long missed = 0;
  if (have_frame_) {
    const double periods =
        (static_cast<double>(f.payload_time_ms) - static_cast<double>(last_frame_ms_)) /
        (1000.0 * period_s_);
    const long gap = std::lround(periods);
    missed = gap <= 0 ? -1 : gap - 1;
  }
  have_frame_ = true;
  last_frame_ms_ = f.payload_time_ms;
  return missed;
}

double LiveEstimators::step(const drivers::payload::Frame& f, long missed, double pressure_kpa) {
  flags_.clear();
  const Eigen::Vector4d y(f.node_c[0], f.node_c[1], f.node_c[2], f.node_c[3]);
  stepOne(primary_, y, f.heater_w, missed, pressure_kpa);
  for (auto& k : companions_) stepOne(k, y, f.heater_w, missed, pressure_kpa);
  last_heater_w_ = f.heater_w;
  last_y_ = y;
  return primary_.last;
}

double LiveEstimators::stepOne(Running& r, const Eigen::Vector4d& y, double heater_w, long missed,
                               double pressure_kpa) {
  auto& e = *r.est;
  if (missed < 0) e.reset();
  // Keep the estimator on its time base over missed frames: nothing measured, for an estimator
  // that predicts through that (the Kalman filter); else the last measurement held. The heater
  // is taken to hold its last reported power.
  const Eigen::Vector4d missing = Eigen::Vector4d::Constant(kNaN);
  for (long k = 0; k < missed && k < 100000; ++k)
    e.step(last_heater_w_, e.takesMissingReadings() ? missing : last_y_, pressure_kpa);
  r.last = e.step(heater_w, y, pressure_kpa);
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
