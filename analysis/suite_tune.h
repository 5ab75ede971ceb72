#pragma once
/// Tuning the Kalman filter on the scenario suite (docs/estimator.md, section 7.2): its noises
/// chosen to do well on every flight and fault of the suite, flown by payloads drawn around the
/// model (from the fit's uncertainty when the model carries one), not on the runs it was
/// identified on alone. In the solver-linking target (tvac_bench_identify).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "analysis/suite.h"
#include "estimator/io/model_file.h"
#include "identify/tune.h"

namespace tvac::analysis {

struct SuiteTuneOptions {
  std::vector<Scenario> scenarios = standardScenarios();
  std::vector<std::uint64_t> seeds = {1, 2};  ///< payloads drawn per scenario
  double period_s = 1.0;                      ///< the bench's frame period
  double settle_s = 300.0;
  /// J = mean over scenarios of their RMSE + worst_weight x the worst scenario's RMSE.
  double worst_weight = 0.5;
  /// The result is refused (the start kept) if any scenario gets worse by more than this, K.
  double max_worse_c = 0.3;
  /// The heat-bias noise's floor, W²/s: a random walk that reaches an unmodelled 0.5 W within
  /// 300 s at 1 sd (0.5² / 300), so that a test load or a board's heat is taken as heat, not
  /// as T4.
  double bias_noise_floor_w2_per_s = 0.25 / 300.0;
  int max_evaluations = 60;
};

struct SuiteTuneRow {
  std::string name;  ///< a scenario, or "recorded runs"
  double before_c = 0.0, after_c = 0.0;
};

struct SuiteTuneResult {
  estimator::TuneResult tune;
  std::vector<SuiteTuneRow> rows;  ///< RMSE after settling, mean over the payloads
  bool refused = false;
  std::string why;                        ///< when refused
  estimator::EstimatorSettings settings;  ///< the tuned ones, or the start when refused
  std::string payloads;                   ///< how the payloads were drawn, in words
  std::size_t flights = 0;
};

/// A payload drawn from a fit's uncertainty: each fitted capacity and conductance log-normal
/// with the fit's relative sd, the law's exponent and floor normal with theirs (within their
/// ranges); with even seeds, when the record has the form identify did not choose, that law
/// as fitted instead. Parameters the record does not name stay as they are.
estimator::ThermalParameters drawFromFit(const estimator::ThermalParameters& fitted,
                                         const estimator::FitRecord& fit, std::uint64_t seed);

/// Tunes `start` (a Kalman filter) on the suite flown by payloads drawn around `model` (from
/// `fit` when given, else ±5 % with the suite's own air laws), plus `recorded` runs if any.
SuiteTuneResult tuneOnSuite(const estimator::ThermalModel& model,
                            const std::optional<estimator::FitRecord>& fit,
                            const estimator::EstimatorSettings& start,
                            const std::vector<estimator::IdentificationRun>& recorded,
                            const SuiteTuneOptions& options,
                            const std::function<void(const std::string&)>& progress);

}  // namespace tvac::analysis
