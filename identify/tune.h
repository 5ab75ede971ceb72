#pragma once
/// Tuning an estimator's gains on recorded runs (issue #7, paper section 3.2): the observer gain
/// G of the paper's DOB, or the Kalman filter's three process noises, chosen to minimise the cost
///
///     J = mean over runs of the RMSE of (T4 reference - estimate), samples from settle_s on,
///
/// by NLopt's BOBYQA (bounded, derivative-free: J is the output of a whole replay, whose
/// numerical gradient SLSQP would need at 2 x parameters replays per step and would get noisy
/// from the sensors' quantisation) over the logarithms of the gains within stated bounds. The
/// result is never worse than the start: the start is evaluated and kept if nothing beats it.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "estimator/estimator.h"
#include "identify/identify.h"

namespace tvac::estimator {

struct TuneOptions {
  double settle_s = 300.0;
  int max_evaluations = 200;
  double bound_decades = 3.0;  ///< each gain within [start / 10^d, start * 10^d]
  /// Physical floors of tuned settings, by key, above their ranges' minimum (e.g. the heat-bias
  /// noise a 0.5 W step needs). A start below its floor starts at the floor.
  std::vector<std::pair<std::string, double>> floors;
};

struct TuneResult {
  EstimatorSettings settings;  ///< the tuned settings
  std::vector<std::string> names;
  std::vector<double> start, value;  ///< the tuned gains, start and end
  double start_cost_c = 0.0, cost_c = 0.0;
  int evaluations = 0;
  std::vector<std::string> raised;  ///< settings whose start was below their floor
};

/// The cost a tune minimises, of one candidate's settings.
using TuneCost = std::function<double(const EstimatorSettings&)>;

/// Tunes `start` against any cost (the suite's, bench/suite_tune.h); as tuneEstimator.
TuneResult tuneEstimatorWith(const EstimatorSettings& start, const TuneCost& cost,
                             const TuneOptions& options = {});

/// The cost J of `settings` on `runs`.
double tuningCost(const ThermalModel& model, const EstimatorSettings& settings,
                  const std::vector<IdentificationRun>& runs, double settle_s);

/// Tunes `start` (its name says what: "physical"/"paper" tune G, "kalman" its noises).
TuneResult tuneEstimator(const ThermalModel& model, const EstimatorSettings& start,
                         const std::vector<IdentificationRun>& runs,
                         const TuneOptions& options = {});

}  // namespace tvac::estimator
