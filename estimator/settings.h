#pragma once
/// The estimator's numeric settings as one table (docs/campaign.md, docs/cli.md): each row is
/// the [estimator] key in a campaign, the command-line flag, its unit and range, its default
/// (read from the estimator's own defaults) and its help. The campaign parser and its writer,
/// the commands' options and help, and tune's search box read it: a new setting is one row.
/// Data only (the ranges' messages live in tvac_common): the estimator stays free of I/O.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/number_rule.h"
#include "estimator/estimator.h"

namespace tvac::estimator {

struct KalmanSetting {
  std::string_view key;   ///< in [estimator], e.g. "node_noise_k2_per_s"
  std::string_view flag;  ///< on the command line without dashes, e.g. "kf-node-noise"
  Range range;            ///< a number's; a node list's: of each node index (and the model's)
  double KalmanSettings::*field;  ///< a number; null for a list of nodes
  std::string_view help;          ///< without the default, which is added from KalmanSettings{}
  bool tuned = false;             ///< tune searches it (log-spaced within its range)
  /// Tuned only while these settings are above 0 (the mode switch rate of the two-mode filter
  /// means nothing with one mode; a time constant that starts at 0, off, stays off).
  std::vector<double KalmanSettings::*> tuned_while_positive = {};
  /// A list of the model's nodes (bias_nodes) instead of a number.
  std::vector<int> KalmanSettings::*nodes = nullptr;
  bool isNumber() const { return field != nullptr; }
};

const std::vector<KalmanSetting>& kalmanSettings();

/// A node list as written in a campaign and on the command line: "0, 1" (`separator` between).
std::string nodeListText(const std::vector<int>& nodes, std::string_view separator = ", ");

/// A setting that cannot be used, by its key in [estimator], and why.
struct SettingProblem {
  std::string key, message;
};

/// The first setting of `s` outside its row's range, a node list with a node the model (of
/// `model_nodes` nodes) lacks, or a pair that cannot go together (a manoeuvre noise without a
/// switch rate); none when all hold. The one check: the campaign parser, the commands and the
/// filter itself ask it.
std::optional<SettingProblem> kalmanSettingsProblem(const KalmanSettings& s, int model_nodes);

/// The observer gain G: its campaign key, flag and range.
inline constexpr Range kGainRange{0.0, 10.0, "W/(K s)", true};

}  // namespace tvac::estimator
