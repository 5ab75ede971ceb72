#pragma once
/// Every estimator, one row each (docs/estimator.md, "The estimators"): what the campaign parser,
/// the commands' options and help, replay, the suite, tune and the reports know of one. Code asks
/// a row what an estimator is (live or offline, which settings it reads, whether it is tuned, how
/// a report re-computes it), never compares its name. A new estimator is its files and a row.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/estimator.h"
#include "estimator/settings.h"

namespace tvac::estimator {

/// Which settings an estimator reads: the observer's gain G, or the Kalman settings table
/// (estimator/settings.h).
enum class SettingsKind { kGain, kKalman };

/// How a report re-computes an estimator beside the live one.
enum class ReportMode {
  kNone,
  kReplay,   ///< streamed over the recorded samples as it would have run live
  kOffline,  ///< over the whole record at once (each estimate sees the samples after it)
};

struct EstimatorKind {
  std::string_view name;
  std::string_view help;
  SettingsKind settings;
  /// Runs frame by frame: live, in replay, in the suite. Otherwise it needs the whole record (a
  /// smoother): replay and the suite only.
  bool live;
  bool tuned;  ///< tune searches its settings (tune --suite and calibrate: the Kalman settings)
  ReportMode report;
  /// Builds one (a live one; null for an offline one).
  std::unique_ptr<Estimator> (*make)(const EstimatorKind& kind, const EstimatorSettings& settings,
                                     const ThermalModel& model, double period_s);
  /// Why these settings cannot run on `model` at `period_s` (by the [estimator] key to blame);
  /// none when they can. What make() would throw, asked first.
  std::optional<SettingProblem> (*problem)(const EstimatorSettings& settings,
                                           const ThermalModel& model, double period_s);
};

const std::vector<EstimatorKind>& estimatorKinds();
/// The row of `name`, or null.
const EstimatorKind* findEstimator(std::string_view name);
/// The row of `name`; std::invalid_argument listing the names there are (only the live ones
/// when `live` is asked, saying where the others run).
const EstimatorKind& estimatorKind(std::string_view name, bool live = false);
/// Why `name` cannot run live (unknown, or needing the whole record), in words for the user;
/// none when it can.
std::optional<std::string> liveEstimatorProblem(std::string_view name);
/// "physical, paper, kalman" (the live ones), or every name.
std::string estimatorList(bool live_only);

/// The rows other code refers to by what they are: the Kalman filter (what calibrate and
/// tune --suite tune, what the suite's oracle and calibrated estimators run) and its smoother.
inline constexpr std::string_view kKalmanFilter = "kalman";
inline constexpr std::string_view kSmoother = "rts";
inline constexpr std::string_view kLaggedFilter = "kalman-lag";
/// The settings of the Kalman filter row with its defaults.
EstimatorSettings kalmanFilterSettings();

}  // namespace tvac::estimator
