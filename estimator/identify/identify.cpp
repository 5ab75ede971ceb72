#include "estimator/identify/identify.h"

#include <ceres/ceres.h>
#include <ceres/covariance.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace tvac::estimator {
namespace {

constexpr double kReferencePressureKpa = 101.325;

/// Which entries of the parameter vector mean what.
struct Layout {
  int n = 0;
  std::vector<std::pair<int, int>> pairs;  // connected node pairs (i < j)
  bool fit_n = false;
  int initial_runs = 0;  // runs whose initial state is fitted too (n offsets each, after the rest)
  int modelSize() const { return n + static_cast<int>(pairs.size()) + n + (fit_n ? 1 : 0); }
  int size() const { return modelSize() + initial_runs * n; }
};

/// theta = log of each parameter (positivity); n itself when fitted.
ThermalParameters unpack(const Layout& lay, const ThermalParameters& base, const double* theta,
                         double& exponent, double fixed_exponent) {
  ThermalParameters p = base;
  int k = 0;
  for (int i = 0; i < lay.n; ++i) p.capacity_j_per_k[i] = std::exp(theta[k++]);
  p.conductance_w_per_k.setZero();
  for (const auto& [i, j] : lay.pairs) {
    p.conductance_w_per_k(i, j) = p.conductance_w_per_k(j, i) = std::exp(theta[k++]);
  }
  for (int i = 0; i < lay.n; ++i) p.air_conductance_w_per_k[i] = std::exp(theta[k++]);
  exponent = lay.fit_n ? theta[k] : fixed_exponent;
  return p;
}

/// Simulates the nodes from the run's first reading (plus `x0_offset`, K, when given); calls
/// out(k, x_k) for every sample.
template <typename Out>
void simulate(const ThermalParameters& p, double exponent, const IdentificationRun& run, Out out,
              const double* x0_offset = nullptr) {
  const int n = static_cast<int>(p.capacity_j_per_k.size());
  // The discrete model on a grid of the pressure factor f in steps of 0.25 % (a few dozen per
  // run), interpolated linearly between grid points: smooth in f, so the fit can move the
  // pressure exponent (a model snapped to the grid would have no slope in it).
  using Pair = std::pair<Eigen::MatrixXd, Eigen::MatrixXd>;
  std::map<long, Pair> cache;
  auto at = [&](long key) -> const Pair& {
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    const auto s = airLinkedSystem(p, static_cast<double>(key) / 400.0);  // inputs: heater, T4
    const Eigen::MatrixXd z = zeroOrderHold(s.a, s.b, run.period_s);
    return cache.emplace(key, Pair(z.leftCols(n), z.rightCols(2))).first->second;
  };
  Pair blend(Eigen::MatrixXd(n, n), Eigen::MatrixXd(n, 2));
  auto discrete = [&](double f) -> const Pair& {
    const double g = f * 400.0;
    const long lo = static_cast<long>(std::floor(g));
    const double w = g - static_cast<double>(lo);
    const Pair& a = at(lo);
    const Pair& b = at(lo + 1);
    blend.first = (1.0 - w) * a.first + w * b.first;
    blend.second = (1.0 - w) * a.second + w * b.second;
    return blend;
  };
  Eigen::VectorXd x = run.node_c[0];
  if (x0_offset)
    for (int i = 0; i < n; ++i) x[i] += x0_offset[i];
  double last_p = kReferencePressureKpa;
  for (std::size_t k = 0; k < run.node_c.size(); ++k) {
    out(k, x);
    if (std::isfinite(run.pressure_kpa[k])) last_p = run.pressure_kpa[k];
    const double f =
        exponent > 0.0 ? std::pow(std::max(last_p, 0.1) / kReferencePressureKpa, exponent) : 1.0;
    const auto& [phi, gamma] = discrete(f);
    // The heater is held over the period (it is a command); the air moves through it, so its
    // mean over the period (the two ends' average) stands in for it: no half-period lag.
    const double t4 = k + 1 < run.t4_c.size() ? 0.5 * (run.t4_c[k] + run.t4_c[k + 1]) : run.t4_c[k];
    x = phi * x + gamma * Eigen::Vector2d(run.heater_w[k], t4);
  }
}

class OutputError final : public ceres::CostFunction {
 public:
  OutputError(const Layout& lay, const ThermalParameters& base, double fixed_exponent,
              const std::vector<IdentificationRun>& runs)
      : lay_(lay), base_(base), fixed_(fixed_exponent), runs_(runs) {
    int residuals = 0;
    for (const auto& r : runs) residuals += static_cast<int>(r.node_c.size()) * lay.n;
    set_num_residuals(residuals);
    mutable_parameter_block_sizes()->push_back(lay.size());
  }

  bool Evaluate(double const* const* theta, double* residuals, double** jacobians) const override {
    if (!residualsAt(theta[0], residuals)) return false;
    if (!jacobians || !jacobians[0]) return true;
    // Central differences in theta (log-parameters: relative steps).
    const int m = num_residuals(), q = lay_.size();
    std::vector<double> t(theta[0], theta[0] + q), plus(static_cast<std::size_t>(m)),
        minus(static_cast<std::size_t>(m));
    for (int j = 0; j < q; ++j) {
      const double h = 1e-5;
      const double keep = t[static_cast<std::size_t>(j)];
      t[static_cast<std::size_t>(j)] = keep + h;
      if (!residualsAt(t.data(), plus.data())) return false;
      t[static_cast<std::size_t>(j)] = keep - h;
      if (!residualsAt(t.data(), minus.data())) return false;
      t[static_cast<std::size_t>(j)] = keep;
      for (int i = 0; i < m; ++i) {
        jacobians[0][i * q + j] =
            (plus[static_cast<std::size_t>(i)] - minus[static_cast<std::size_t>(i)]) / (2 * h);
      }
    }
    return true;
  }

  bool residualsAt(const double* theta, double* residuals) const {
    double exponent = 0.0;
    ThermalParameters p;
    try {
      p = unpack(lay_, base_, theta, exponent, fixed_);
    } catch (...) {
      return false;
    }
    int at = 0;
    for (std::size_t r = 0; r < runs_.size(); ++r) {
      const auto& run = runs_[r];
      const double* x0 =
          lay_.initial_runs ? theta + lay_.modelSize() + static_cast<int>(r) * lay_.n : nullptr;
      simulate(
          p, exponent, run,
          [&](std::size_t k, const Eigen::VectorXd& x) {
            for (int i = 0; i < lay_.n; ++i) {
              const double y = run.node_c[k][i];
              residuals[at++] = std::isfinite(y) ? y - x[i] : 0.0;
            }
          },
          x0);
    }
    return std::all_of(residuals, residuals + at, [](double v) { return std::isfinite(v); });
  }

 private:
  const Layout& lay_;
  const ThermalParameters& base_;
  double fixed_;
  const std::vector<IdentificationRun>& runs_;
};

}  // namespace

IdentificationRun withProbeLagRemoved(const IdentificationRun& run, double tau_s) {
  IdentificationRun out = run;
  if (!(tau_s > 0.0)) return out;
  const auto n = static_cast<long>(run.t4_c.size());
  for (long k = 0; k < n; ++k) {
    const double here = run.t4_c[static_cast<std::size_t>(k)];
    if (!std::isfinite(here)) continue;
    // Least-squares slope over the finite samples within two of k.
    double st = 0.0, sy = 0.0, stt = 0.0, sty = 0.0;
    int m = 0;
    for (long j = std::max(0L, k - 2); j <= std::min(n - 1, k + 2); ++j) {
      const double y = run.t4_c[static_cast<std::size_t>(j)];
      if (!std::isfinite(y)) continue;
      const double t = static_cast<double>(j - k) * run.period_s;
      st += t;
      sy += y;
      stt += t * t;
      sty += t * y;
      ++m;
    }
    const double den = m * stt - st * st;
    if (m < 2 || !(den > 0.0)) continue;
    out.t4_c[static_cast<std::size_t>(k)] = here + tau_s * (m * sty - st * sy) / den;
  }
  return out;
}

Eigen::VectorXd simulationRmse(const ThermalParameters& parameters, double pressure_exponent,
                               const IdentificationRun& run) {
  const int n = static_cast<int>(parameters.capacity_j_per_k.size());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(n);
  Eigen::VectorXi count = Eigen::VectorXi::Zero(n);
  simulate(parameters, pressure_exponent, run, [&](std::size_t k, const Eigen::VectorXd& x) {
    for (int i = 0; i < n; ++i) {
      const double y = run.node_c[k][i];
      if (!std::isfinite(y)) continue;
      sum[i] += (y - x[i]) * (y - x[i]);
      ++count[i];
    }
  });
  for (int i = 0; i < n; ++i) sum[i] = count[i] ? std::sqrt(sum[i] / count[i]) : std::nan("");
  return sum;
}

IdentificationResult identifyModel(const ThermalModel& start,
                                   const std::vector<IdentificationRun>& runs,
                                   const IdentificationOptions& options) {
  const auto& base = start.parameters();
  Layout lay;
  lay.n = start.size();
  lay.fit_n = options.fit_pressure_exponent;
  for (int i = 0; i < lay.n; ++i)
    for (int j = i + 1; j < lay.n; ++j)
      if (base.conductance_w_per_k(i, j) > 0.0) lay.pairs.push_back({i, j});
  if (runs.empty()) throw std::invalid_argument("identification needs at least one run");
  for (const auto& r : runs) {
    if (r.node_c.size() < 10) {
      throw std::invalid_argument("run '" + r.name + "' is too short to fit (" +
                                  std::to_string(r.node_c.size()) + " samples)");
    }
    for (double t4 : r.t4_c)
      if (!std::isfinite(t4)) {
        throw std::invalid_argument("run '" + r.name +
                                    "' has samples without a reference T4: identification needs "
                                    "T4 measured throughout");
      }
  }

  std::vector<double> theta;
  std::vector<ParameterEstimate> est;
  for (int i = 0; i < lay.n; ++i) {
    theta.push_back(std::log(base.capacity_j_per_k[i]));
    est.push_back(
        {"c " + base.node_names[static_cast<std::size_t>(i)] + " (J/K)", base.capacity_j_per_k[i]});
  }
  for (const auto& [i, j] : lay.pairs) {
    theta.push_back(std::log(base.conductance_w_per_k(i, j)));
    est.push_back({"g " + base.node_names[static_cast<std::size_t>(i)] + "-" +
                       base.node_names[static_cast<std::size_t>(j)] + " (W/K)",
                   base.conductance_w_per_k(i, j)});
  }
  for (int i = 0; i < lay.n; ++i) {
    theta.push_back(std::log(base.air_conductance_w_per_k[i]));
    est.push_back({"g4 " + base.node_names[static_cast<std::size_t>(i)] + " (W/K)",
                   base.air_conductance_w_per_k[i]});
  }
  if (lay.fit_n) {
    theta.push_back(options.pressure_exponent);
    est.push_back({"n (pressure exponent)", options.pressure_exponent});
  }

  // Each run's initial state: its first readings are noisy (0.1 K), and an error in the slow
  // modes (the payload's mean temperature decays with c3 / g34, over an hour) lasts the whole run;
  // left out, the fit bends the parameters to follow it. Fitted as offsets from the readings.
  if (options.fit_initial_state) {
    lay.initial_runs = static_cast<int>(runs.size());
    theta.resize(static_cast<std::size_t>(lay.size()), 0.0);
  }

  auto* cost = new OutputError(lay, base, options.pressure_exponent, runs);
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, theta.data());
  const double log_f = std::log(options.bound_factor);
  const int logs = lay.modelSize() - (lay.fit_n ? 1 : 0);
  for (int k = 0; k < logs; ++k) {
    problem.SetParameterLowerBound(theta.data(), k, theta[static_cast<std::size_t>(k)] - log_f);
    problem.SetParameterUpperBound(theta.data(), k, theta[static_cast<std::size_t>(k)] + log_f);
  }
  if (lay.fit_n) {
    problem.SetParameterLowerBound(theta.data(), logs, 0.0);
    problem.SetParameterUpperBound(theta.data(), logs, 1.5);
  }
  for (int k = lay.modelSize(); k < lay.size(); ++k) {  // initial offsets within 1 K
    problem.SetParameterLowerBound(theta.data(), k, -1.0);
    problem.SetParameterUpperBound(theta.data(), k, 1.0);
  }
  std::vector<double> r0(static_cast<std::size_t>(cost->num_residuals()));
  cost->residualsAt(theta.data(), r0.data());
  double ss0 = 0.0;
  for (double v : r0) ss0 += v * v;

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  IdentificationResult out;
  out.parameters =
      unpack(lay, base, theta.data(), out.pressure_exponent, options.pressure_exponent);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.solver_report = summary.BriefReport();
  const double m = static_cast<double>(cost->num_residuals());
  out.start_rmse_c = std::sqrt(ss0 / m);
  out.final_rmse_c = std::sqrt(2.0 * summary.final_cost / m);

  // Uncertainties: the covariance of theta at the solution, scaled by the residual variance.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{theta.data(), theta.data()}};
  std::vector<double> c(static_cast<std::size_t>(lay.size() * lay.size()), 0.0);
  const double s2 = 2.0 * summary.final_cost / std::max(1.0, m - lay.size());
  const bool have_cov =
      cov.Compute(blocks, &problem) && cov.GetCovarianceBlock(theta.data(), theta.data(), c.data());
  for (int k = 0; k < lay.modelSize(); ++k) {
    auto& e = est[static_cast<std::size_t>(k)];
    const double var = have_cov ? c[static_cast<std::size_t>(k * lay.size() + k)] * s2 : NAN;
    if (lay.fit_n && k == lay.modelSize() - 1) {
      e.value = theta[static_cast<std::size_t>(k)];
      e.sd = std::sqrt(var);
    } else {
      e.value = std::exp(theta[static_cast<std::size_t>(k)]);
      e.sd = e.value * std::sqrt(var);  // d exp(theta) = exp(theta) d theta
    }
  }
  out.estimates = est;

  // Per node over the fitted runs, from the fitted initial states.
  std::vector<double> fitted(static_cast<std::size_t>(cost->num_residuals()));
  cost->residualsAt(theta.data(), fitted.data());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(lay.n);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(lay.n);
  std::size_t at = 0;
  for (const auto& r : runs) {
    for (std::size_t k = 0; k < r.node_c.size(); ++k) {
      for (int i = 0; i < lay.n; ++i, ++at) {
        if (!std::isfinite(r.node_c[k][i])) continue;
        sum[i] += fitted[at] * fitted[at];
        count[i] += 1.0;
      }
    }
  }
  out.fit_rmse_c = (sum.array() / count.array().max(1.0)).sqrt();
  return out;
}

}  // namespace tvac::estimator
