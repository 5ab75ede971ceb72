#pragma once
/// Recorded runs through the estimator again (replay), and a run's series for review; through the
/// record's typed reader (record/reader.h), never SQL.

#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "estimator/estimator.h"
#include "estimator/metrics.h"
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
