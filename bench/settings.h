#pragma once
/// The estimator's numeric settings as one table (docs/campaign.md, docs/cli.md): each row is
/// the [estimator] key in a campaign, the command-line flag, its unit and range, its default
/// (read from the estimator's own defaults) and its help. The campaign parser, the commands'
/// options and help, and tune's search box read it: a new setting is one row.

#include <string>
#include <string_view>
#include <vector>

#include "common/number_rule.h"
#include "estimator/estimator.h"

namespace tvac::bench {

struct KalmanSetting {
  std::string_view key;   ///< in [estimator], e.g. "node_noise_k2_per_s"
  std::string_view flag;  ///< on the command line without dashes, e.g. "kf-node-noise"
  Range range;
  double estimator::KalmanSettings::*field;
  std::string_view help;  ///< without the default, which is added from KalmanSettings{}
  bool tuned = false;     ///< tune searches it (log-spaced within its range)
};

const std::vector<KalmanSetting>& kalmanSettings();

/// The observer gain G: its campaign key, flag and range.
inline constexpr Range kGainRange{0.0, 10.0, "W/(K s)", true};

/// "kalman: node process noise, K^2/s (default 4e-07)".
std::string helpText(const KalmanSetting& s);

}  // namespace tvac::bench
