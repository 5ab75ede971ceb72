#include "analysis/calibration.h"

#include <cmath>
#include <cstdio>

namespace tvac::analysis {

HeldOutCheck checkHeldOut(const estimator::IdentificationResult& result,
                          const estimator::ThermalParameters& prior, double prior_exponent,
                          const std::vector<estimator::IdentificationRun>& fit,
                          const std::vector<estimator::IdentificationRun>& holdout) {
  HeldOutCheck out;
  auto& record = out.record;
  for (const auto& r : fit) record.runs.push_back(r.name);
  for (const auto& r : holdout) record.holdout.push_back(r.name);
  record.law = result.law_choice;
  if (result.laws.size() > 1) record.other_law = result.laws[1].law;
  for (const auto& e : result.estimates)
    record.parameters.push_back({e.name, e.start, e.value, e.sd, e.flag, e.correlation});
  const auto nodes = static_cast<int>(prior.node_names.size());
  for (int i = 0; i < nodes; ++i)
    record.nodes.push_back(
        {prior.node_names[static_cast<std::size_t>(i)], result.fit_rmse_c[i], {}, {}});
  if (holdout.empty()) return out;
  const auto prior_law = prior.air_law.value_or(estimator::AirLaw{prior_exponent, 0.0});
  Eigen::VectorXd before = Eigen::VectorXd::Zero(nodes), after = before;
  double total = 0.0;
  for (const auto& h : holdout) {
    const auto b = estimator::simulationRmse(prior, prior_law, h);
    const auto a = estimator::simulationRmse(result.parameters, *result.parameters.air_law, h);
    out.per_run.emplace_back(b, a);
    const double w = static_cast<double>(h.node_c.size());
    before += w * b.array().square().matrix();
    after += w * a.array().square().matrix();
    total += w;
  }
  for (int i = 0; i < nodes; ++i) {
    auto& node = record.nodes[static_cast<std::size_t>(i)];
    node.prior_holdout_rmse_c = std::sqrt(before[i] / total);
    node.holdout_rmse_c = std::sqrt(after[i] / total);
    if (node.worseThanPrior()) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s %.3f K -> %.3f K", node.name.c_str(),
                    *node.prior_holdout_rmse_c, *node.holdout_rmse_c);
      out.worse.push_back(buf);
    }
  }
  return out;
}

}  // namespace tvac::analysis
