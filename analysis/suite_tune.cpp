#include "analysis/suite_tune.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "estimator/registry.h"
#include "estimator/settings.h"

namespace tvac::analysis {
namespace {

/// The node named by `text` ("c heater (J/K)" -> "heater" after the prefix, before the unit).
int nodeNamed(const estimator::ThermalParameters& p, const std::string& name) {
  for (std::size_t i = 0; i < p.node_names.size(); ++i)
    if (p.node_names[i] == name) return static_cast<int>(i);
  return -1;
}

std::string between(const std::string& s, const std::string& prefix) {
  const auto unit = s.rfind(" (");
  if (s.rfind(prefix, 0) != 0 || unit == std::string::npos || unit < prefix.size()) return "";
  return s.substr(prefix.size(), unit - prefix.size());
}

}  // namespace

estimator::ThermalParameters drawFromFit(const estimator::ThermalParameters& fitted,
                                         const estimator::FitRecord& fit, std::uint64_t seed) {
  auto p = fitted;
  // Every second payload flies the form of the law identify did not choose (as fitted), the
  // others the chosen one drawn with its sds: the law's form is uncertain too.
  const bool other_form = fit.other_law && seed % 2 == 0;
  auto law = other_form ? *fit.other_law : p.air_law.value_or(estimator::AirLaw{});
  std::mt19937_64 rng(seed * 0x9e3779b97f4a7c15ULL + 0x2545f4914f6cdd1dULL);
  std::normal_distribution<double> normal;
  // One standard normal per parameter with an sd, then correlated as the fit's posterior is
  // (z = V sqrt(L) xi with V L V^T the correlation over those parameters) when the record has
  // its rows. The eigen-decomposition, not a Cholesky factor: a posterior with a direction the
  // runs pinned exactly (or a parameter at its bound) is only semidefinite, and a Cholesky
  // factorisation would fail there and leave the draws independent.
  std::vector<std::size_t> drawn;
  for (std::size_t k = 0; k < fit.parameters.size(); ++k) {
    const auto& q = fit.parameters[k];
    if (std::isfinite(q.sd) && q.sd > 0.0) drawn.push_back(k);
  }
  const auto m = static_cast<Eigen::Index>(drawn.size());
  Eigen::VectorXd xi(m);
  for (Eigen::Index i = 0; i < m; ++i) xi[i] = normal(rng);
  Eigen::VectorXd zs = xi;
  bool rows = m > 0;
  for (const auto k : drawn)
    rows = rows && fit.parameters[k].correlation.size() == fit.parameters.size();
  if (rows) {
    Eigen::MatrixXd r(m, m);
    for (Eigen::Index i = 0; i < m; ++i)
      for (Eigen::Index j = 0; j < m; ++j)
        r(i, j) = fit.parameters[drawn[static_cast<std::size_t>(i)]]
                      .correlation[drawn[static_cast<std::size_t>(j)]];
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (r + r.transpose()));
    if (eig.info() == Eigen::Success)
      zs = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * xi;
  }
  for (Eigen::Index d = 0; d < m; ++d) {
    const auto& q = fit.parameters[drawn[static_cast<std::size_t>(d)]];
    const double z = zs[d];
    const double rel = q.value > 0.0 ? q.sd / q.value : 0.0;
    if (q.name.rfind("n (", 0) == 0) {
      if (!other_form) law.exponent = std::clamp(law.exponent + q.sd * z, 0.0, 2.0);
    } else if (q.name.rfind("f (", 0) == 0) {
      if (!other_form) law.floor = std::clamp(law.floor + q.sd * z, 0.0, 1.0);
    } else if (const auto c = nodeNamed(p, between(q.name, "c ")); c >= 0) {
      p.capacity_j_per_k[c] *= std::exp(rel * z);
    } else if (const auto a = nodeNamed(p, between(q.name, "g4 ")); a >= 0) {
      p.air_conductance_w_per_k[a] *= std::exp(rel * z);
    } else {
      const auto pair = between(q.name, "g ");
      for (int i = 0; i < static_cast<int>(p.node_names.size()); ++i)
        for (int j = i + 1; j < static_cast<int>(p.node_names.size()); ++j)
          if (pair == p.node_names[static_cast<std::size_t>(i)] + "-" +
                          p.node_names[static_cast<std::size_t>(j)]) {
            p.conductance_w_per_k(i, j) *= std::exp(rel * z);
            p.conductance_w_per_k(j, i) = p.conductance_w_per_k(i, j);
          }
    }
  }
  p.air_law = law;
  return p;
}

SuiteTuneResult tuneOnSuite(const estimator::ThermalModel& model,
                            const std::optional<estimator::FitRecord>& fit,
                            const estimator::EstimatorSettings& start,
                            const std::vector<estimator::IdentificationRun>& recorded,
                            const SuiteTuneOptions& options,
                            const std::function<void(const std::string&)>& progress) {
  if (start.name != estimator::kKalmanFilter) {
    throw std::invalid_argument(
        "tuning on the suite is for the Kalman filter (--estimator kalman)");
  }
  SuiteTuneResult out;
  SuiteOptions suite;
  suite.scenarios = options.scenarios;
  suite.seeds = options.seeds;
  suite.periods_s = {options.period_s};
  suite.settle_s = options.settle_s;
  if (fit && !fit->parameters.empty()) {
    suite.spreads = {1.0};  // a label only: the draw is the fit's own
    suite.draw = [&](const estimator::ThermalParameters& m, double, std::uint64_t seed) {
      return drawFromFit(m, *fit, seed);
    };
    out.payloads = fit->other_law
                       ? "drawn from the fit's uncertainty (each parameter with its sd; every "
                         "second payload with the air law's other form, as fitted)"
                       : "drawn from the fit's uncertainty (each parameter with its sd)";
  } else {
    suite.spreads = {0.05};
    out.payloads = "drawn ±5 % around the model, the suite's air laws";
  }
  std::vector<SuiteFlight> flights;
  forEachFlight(suite, model, progress, [&](const SuiteFlight& f) { flights.push_back(f); });
  out.flights = flights.size();
  // Scenario names in order; a flight's scenario points into suite.scenarios.
  std::vector<std::string> names;
  for (const auto& s : suite.scenarios) names.push_back(s.name);

  // Each scenario's RMSE (mean over its payloads), then the recorded runs' J as one more row.
  auto rows = [&](const estimator::EstimatorSettings& s) {
    std::vector<double> sum(names.size(), 0.0), count(names.size(), 0.0);
    for (const auto& f : flights) {
      const auto k = static_cast<std::size_t>(f.scenario - suite.scenarios.data());
      const double r = flightRmse(f, model, s, options.settle_s);
      sum[k] += std::isfinite(r) ? r : 1e6;  // a diverged estimate is a very bad cost
      count[k] += 1.0;
    }
    for (std::size_t k = 0; k < sum.size(); ++k) sum[k] /= std::max(1.0, count[k]);
    if (!recorded.empty())
      sum.push_back(estimator::tuningCost(model, s, recorded, options.settle_s));
    return sum;
  };
  auto cost = [&](const std::vector<double>& r) {
    double mean = 0.0, worst = 0.0;
    for (double v : r) {
      mean += v;
      worst = std::max(worst, v);
    }
    return mean / static_cast<double>(r.size()) + options.worst_weight * worst;
  };

  estimator::TuneOptions t;
  t.settle_s = options.settle_s;
  t.max_evaluations = options.max_evaluations;
  t.floors = {{"bias_noise_w2_per_s", options.bias_noise_floor_w2_per_s}};
  int done = 0;
  out.tune = estimator::tuneEstimatorWith(
      start,
      [&](const estimator::EstimatorSettings& s) {
        const double j = cost(rows(s));
        if (++done % 10 == 0) {
          char line[96];
          std::snprintf(line, sizeof line, "tune: %d evaluations, J %.3f K", done, j);
          progress(line);
        }
        return j;
      },
      t);
  const auto before = rows(start), after = rows(out.tune.settings);
  for (std::size_t k = 0; k < before.size(); ++k) {
    out.rows.push_back({k < names.size() ? names[k] : "recorded runs", before[k], after[k]});
    if (after[k] > before[k] + options.max_worse_c && !out.refused) {
      char why[200];
      std::snprintf(why, sizeof why, "%s gets worse by %.2f K (%.2f -> %.2f K), more than %.1f K",
                    out.rows.back().name.c_str(), after[k] - before[k], before[k], after[k],
                    options.max_worse_c);
      out.refused = true;
      out.why = why;
    }
  }
  out.settings = out.refused ? start : out.tune.settings;
  return out;
}

}  // namespace tvac::analysis
