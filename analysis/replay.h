#pragma once
/// Replay: the estimator run over a recorded log, scored against the reference. The same code
/// scores the offline campaign, so a replay of its logs reproduces its numbers.

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimator/estimator.h"
#include "estimator/metrics.h"
#include "estimator/thermal_model.h"

namespace tvac::analysis {

struct ReplayOptions {
  estimator::EstimatorSettings estimator;
  double settle_s = 300.0;  ///< "after settling" metrics skip the first settle_s seconds
  std::string series_path;  ///< if set, the estimate series is written there as CSV
  /// 0 (auto): each step as long as the rows' time stamps are apart. Above 0: the rows are this
  /// far apart whatever their stamps say (a log whose time column is not to be trusted).
  double period_s = 0.0;
};

struct ReplayResult {
  std::string log_path;
  std::string test_name;  ///< from the log's metadata ("profile"), else the file name
  std::size_t samples = 0;
  std::size_t repeated_rows = 0;    ///< rows that repeated the row before exactly: dropped
  std::size_t missing_samples = 0;  ///< rows missing from the log (steps of 1.5 periods or more)
  std::size_t missing_values = 0;   ///< rows with a missing node temperature or heater power
  double min_step_s = 0.0, max_step_s = 0.0;  ///< the shortest and longest step between rows
  /// What the estimator noticed (a stuck sensor, a failing heater, gated readings), each with
  /// the time of the sample it was noticed at: the record's estimator events, in replay.
  std::vector<std::pair<double, std::string>> events;
  double period_s = 0.0;  ///< the estimator's nominal period (the metadata's, or the first step)
  bool period_forced = false;  ///< ReplayOptions::period_s: the stamps were not used
  double duration_s = 0.0;
  std::string raw_node;  ///< name of the node scored as the raw reading (the surface, T3)
  estimator::TestMetrics raw;
  estimator::TestMetrics estimate;
  std::map<int, std::string> segment_names;  ///< from the log's metadata, where present
};

/// The inputs an estimator gets for one sample, as the live bench gives them: one that takes
/// missing readings (the Kalman filter) gets NaN for a node that was not measured and predicts;
/// the others get that node's last value. A missing heater power is the last one reported.
class SampleFeed {
 public:
  SampleFeed(int nodes, bool takes_missing);
  /// Takes one sample's readings (NaN: missing); returns whether any value was missing.
  bool take(const double* node_c, double heater_w);
  /// A sample that never came (a gap in the log): every value missing.
  void takeNothing();
  const Eigen::VectorXd& nodes() const { return y_; }
  double heater() const { return heater_w_; }

 private:
  bool takes_missing_;
  Eigen::VectorXd y_, held_;
  double heater_w_ = 0.0;
};

/// Streams the log through the estimator, each row a step as long as it is after the one before
/// (a jittered or a changing period, a gap: steps of other lengths); memory stays flat in the
/// log's length (the smoother keeps a packed copy of the inputs). Throws InputError for a
/// malformed log (file, line, column), a log of one row, a node column without any value, or a
/// metadata sample_period_s that the rows contradict.
ReplayResult replayLog(const std::string& log_path, const estimator::ThermalModel& model,
                       const ReplayOptions& options);

/// "0.05", or "0.01,0.05,0.05,0.1" for a gain per node.
std::string formatGain(const Eigen::VectorXd& gain);

/// Parses formatGain()'s text; throws std::invalid_argument naming the bad entry.
Eigen::VectorXd parseGain(const std::string& text);

/// The node scored as the raw reading: "surface" if the model has one, else the last node.
int rawNode(const estimator::ThermalModel& model);

}  // namespace tvac::analysis
