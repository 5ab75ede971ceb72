#pragma once
/// What identify and calibrate share (docs/estimator.md, section 7): the fit's record for the
/// model file, with each held-out run predicted by the fitted model and by the prior, node by
/// node, and the nodes the fit predicts worse than the prior.

#include <string>
#include <vector>

#include "estimator/io/model_file.h"
#include "identify/identify.h"

namespace tvac::analysis {

struct HeldOutCheck {
  estimator::FitRecord record;
  /// "NODE 0.107 K -> 0.393 K": held-out nodes worse than by the prior by more than 1 % (a fit
  /// at the noise floor moves the last digit either way).
  std::vector<std::string> worse;
  /// Per held-out run, per node: RMSE with the prior, with the fitted model.
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> per_run;
};

/// The record of `result` (fitted on `fit`, held out `holdout`), the prior being `prior` with its
/// own law or, without one, a power law with `prior_exponent`.
HeldOutCheck checkHeldOut(const estimator::IdentificationResult& result,
                          const estimator::ThermalParameters& prior, double prior_exponent,
                          const std::vector<estimator::IdentificationRun>& fit,
                          const std::vector<estimator::IdentificationRun>& holdout);

}  // namespace tvac::analysis
