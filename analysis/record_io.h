#pragma once
/// Recorded runs through the estimator again (replay), and a run's series for review; through the
/// record's typed reader (record/reader.h), never SQL.

#include <array>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimator/estimator.h"
#include "estimator/frame_clock.h"
#include "estimator/metrics.h"
#include "estimator/sensor_offsets.h"
#include "estimator/thermal_model.h"
#include "record/reader.h"

namespace tvac::analysis {

struct RecordReplay {
  long run_id = 0;
  std::string profile, state;
  std::size_t samples = 0;
  estimator::ErrorMetrics recorded;   ///< the live estimate against the reference
  estimator::ErrorMetrics replayed;   ///< the replayed estimate against the reference
  double max_abs_difference_c = 0.0;  ///< largest |replayed - recorded| over the run
  /// What the replayed estimator noticed (its events, as the record's), by sample time.
  std::vector<std::pair<double, std::string>> events;
};

/// A recorded run's samples through a new estimator, fed one by one (a reader's pass may do
/// other work beside it): placed on the bench's time as live (estimator::FrameClock over the
/// payload's stamps and the samples' bench times), so a replay gives the live estimate again.
/// The estimator's nominal period is the stamps' first step, so the first sample is visited at
/// the second; `visit(index, estimate, sample)` hears every sample once, in order. A lagged
/// estimator's (kalman-lag) estimate of a sample is visited with that sample once it comes due,
/// lag_s later; finish() gives the rest theirs.
class RunReplay {
 public:
  using Visit = std::function<void(std::size_t, double, const record::Sample&)>;
  /// `opens_with_soak`: the run's profile starts with a soak (runOpensWithSoak), where the
  /// sensors' offsets are measured as live (with settings.soak_offsets).
  RunReplay(const estimator::ThermalModel& model, const estimator::EstimatorSettings& settings,
            Visit visit, bool opens_with_soak = false);
  void take(const record::Sample& s);
  /// Visits a run's only sample (a run of one is stepped at the end).
  void finish();
  /// What the estimator noticed since the last call, by sample time.
  std::vector<std::pair<double, std::string>> takeFlags();
  /// The step the clock gave the sample just visited (0 for the first and after a restart).
  double lastStep() const { return last_dt_; }

 private:
  void step(const record::Sample& s);
  const estimator::ThermalModel& model_;
  estimator::EstimatorSettings settings_;
  Visit visit_;
  std::unique_ptr<estimator::Estimator> est_;
  estimator::OpeningSoak soak_;
  std::optional<estimator::FrameClock> clock_;
  std::optional<record::Sample> first_;
  std::deque<record::Sample> waiting_;  // a lagged estimator's samples without an estimate yet
  /// Visits the lagged estimates that came due (with their samples from waiting_).
  void visitDue();
  std::size_t n_ = 0;
  double last_dt_ = 0.0;
  std::vector<std::pair<double, std::string>> flags_;
};

/// `settings` with the envelope the run's estimators had (its recorded settings' [chamber] range
/// and the margin, estimator/envelope.h), unless they have one; as they are for a run recorded
/// before the envelope.
estimator::EstimatorSettings withRunEnvelope(const record::RecordReader& record, long run_id,
                                             estimator::EstimatorSettings settings);

/// Whether run `run_id`'s profile, as the record keeps it, opens with a soak (false when the
/// record keeps no profile text or it no longer reads).
bool runOpensWithSoak(const record::RecordReader& record, long run_id);

/// Re-runs the estimator over each recorded run (all runs, or `run_id` if > 0).
std::vector<RecordReplay> replayRecord(const std::string& db_path,
                                       const estimator::ThermalModel& model,
                                       const estimator::EstimatorSettings& settings,
                                       long run_id = 0);

/// The replayed estimate of one run, one value per recorded sample (record order).
std::vector<double> replayRunEstimate(const record::RecordReader& record, long run_id,
                                      const estimator::ThermalModel& model,
                                      const estimator::EstimatorSettings& settings);
std::vector<double> replayRunEstimate(const std::string& db_path, long run_id,
                                      const estimator::ThermalModel& model,
                                      const estimator::EstimatorSettings& settings);

/// A run's recorded series in full (for review; NaN where nothing was recorded).
struct RunSeries {
  std::vector<double> t, reference, raw, estimate, pressure, heater;
  std::vector<double> estimate_sd;        ///< the estimate's recorded sd (NaN: none; schema 8 on)
  std::vector<double> air, air_setpoint;  ///< the chamber's air and its working set point
  std::array<std::vector<double>, 4> nodes;
  std::vector<int> segment;
  /// Each companion estimator's recorded estimate by label, one value per sample of t (NaN
  /// where it has none).
  std::map<std::string, std::vector<double>> companions;
};
RunSeries loadRunSeries(const record::RecordReader& record, long run_id);
RunSeries loadRunSeries(const std::string& db_path, long run_id);

/// The ids of every run in a record, in order.
std::vector<long> recordedRuns(const std::string& db_path);

}  // namespace tvac::analysis
