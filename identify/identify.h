#pragma once
/// Identification of the payload's thermal parameters from recorded runs (paper section 3.4;
/// docs/estimator.md, section 7): capacities c_i, node-to-node conductances g_ij (the pairs the
/// starting model connects), air conductances g_i4 and their pressure law (AirLaw: the exponent
/// n and, in the radiative-floor form, the floor f), fitted to the node temperatures of runs
/// where T4 was measured. The model is simulated from each run's first reading with the
/// recorded heater power and the reference T4 as inputs (output error, exact zero-order hold),
/// so the fit is of what the estimator will see.
///
/// The fit is a maximum a posteriori estimate (bounded nonlinear least squares, Ceres Solver):
/// the starting model is a prior, each parameter log-normal with a stated spread, so what the
/// data do not inform stays near the prior instead of running to a bound. The data's weight is
/// their noise as the fit finds it, widened by the residuals' autocorrelation time (a model error
/// that lasts minutes is not thousands of independent readings). Both forms of the law are fitted
/// and the one the evidence favours (BIC on the effective number of samples) is kept.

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

/// Which forms of the air law identify fits.
enum class AirLawForm {
  kPower,   ///< g4 (p / p0)^n
  kFloor,   ///< g4 (f + (1 - f) (p / p0)^n)
  kChoose,  ///< both; the evidence chooses
};

struct IdentificationOptions {
  bool fit_pressure_exponent = true;
  AirLawForm law = AirLawForm::kChoose;
  /// Fit each run's initial node temperatures too (offsets from its first readings, within 1 K).
  bool fit_initial_state = true;
  /// The exponent's prior mean (the start model's own law, when it has one, comes first), or the
  /// fixed value when not fitted, and its prior spread (1 sd).
  double pressure_exponent = 0.317;
  double exponent_prior_sd = 0.15;
  /// The floor's prior mean and spread in the radiative-floor form (the start model's floor, when
  /// it has one above 0, is the mean).
  double floor_prior = 0.2, floor_prior_sd = 0.2;
  /// The capacities' and conductances' prior spread: 1 sd of their logarithm (0.3: about 30 %).
  /// 0: no prior (plain least squares, the bounds alone).
  double prior_sd_log = 0.3;
  /// Widen the data's noise for correlated residuals: sd sqrt(tau), tau their integrated
  /// autocorrelation time in samples (N readings count as N / tau).
  bool correlated_residuals = true;
  double bound_factor = 5.0;  ///< each parameter stays within [p0 / f, p0 * f]
  int max_iterations = 100;
};

struct ParameterEstimate {
  std::string name;  ///< "c heater (J/K)", "g heater-mainboard (W/K)", "g4 surface (W/K)", "n"
  double start = 0.0, value = 0.0;
  double sd = 0.0;        ///< one posterior standard deviation, same unit; NaN if not known
  double prior_sd = 0.0;  ///< the prior's, same unit (0: no prior)
  /// "at its bound" or "sd larger than its value" (the data did not pin it), else empty.
  std::string flag;
  /// This parameter's row of the posterior correlation matrix over the estimates (in the space
  /// it is fitted in: log for capacities and conductances); empty when the covariance is not
  /// known.
  std::vector<double> correlation;
};

/// One form of the air law as fitted.
struct AirLawFit {
  AirLawForm form = AirLawForm::kPower;
  AirLaw law;
  double rmse_c = 0.0;  ///< over the fitted runs, all nodes
  double bic = 0.0;     ///< N_eff ln(SS / N) + k ln(N_eff); lower is better
};

struct IdentificationResult {
  ThermalParameters parameters;  ///< with the chosen air law
  std::vector<ParameterEstimate> estimates;
  Eigen::VectorXd fit_rmse_c;                     ///< per node, over the fitted runs
  double start_rmse_c = 0.0, final_rmse_c = 0.0;  ///< all nodes, the fitted runs
  double noise_sd_c = 0.0;  ///< the data's noise as weighted (correlations included)
  /// The residuals' integrated autocorrelation time, samples (1: white).
  double autocorrelation_samples = 1.0;
  double effective_samples = 0.0;
  std::vector<AirLawFit> laws;  ///< each form fitted, the chosen one first
  std::string law_choice;       ///< which form, and why, in one line
  int iterations = 0;
  std::string solver_report;  ///< Ceres's one-line summary of the chosen fit
};

const char* airLawFormName(AirLawForm form);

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

/// The nodes as the model simulates them over a run, from its first reading (one vector per
/// sample): the fit's residuals are the readings minus these.
std::vector<Eigen::VectorXd> simulatedNodes(const ThermalParameters& parameters, const AirLaw& law,
                                            const IdentificationRun& run);

/// RMSE per node of the model simulated over a run (for validation on a held-out run).
Eigen::VectorXd simulationRmse(const ThermalParameters& parameters, const AirLaw& law,
                               const IdentificationRun& run);

}  // namespace tvac::estimator
