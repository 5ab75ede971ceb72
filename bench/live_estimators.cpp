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
  late_.clear();
  const Waiting frame{t_s, segment, reference_c};
  stepOne(primary_, y, f.heater_w, pressure_kpa, frame);
  for (auto& k : companions_) stepOne(k, y, f.heater_w, pressure_kpa, frame);
  last_y_ = y;
  return primary_.last;
}

void LiveEstimators::takeDue(Running& r) {
  for (const auto& due : r.est->lagged()) {
    // Oldest first, each frame once: the front of the waiting ones.
    if (r.waiting.empty()) break;
    const auto w = r.waiting.front();
    r.waiting.pop_front();
    late_.push_back({r.label, w.t_s, due.t4_c});
    if (std::isfinite(w.reference_c) && std::isfinite(due.t4_c))
      r.acc.add(w.t_s, w.segment, w.reference_c, due.t4_c);
  }
}

void LiveEstimators::finish() {
  late_.clear();
  for (auto& k : companions_) {
    if (k.est->lagS() <= 0.0) continue;
    k.est->finishLagged();
    takeDue(k);
  }
}

double LiveEstimators::stepOne(Running& r, const Eigen::Vector4d& y, double heater_w,
                               double pressure_kpa, const Waiting& frame) {
  auto& e = *r.est;
  const bool lagged = e.lagS() > 0.0;
  // A restart starts the estimators again (a lagged one gives the frames it holds theirs from
  // what there is first); a gap is one long step (the heater held at its last reported power,
  // as the payload's telemetry means it).
  if (placed_.missed < 0) {
    if (lagged) {
      e.finishLagged();
      takeDue(r);
    }
    e.reset();
  }
  if (lagged) r.waiting.push_back(frame);
  r.last = placed_.dt_s > 0.0 ? e.stepAfter(placed_.dt_s, heater_w, y, pressure_kpa)
                              : e.step(heater_w, y, pressure_kpa);
  r.sd = e.sd();
  if (lagged) takeDue(r);
  for (const auto& flag : e.takeFlags())
    flags_.push_back(r.label.empty() ? flag : "[" + r.label + "] " + flag);
  return r.last;
}

void LiveEstimators::score(double t_s, int segment, double reference_c, double raw_c) {
  raw_.add(t_s, segment, reference_c, raw_c);
  primary_.acc.add(t_s, segment, reference_c, primary_.last);
  for (auto& k : companions_) {
    // A lagged companion is scored as its estimates come due (takeDue), at their frames.
    if (k.est->lagS() <= 0.0 && std::isfinite(k.last)) k.acc.add(t_s, segment, reference_c, k.last);
  }
}

std::vector<std::pair<std::string, double>> LiveEstimators::companionEstimates() const {
  std::vector<std::pair<std::string, double>> out;
  out.reserve(companions_.size());
  for (const auto& k : companions_)
    if (k.est->lagS() <= 0.0) out.emplace_back(k.label, k.last);
  return out;
}

std::map<std::string, estimator::TestMetrics> LiveEstimators::companions() const {
  std::map<std::string, estimator::TestMetrics> out;
  for (const auto& k : companions_) out[k.label] = k.acc.result();
  return out;
}

}  // namespace tvac::bench
