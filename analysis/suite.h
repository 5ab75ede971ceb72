#pragma once
/// The scenario suite (docs/estimator.md, section 8): flights and faults nobody tuned the
/// estimator on, run on the offline twin with payloads drawn around the estimator's model and a
/// pressure law of the air conductances that is not the estimator's, scored with fixed bounds.
///
/// Every scenario is run for each payload spread (±5 %, ±20 %), each seed and each frame period,
/// and each estimator (raw T3, the paper's DOB, the Kalman filter, the smoother) sees the very
/// same samples. The truth's pressure law is g(p) = g0 (f + (1 - f) (p / p0)^n) with f and n
/// drawn per seed from [0.2, 0.4] and [0.4, 0.6].

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/estimator.h"
#include "estimator/metrics.h"
#include "estimator/thermal_model.h"
#include "twin/twin.h"

namespace tvac::analysis {

/// What a scenario is judged on, beside the RMSE after settling.
enum class ScenarioKind {
  kTest,       ///< Test I-III: RMSE, MEAN, R², slope (and conv5 where asked)
  kFlight,     ///< RMSE only
  kStep,       ///< a +20 K step: t63, t90, the noise before it, RMSE
  kStuck,      ///< a sensor sticks: flagged in time, RMSE
  kDropouts,   ///< lost frames and a gap: every estimate finite, RMSE
  kHeaterOpen  ///< the heater fails: flagged, RMSE, never far off after settling
};

struct Scenario {
  std::string name;     ///< "Test I", "T3 stuck", ...
  std::string profile;  ///< a profile spec, "builtin:test1"
  ScenarioKind kind = ScenarioKind::kFlight;
  twin::PayloadFaults faults;
  /// Unknown heat on the mainboard: bursts of burst_w for burst_s every burst_every_s from
  /// burst_from_s (0 W: none).
  double burst_w = 0.0, burst_from_s = 0.0, burst_s = 0.0, burst_every_s = 0.0;
  double step_at_s = std::numeric_limits<double>::quiet_NaN();   ///< kStep: the step's start
  double fault_at_s = std::numeric_limits<double>::quiet_NaN();  ///< kStuck, kHeaterOpen
  /// Signed sensor biases of this size, their signs drawn from the seed (0: none).
  double sensor_bias_c = 0.0;
  bool conv5 = false;  ///< kTest: judge the convergence time too
  /// The payload's heater controller's set point, °C (NaN: the twin's default, 5 °C, which the
  /// payload never falls below in Test I; the heater-open scenario needs a heater at work).
  double heater_setpoint_c = std::numeric_limits<double>::quiet_NaN();
};

/// Issue #14's eleven scenarios (Test I-III, radiosonde, sinusoid, step, pressure cycle, T3
/// stuck, dropouts and a gap, board heat bursts, sensor biases, heater open).
std::vector<Scenario> standardScenarios();

/// What a calibration of one payload ends with: its model and, when the calibration tunes too,
/// the Kalman filter's settings (else the suite's own).
struct SuiteCalibrated {
  estimator::ThermalModel model;
  std::optional<estimator::KalmanSettings> kalman;
};

/// The suite's estimators beyond the registry's (estimator/registry.h): "raw" (the surface
/// reading), and registry rows run on another model than the nominal one: the payload's own
/// (the oracle), or the one a calibration of the payload made.
/// kLimit: the payload's own model, as kTruth, on the structure chosen for the row
/// (limitStructures).
enum class SuiteModel { kNominal, kTruth, kCalibrated, kLimit };
struct SuiteEstimator {
  std::string_view name;
  std::string_view kind;  ///< the registry row it runs ("" for the raw reading)
  SuiteModel model;
  std::string_view help;
};
/// The raw reading first, then the variants; a registry row's own name is the row on the nominal
/// model.
const std::vector<SuiteEstimator>& suiteEstimators();
/// The suite estimator `name` names (a variant, or a registry row on the nominal model); null
/// for an unknown name.
std::optional<SuiteEstimator> findSuiteEstimator(std::string_view name);
/// Every name --estimator takes.
std::string suiteEstimatorList();

/// One filter structure the "limit" estimator may choose (Kalman settings on the payload's own
/// model and law).
struct LimitStructure {
  std::string name;  ///< "ours", "plain q=0.3", ...
  estimator::KalmanSettings kalman;
};
/// The structures "limit" chooses from for each row: ours as it ships, ours without heat-bias
/// states, ours with the rate relaxing in both modes, and the plain filter (one mode, T4 close
/// to a random walk of q = 0.1 / 0.3 / 1 K^2/s, no biases, no gate), also with our heat biases
/// and gate (docs/estimator.md, section 8.10).
const std::vector<LimitStructure>& limitStructures();
/// The seeds "limit" chooses its structure on: never judged by the default table.
inline constexpr std::uint64_t kLimitFirstSeed = 1001;
inline constexpr int kLimitSeeds = 3;

/// How the "calibrated" estimator gets its model: given one payload's truth (its parameters with
/// its air law) and the twin's configuration for it, what a calibration of that payload ends with
/// (bench/suite_calibration.h: Test I and III on the twin, then identify, and optionally the
/// tune on the suite). Called once per payload.
using SuiteCalibration = std::function<SuiteCalibrated(const estimator::ThermalParameters& truth,
                                                       const twin::TwinConfig& config)>;

struct SuiteOptions {
  /// "raw" (the surface reading), any live estimator's name, "rts" (the smoother), "oracle" (the
  /// Kalman filter given each payload's own parameters and law), "calibrated" (the Kalman filter
  /// on the model `calibrate` makes for each payload).
  std::vector<std::string> estimators = {"raw", "physical", "kalman", "rts"};
  SuiteCalibration calibrate;
  /// How each payload is drawn around the model (its parameters and its air law) for a spread and
  /// a seed. Unset: every capacity and conductance uniform within ±spread, the law's floor and
  /// exponent drawn per seed (or fixed by truth_floor, truth_exponent).
  std::function<estimator::ThermalParameters(const estimator::ThermalParameters& model,
                                             double spread, std::uint64_t seed)>
      draw;
  /// The estimator the bounds judge ("kalman" if listed, else the first live one); the smoother
  /// is judged against it.
  std::string judged;
  /// The DOB's gain and the Kalman filter's noises; with soak_offsets (the default) every estimate
  /// takes the sensor offsets its flight's opening soak measured against the reference, as a
  /// campaign does: the live ones from the soak's end on, the smoother over the whole flight.
  estimator::EstimatorSettings settings;
  std::vector<double> spreads = {0.05, 0.20};
  std::vector<std::uint64_t> seeds = {1, 2, 3};
  std::vector<double> periods_s = {4.0, 1.0};
  double settle_s = 300.0;
  std::vector<Scenario> scenarios = standardScenarios();
  /// The truth's pressure law, if fixed (NaN: f and n drawn per seed).
  double truth_floor = std::numeric_limits<double>::quiet_NaN();
  double truth_exponent = std::numeric_limits<double>::quiet_NaN();
  /// If set, each run's samples and every estimator's estimate go to a CSV file in this folder
  /// (<scenario>-<spread>-seed<N>-<period>s.csv), for a closer look at a failing bound.
  std::string series_dir;
};

/// One estimator on one scenario, payload, seed and period.
struct ScenarioScore {
  std::string scenario, estimator;
  ScenarioKind kind = ScenarioKind::kFlight;
  double spread = 0.0, period_s = 0.0, floor = 0.0, exponent = 0.0;
  std::uint64_t seed = 0;
  estimator::ErrorMetrics settled;  ///< e = T4_ref - estimate, t - t0 >= settle_s
  /// The first time, s from the first 5 K move of the reference (the payload's insertion into
  /// other air), from which |e| < 5 K holds for 60 s. NaN if never.
  double conv5_s = std::numeric_limits<double>::quiet_NaN();
  double t63_s = std::numeric_limits<double>::quiet_NaN();  ///< kStep, from the step's start
  double t90_s = std::numeric_limits<double>::quiet_NaN();
  double sd_c = std::numeric_limits<double>::quiet_NaN();  ///< kStep: sd of e, 600 s before
  double max_abs_settled_c = std::numeric_limits<double>::quiet_NaN();  ///< max |e| after settling
  bool finite = true;                                                   ///< every estimate a number
  /// kStuck, kHeaterOpen: seconds from the fault to the estimator's flag of it (NaN: none).
  double flagged_after_s = std::numeric_limits<double>::quiet_NaN();
  std::size_t events = 0;  ///< estimator events in the run
  /// The estimator's own 95 % band (estimate +- 1.96 sd) after settling: the fraction of the
  /// reference inside it (NaN for an estimator without an sd). Calibrated: about 0.95.
  double band95_coverage = std::numeric_limits<double>::quiet_NaN();
};

/// One bound checked on one group of runs.
struct BoundCheck {
  std::string scenario;
  double spread = 0.0, period_s = 0.0;
  std::string what;   ///< "RMSE <= 3 K"
  std::string worst;  ///< the value it was judged on ("2.71 K (seed 3)")
  bool pass = false;
};

/// The structure "limit" chose for one row (scenario, spread, period), and each structure's mean
/// RMSE after settling on the seeds it chose on.
struct LimitChoice {
  std::string scenario;
  double spread = 0.0, period_s = 0.0;
  std::size_t chosen = 0;             ///< into limitStructures()
  std::vector<double> tuning_rmse_c;  ///< per structure, mean over kLimitSeeds seeds
};

struct SuiteResult {
  std::vector<ScenarioScore> scores;
  std::vector<BoundCheck> checks;
  std::vector<LimitChoice> limit;  ///< with "limit" among the estimators: one per row
  std::string judged;
  bool passed() const;
};

/// One flight of the suite: a scenario flown by one payload at one frame period, as the twin
/// recorded it.
struct SuiteFlight {
  const Scenario* scenario = nullptr;  ///< into the options' scenarios
  double spread = 0.0, period_s = 0.0;
  std::uint64_t seed = 0;
  estimator::ThermalParameters truth;  ///< the payload, with its air law
  std::vector<twin::TwinSample> samples;
  /// The profile starts with a soak (segment 0): where a campaign measures the sensor offsets.
  bool opens_with_soak = false;
  /// No estimate beyond the profile's chamber and a margin (estimator/envelope.h), °C.
  double envelope_min_c = std::numeric_limits<double>::quiet_NaN();
  double envelope_max_c = std::numeric_limits<double>::quiet_NaN();
};

/// Flies every scenario for each spread, period and seed (in that order) and hands each flight
/// to `sink`; `progress` hears one line per scenario and spread.
void forEachFlight(const SuiteOptions& options, const estimator::ThermalModel& model,
                   const std::function<void(const std::string&)>& progress,
                   const std::function<void(const SuiteFlight&)>& sink);

/// The RMSE after settle_s of one live estimator (settings.name) on `model` over a flight,
/// scored as the suite scores (what tuning on the suite minimises).
double flightRmse(const SuiteFlight& flight, const estimator::ThermalModel& model,
                  const estimator::EstimatorSettings& settings, double settle_s);

/// Runs the suite; `progress` hears one line per scenario and payload.
SuiteResult runSuite(const SuiteOptions& options, const estimator::ThermalModel& model,
                     const std::function<void(const std::string&)>& progress);

/// The suite's table: per scenario, spread and period, each estimator's RMSE after settling
/// (mean over seeds, worst in brackets), then the bounds that failed.
void printSuite(std::ostream& out, const SuiteResult& result, const SuiteOptions& options);

/// Every run and every check as JSON (docs/cli.md, "suite").
std::string suiteJson(const SuiteResult& result, const SuiteOptions& options);

}  // namespace tvac::analysis
