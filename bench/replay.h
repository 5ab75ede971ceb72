#pragma once
/// Replay: the estimator run over a recorded log, scored against the reference. The same code
/// scores the offline campaign, so a replay of its logs reproduces its numbers.

#include <map>
#include <optional>
#include <string>

#include "estimator/estimator.h"
#include "estimator/metrics.h"
#include "estimator/thermal_model.h"

namespace tvac::bench {

struct ReplayOptions {
  estimator::EstimatorSettings estimator;
  double settle_s = 300.0;  ///< "after settling" metrics skip the first settle_s seconds
  std::string series_path;  ///< if set, the estimate series is written there as CSV
};

struct ReplayResult {
  std::string log_path;
  std::string test_name;  ///< from the log's metadata ("profile"), else the file name
  std::size_t samples = 0;
  std::size_t missing_samples = 0;  ///< rows missing from the log (gaps of whole periods)
  std::size_t missing_values = 0;   ///< rows with a missing node temperature or heater power
  double period_s = 0.0;
  double duration_s = 0.0;
  std::string raw_node;  ///< name of the node scored as the raw reading (the surface, T3)
  estimator::TestMetrics raw;
  estimator::TestMetrics estimate;
  std::map<int, std::string> segment_names;  ///< from the log's metadata, where present
};

/// Streams the log through the estimator; memory stays flat in the log's length. Throws
/// InputError for a malformed log (file, line, column) or unevenly spaced samples.
ReplayResult replayLog(const std::string& log_path, const estimator::ThermalModel& model,
                       const ReplayOptions& options);

/// "0.05", or "0.01,0.05,0.05,0.1" for a gain per node.
std::string formatGain(const Eigen::VectorXd& gain);

/// Parses formatGain()'s text; throws std::invalid_argument naming the bad entry.
Eigen::VectorXd parseGain(const std::string& text);

/// The node scored as the raw reading: "surface" if the model has one, else the last node.
int rawNode(const estimator::ThermalModel& model);

}  // namespace tvac::bench
