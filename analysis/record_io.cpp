#include "analysis/record_io.h"

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "campaign/campaign.h"
#include "estimator/frame_clock.h"
#include "profiles/profile_file.h"

namespace tvac::analysis {
namespace {

/// Replays one run's samples through a new estimator (RunReplay); returns the sample count.
std::size_t replaySamples(const record::RecordReader& db, long run_id,
                          const estimator::ThermalModel& model,
                          const estimator::EstimatorSettings& settings,
                          const RunReplay::Visit& visit,
                          std::vector<std::pair<double, std::string>>* flags = nullptr) {
  std::size_t n = 0;
  RunReplay replay(
      model, withRunEnvelope(db, run_id, settings),
      [&](std::size_t i, double e, const record::Sample& s) {
        visit(i, e, s);
        ++n;
      },
      runOpensWithSoak(db, run_id));
  auto collect = [&] {
    if (!flags) return;
    for (auto& f : replay.takeFlags()) flags->push_back(std::move(f));
  };
  db.forEachSample(run_id, [&](const record::Sample& s) {
    replay.take(s);
    collect();
  });
  replay.finish();
  collect();
  return n;
}

}  // namespace

RunReplay::RunReplay(const estimator::ThermalModel& model,
                     const estimator::EstimatorSettings& settings, Visit visit,
                     bool opens_with_soak)
    : model_(model),
      settings_(settings),
      visit_(std::move(visit)),
      soak_(model, settings.kalman.pressure_exponent,
            opens_with_soak && settings.soak_offsets && model.size() == 4) {}

estimator::EstimatorSettings withRunEnvelope(const record::RecordReader& record, long run_id,
                                             estimator::EstimatorSettings settings) {
  if (std::isfinite(settings.envelope_min_c) || std::isfinite(settings.envelope_max_c))
    return settings;
  // What the run ran with (runs.settings_text, its [chamber]); a run recorded before the
  // envelope, or whose settings no longer read, ran and replays without one.
  const auto run = record.run(run_id, record::RecordReader::header());
  if (run.settings_text.empty()) return settings;
  try {
    const auto ran = campaign::parseRunSettings(run.settings_text, "runs.settings_text");
    settings.envelope_min_c = ran.estimator.envelope_min_c;
    settings.envelope_max_c = ran.estimator.envelope_max_c;
  } catch (const std::exception&) {
  }
  return settings;
}

bool runOpensWithSoak(const record::RecordReader& record, long run_id) {
  const auto run = record.run(run_id, record::RecordReader::header());
  if (run.profile_text.empty()) return false;
  try {
    const auto profile = profiles::parseProfile(run.profile_text, run.run.profile_spec);
    return !profile.segments.empty() &&
           profile.segments.front().kind == profiles::SegmentKind::kSoak;
  } catch (const std::exception&) {
    return false;
  }
}

void RunReplay::take(const record::Sample& s) {
  if (!est_ && !first_) {
    first_ = s;
    return;
  }
  if (!est_) {
    const double step_ms =
        static_cast<double>(s.payload_t_ms) - static_cast<double>(first_->payload_t_ms);
    const double period_s = std::max(step_ms, 1.0) / 1000.0;
    est_ = estimator::makeEstimator(settings_, model_, period_s);
    if (soak_.active()) est_->awaitSensorOffsets();
    clock_.emplace(period_s);
    step(*first_);
    first_.reset();
  }
  step(s);
}

void RunReplay::finish() {
  if (!est_ && first_) {
    est_ = estimator::makeEstimator(settings_, model_, 1.0);
    if (soak_.active()) est_->awaitSensorOffsets();
    clock_.emplace(1.0);
    step(*first_);
    first_.reset();
  }
  if (est_ && est_->lagS() > 0.0) {
    est_->finishLagged();
    visitDue();
  }
}

void RunReplay::visitDue() {
  for (const auto& due : est_->lagged()) {
    // Oldest first, each sample once: the front of the waiting ones.
    visit_(n_++, due.t4_c, waiting_.front());
    waiting_.pop_front();
  }
}

void RunReplay::step(const record::Sample& s) {
  const Eigen::Vector4d y(s.node_c[0], s.node_c[1], s.node_c[2], s.node_c[3]);
  const auto placed = clock_->place(s.payload_t_ms, s.t_s);
  const bool lagged = est_->lagS() > 0.0;
  if (placed.missed < 0) {
    if (lagged) {  // a payload restart: the window's samples from what there is, then anew
      est_->finishLagged();
      visitDue();
    }
    est_->reset();
  }
  last_dt_ = placed.dt_s;
  if (lagged) waiting_.push_back(s);
  if (const auto told =
          soak_.take(s.segment, s.t_s, s.heater_w, y, s.reference_c, s.pressure_kpa)) {
    est_->setSensorOffsets(told->measured() ? told->applied_c : estimator::sensorOffsets(model_));
    flags_.emplace_back(s.t_s, told->text(model_));
  }
  // NaN pressure before the gauge's first reading, as live.
  const double t4 = placed.dt_s > 0.0 ? est_->stepAfter(placed.dt_s, s.heater_w, y, s.pressure_kpa)
                                      : est_->step(s.heater_w, y, s.pressure_kpa);
  for (auto& f : est_->takeFlags()) flags_.emplace_back(s.t_s, std::move(f));
  if (lagged) {
    visitDue();
    return;
  }
  visit_(n_++, t4, s);
}

std::vector<std::pair<double, std::string>> RunReplay::takeFlags() {
  return std::exchange(flags_, {});
}

std::vector<long> recordedRuns(const std::string& db_path) {
  const record::RecordReader db(db_path);
  std::vector<long> out;
  for (const auto& r : db.runs()) out.push_back(static_cast<long>(r.id));
  return out;
}

std::vector<RecordReplay> replayRecord(const std::string& db_path,
                                       const estimator::ThermalModel& model,
                                       const estimator::EstimatorSettings& settings, long run_id) {
  const record::RecordReader db(db_path);
  std::vector<RecordReplay> out;
  for (const auto& run : db.runs()) {
    if (run_id > 0 && run.id != run_id) continue;
    RecordReplay r;
    r.run_id = static_cast<long>(run.id);
    r.profile = run.profile;
    r.state = run.state;
    estimator::ErrorAccumulator recorded, replayed;
    r.samples = replaySamples(
        db, r.run_id, model, settings,
        [&](std::size_t, double e, const record::Sample& s) {
          if (std::isnan(s.reference_c)) return;
          recorded.add(s.reference_c, s.estimate_c);
          replayed.add(s.reference_c, e);
          r.max_abs_difference_c = std::max(r.max_abs_difference_c, std::abs(e - s.estimate_c));
        },
        &r.events);
    r.recorded = recorded.result();
    r.replayed = replayed.result();
    out.push_back(r);
  }
  return out;
}

std::vector<double> replayRunEstimate(const record::RecordReader& db, long run_id,
                                      const estimator::ThermalModel& model,
                                      const estimator::EstimatorSettings& settings) {
  std::vector<double> out;
  replaySamples(db, run_id, model, settings, [&](std::size_t i, double e, const record::Sample&) {
    if (out.size() <= i) out.resize(i + 1, std::numeric_limits<double>::quiet_NaN());
    out[i] = e;
  });
  return out;
}

std::vector<double> replayRunEstimate(const std::string& db_path, long run_id,
                                      const estimator::ThermalModel& model,
                                      const estimator::EstimatorSettings& settings) {
  return replayRunEstimate(record::RecordReader(db_path), run_id, model, settings);
}

RunSeries loadRunSeries(const record::RecordReader& db, long run_id) {
  RunSeries s;
  db.forEachSample(run_id, [&](const record::Sample& x) {
    s.t.push_back(x.t_s);
    s.segment.push_back(x.segment);
    for (int i = 0; i < 4; ++i) s.nodes[static_cast<std::size_t>(i)].push_back(x.node_c[i]);
    s.raw.push_back(x.node_c[3]);
    s.heater.push_back(x.heater_w);
    s.reference.push_back(x.reference_c);
    s.pressure.push_back(x.pressure_kpa);
    s.estimate.push_back(x.estimate_c);
    s.estimate_sd.push_back(x.estimate_sd_c);
    s.air.push_back(x.air_c);
    s.air_setpoint.push_back(x.air_setpoint_c);
  });
  // Companions by sample time, both in sample order.
  for (const auto& [label, values] : db.companionEstimates(run_id)) {
    auto& v = s.companions[label];
    v.assign(s.t.size(), std::numeric_limits<double>::quiet_NaN());
    std::size_t k = 0;
    for (const auto& [t, e] : values) {
      while (k < s.t.size() && s.t[k] < t) ++k;
      if (k < s.t.size() && s.t[k] == t) v[k] = e;
    }
  }
  return s;
}

RunSeries loadRunSeries(const std::string& db_path, long run_id) {
  return loadRunSeries(record::RecordReader(db_path), run_id);
}

}  // namespace tvac::analysis
