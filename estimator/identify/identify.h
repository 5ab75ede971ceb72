#pragma once
/// Identification of the payload's thermal parameters from recorded runs (issue #7, paper
/// section 3.4): capacities c_i, node-to-node conductances g_ij (the pairs the starting model
/// connects) and air conductances g_i4, optionally the pressure exponent n of g_i4 (p / p0)^n,
/// fitted by bounded nonlinear least squares (Ceres Solver, trust region) to the node
/// temperatures of runs where T4 was measured. The model is simulated from each run's first
/// reading with the recorded heater power and the reference T4 as inputs (output error, exact
/// zero-order hold), so the fit is of what the estimator will see.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// One run's samples, evenly spaced.
struct IdentificationRun {
  std::string name;
  double period_s = 1.0;
  std::vector<double> heater_w, t4_c, pressure_kpa;  ///< inputs per sample
  std::vector<Eigen::VectorXd> node_c;               ///< outputs per sample
  /// Reference readings that were missing for a few samples and bridged linearly (by whoever
  /// built the run; identification itself needs t4_c at every sample).
  std::size_t bridged_references = 0;
};

struct IdentificationOptions {
  bool fit_pressure_exponent = true;
  /// Fit each run's initial node temperatures too (offsets from its first readings, within 1 K).
  bool fit_initial_state = true;
  double pressure_exponent = 0.317;  ///< start value, or the fixed value when not fitted
  double bound_factor = 5.0;         ///< each parameter stays within [p0 / f, p0 * f]
  int max_iterations = 100;
};

struct ParameterEstimate {
  std::string name;  ///< "c heater", "g heater-mainboard", "g4 surface", "n"
  double start = 0.0, value = 0.0;
  double sd = 0.0;  ///< one standard deviation (from the Jacobian at the solution), same unit
};

struct IdentificationResult {
  ThermalParameters parameters;
  double pressure_exponent = 0.0;
  std::vector<ParameterEstimate> estimates;
  Eigen::VectorXd fit_rmse_c;                     ///< per node, over the fitted runs
  double start_rmse_c = 0.0, final_rmse_c = 0.0;  ///< all nodes, the fitted runs
  int iterations = 0;
  std::string solver_report;  ///< Ceres's one-line summary
};

/// Fits `start`'s parameters to `runs`. Throws std::invalid_argument for runs that cannot be
/// fitted (too short, no finite reference).
IdentificationResult identifyModel(const ThermalModel& start,
                                   const std::vector<IdentificationRun>& runs,
                                   const IdentificationOptions& options = {});

/// The air as a first-order reference probe with time constant `tau_s` saw it: T_air = T_ref +
/// tau dT_ref/dt, the slope a least-squares line through five samples (two either side; fewer at
/// the ends and beside a missing reading). A probe in moving air lags by seconds; in a 1 K/s
/// ramp that is as many kelvin of input error, which biases the fit (docs/estimator.md, 7.1).
IdentificationRun withProbeLagRemoved(const IdentificationRun& run, double tau_s);

/// RMSE per node of the model simulated over a run (for validation on a held-out run).
Eigen::VectorXd simulationRmse(const ThermalParameters& parameters, double pressure_exponent,
                               const IdentificationRun& run);

}  // namespace tvac::estimator
