#include "identify/identify.h"

#include <ceres/ceres.h>
#include <ceres/covariance.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

namespace tvac::estimator {
namespace {

/// Which entries of the parameter vector mean what.
struct Layout {
  int n = 0;
  std::vector<std::pair<int, int>> pairs;  // connected node pairs (i < j)
  bool fit_n = false, fit_floor = false;
  int initial_runs = 0;  // runs whose initial state is fitted too (n offsets each, after the rest)
  int logs() const { return n + static_cast<int>(pairs.size()) + n; }
  int modelSize() const { return logs() + (fit_n ? 1 : 0) + (fit_floor ? 1 : 0); }
  int size() const { return modelSize() + initial_runs * n; }
};

/// theta = log of each capacity and conductance (positivity), then n and f themselves when
/// fitted; `fixed` gives the law's parts that are not.
ThermalParameters unpack(const Layout& lay, const ThermalParameters& base, const double* theta,
                         const AirLaw& fixed) {
  ThermalParameters p = base;
  int k = 0;
  for (int i = 0; i < lay.n; ++i) p.capacity_j_per_k[i] = std::exp(theta[k++]);
  p.conductance_w_per_k.setZero();
  for (const auto& [i, j] : lay.pairs) {
    p.conductance_w_per_k(i, j) = p.conductance_w_per_k(j, i) = std::exp(theta[k++]);
  }
  for (int i = 0; i < lay.n; ++i) p.air_conductance_w_per_k[i] = std::exp(theta[k++]);
  AirLaw law = fixed;
  if (lay.fit_n) law.exponent = theta[k++];
  if (lay.fit_floor) law.floor = theta[k++];
  p.air_law = law;
  return p;
}

/// Simulates the nodes from the run's first reading (plus `x0_offset`, K, when given); calls
/// out(k, x_k) for every sample.
/// The air law's factor at each sample of a run (the last finite pressure held over a missing
/// one).
std::vector<double> airFactors(const AirLaw& law, const IdentificationRun& run) {
  std::vector<double> f(run.node_c.size());
  double last_p = AirLaw::kReferencePressureKpa;
  double last_f = law.factor(last_p);
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (std::isfinite(run.pressure_kpa[k]) && run.pressure_kpa[k] != last_p) {
      last_p = run.pressure_kpa[k];
      last_f = law.factor(last_p);
    }
    f[k] = last_f;
  }
  return f;
}

/// The grid of the pressure factor the discrete models are computed on: steps of 1 %.
constexpr double kFactorGrid = 100.0;

/// simulate() for N nodes known at compile time (Eigen's fixed-size matrices: no loops over a
/// runtime size in the inner step), or Eigen::Dynamic.
template <int N, typename Out>
void simulateSized(const ThermalParameters& p, const std::vector<double>& factors,
                   const IdentificationRun& run, Out& out, const double* x0_offset) {
  const int n = static_cast<int>(p.capacity_j_per_k.size());
  using Phi = Eigen::Matrix<double, N, N>;
  using Gamma = Eigen::Matrix<double, N, 2>;
  using State = Eigen::Matrix<double, N, 1>;
  // The discrete model on a grid of the pressure factor f in steps of 1 % (a few dozen per run),
  // interpolated linearly between grid points: smooth in f, so the fit can move the pressure law
  // (a model snapped to the grid would have no slope in it). The discrete model is nearly linear
  // in f over a step (its curvature is of order (T g4 / c)^2, 1e-7 at 1 s), so the interpolation
  // error is far below the sensors' resolution.
  using Pair = std::pair<Phi, Gamma>;
  std::map<long, Pair> cache;
  auto at = [&](long key) -> const Pair& {
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    const auto s = airLinkedSystem(p, static_cast<double>(key) / kFactorGrid);  // heater, T4
    const Eigen::MatrixXd z = zeroOrderHold(s.a, s.b, run.period_s);
    return cache.emplace(key, Pair(z.leftCols(n), z.rightCols(2))).first->second;
  };
  Pair blend(Phi::Zero(n, n), Gamma::Zero(n, 2));
  long blended_lo = -1;
  double blended_w = -1.0;
  const Pair* lo_pair = nullptr;
  const Pair* hi_pair = nullptr;
  auto discrete = [&](double f) -> const Pair& {
    const double g = f * kFactorGrid;
    const long lo = static_cast<long>(std::floor(g));
    const double w = g - static_cast<double>(lo);
    if (lo == blended_lo && w == blended_w) return blend;  // the pressure held: same model
    if (lo != blended_lo) {
      lo_pair = &at(lo);
      hi_pair = &at(lo + 1);
    }
    blend.first = (1.0 - w) * lo_pair->first + w * hi_pair->first;
    blend.second = (1.0 - w) * lo_pair->second + w * hi_pair->second;
    blended_lo = lo;
    blended_w = w;
    return blend;
  };
  State x = run.node_c[0];
  State next = State::Zero(n);
  if (x0_offset)
    for (int i = 0; i < n; ++i) x[i] += x0_offset[i];
  for (std::size_t k = 0; k < run.node_c.size(); ++k) {
    out(k, x);
    const auto& [phi, gamma] = discrete(factors[k]);
    // The heater is held over the period (it is a command); the air moves through it, so its
    // mean over the period (the two ends' average) stands in for it: no half-period lag.
    const double t4 = k + 1 < run.t4_c.size() ? 0.5 * (run.t4_c[k] + run.t4_c[k + 1]) : run.t4_c[k];
    next.noalias() = phi * x;
    next.noalias() += gamma.col(0) * run.heater_w[k];
    next.noalias() += gamma.col(1) * t4;
    x = next;
  }
}

template <typename Out>
void simulate(const ThermalParameters& p, const std::vector<double>& factors,
              const IdentificationRun& run, Out out, const double* x0_offset = nullptr) {
  if (p.capacity_j_per_k.size() == 4) {
    simulateSized<4>(p, factors, run, out, x0_offset);  // the payload of the paper
  } else {
    simulateSized<Eigen::Dynamic>(p, factors, run, out, x0_offset);
  }
}

/// The prior as residuals: (theta_k - mu_k) / s_k for each model parameter with a spread.
class PriorResiduals final : public ceres::CostFunction {
 public:
  PriorResiduals(std::vector<double> mean, std::vector<double> sd, int block)
      : mean_(std::move(mean)), sd_(std::move(sd)), block_(block) {
    set_num_residuals(static_cast<int>(mean_.size()));
    mutable_parameter_block_sizes()->push_back(block);
  }
  bool Evaluate(double const* const* theta, double* residuals, double** jacobians) const override {
    const int m = num_residuals();
    for (int k = 0; k < m; ++k) residuals[k] = (theta[0][k] - mean_[k]) / sd_[k];
    if (jacobians && jacobians[0]) {
      std::fill(jacobians[0], jacobians[0] + m * block_, 0.0);
      for (int k = 0; k < m; ++k) jacobians[0][k * block_ + k] = 1.0 / sd_[k];
    }
    return true;
  }

 private:
  std::vector<double> mean_, sd_;
  int block_;
};

class OutputError final : public ceres::CostFunction {
 public:
  OutputError(const Layout& lay, const ThermalParameters& base, const AirLaw& fixed,
              const std::vector<IdentificationRun>& runs)
      : lay_(lay), base_(base), fixed_(fixed), runs_(runs) {
    int residuals = 0;
    for (const auto& r : runs) residuals += static_cast<int>(r.node_c.size()) * lay.n;
    set_num_residuals(residuals);
    mutable_parameter_block_sizes()->push_back(lay.size());
  }

  bool Evaluate(double const* const* theta, double* residuals, double** jacobians) const override {
    if (!residualsAt(theta[0], residuals)) return false;
    if (!jacobians || !jacobians[0]) return true;
    // Forward differences in theta (log-parameters: relative steps of 1e-6; the simulation is
    // smooth in every parameter, so the first-order error, 1e-6 relative, is far below what the
    // solver or the covariance can tell).
    const int m = num_residuals(), q = lay_.size();
    std::vector<double> t(theta[0], theta[0] + q), plus(static_cast<std::size_t>(m));
    for (int j = 0; j < q; ++j) {
      const double h = 1e-6;
      const double keep = t[static_cast<std::size_t>(j)];
      t[static_cast<std::size_t>(j)] = keep + h;
      if (!residualsAt(t.data(), plus.data())) return false;
      t[static_cast<std::size_t>(j)] = keep;
      for (int i = 0; i < m; ++i) {
        jacobians[0][i * q + j] = (plus[static_cast<std::size_t>(i)] - residuals[i]) / h;
      }
    }
    return true;
  }

  /// Residuals are divided by the noise sd (1 until the data's noise is known).
  void setNoise(double sd) { weight_ = 1.0 / sd; }

  bool residualsAt(const double* theta, double* residuals) const {
    ThermalParameters p;
    try {
      p = unpack(lay_, base_, theta, fixed_);
    } catch (...) {
      return false;
    }
    // The air factors of every run depend on the law alone: kept while it does not change (it
    // does not for every Jacobian column but the law's own).
    if (!(factors_law_ == *p.air_law) || factors_.size() != runs_.size()) {
      factors_.clear();
      for (const auto& run : runs_) factors_.push_back(airFactors(*p.air_law, run));
      factors_law_ = *p.air_law;
    }
    int at = 0;
    for (std::size_t r = 0; r < runs_.size(); ++r) {
      const auto& run = runs_[r];
      const double* x0 =
          lay_.initial_runs ? theta + lay_.modelSize() + static_cast<int>(r) * lay_.n : nullptr;
      simulate(
          p, factors_[r], run,
          [&](std::size_t k, const auto& x) {
            for (int i = 0; i < lay_.n; ++i) {
              const double y = run.node_c[k][i];
              residuals[at++] = std::isfinite(y) ? weight_ * (y - x[i]) : 0.0;
            }
          },
          x0);
    }
    return std::all_of(residuals, residuals + at, [](double v) { return std::isfinite(v); });
  }

 private:
  const Layout& lay_;
  const ThermalParameters& base_;
  AirLaw fixed_;
  const std::vector<IdentificationRun>& runs_;
  double weight_ = 1.0;
  mutable AirLaw factors_law_{-1.0, -1.0};
  mutable std::vector<std::vector<double>> factors_;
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

std::vector<Eigen::VectorXd> simulatedNodes(const ThermalParameters& parameters, const AirLaw& law,
                                            const IdentificationRun& run) {
  std::vector<Eigen::VectorXd> out;
  out.reserve(run.node_c.size());
  simulate(parameters, airFactors(law, run), run,
           [&](std::size_t, const auto& x) { out.push_back(Eigen::VectorXd(x)); });
  return out;
}

Eigen::VectorXd simulationRmse(const ThermalParameters& parameters, const AirLaw& law,
                               const IdentificationRun& run) {
  const int n = static_cast<int>(parameters.capacity_j_per_k.size());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(n);
  Eigen::VectorXi count = Eigen::VectorXi::Zero(n);
  simulate(parameters, airFactors(law, run), run, [&](std::size_t k, const auto& x) {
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

const char* airLawFormName(AirLawForm form) {
  switch (form) {
    case AirLawForm::kPower:
      return "power law";
    case AirLawForm::kFloor:
      return "radiative floor";
    case AirLawForm::kChoose:
      break;
  }
  return "chosen by evidence";
}

namespace {

/// One form of the law, fitted.
struct FormFit {
  AirLawForm form = AirLawForm::kPower;
  Layout lay;
  std::vector<double> theta;
  std::vector<ParameterEstimate> estimates;
  ThermalParameters parameters;
  std::vector<double> residuals;  // unweighted, every run's samples and nodes in order
  double ss = 0.0, start_ss = 0.0;
  std::size_t count = 0;
  double tau = 1.0, noise_sd = 0.0;
  int iterations = 0;
  std::string report;
};

/// The residuals' integrated autocorrelation time, in samples: tau = 1 + 2 sum_{k=1}^{M} rho_k,
/// rho_k pooled over runs and nodes, with Sokal's window (the smallest M >= 5 tau(M)). White
/// noise gives 1; a model error that lasts minutes, hundreds. N readings carry as much as N / tau
/// independent ones.
double autocorrelationTime(const std::vector<IdentificationRun>& runs,
                           const std::vector<double>& residuals, int n) {
  constexpr int kMaxLag = 600;
  std::vector<double> num(kMaxLag + 1, 0.0);
  std::size_t at = 0;
  for (const auto& r : runs) {
    const std::size_t samples = r.node_c.size();
    for (int i = 0; i < n; ++i) {
      // A missing reading's residual is 0: it adds nothing to either sum.
      auto e = [&](std::size_t k) {
        return residuals[at + k * static_cast<std::size_t>(n) + static_cast<std::size_t>(i)];
      };
      for (int lag = 0; lag <= kMaxLag && static_cast<std::size_t>(lag) < samples; ++lag)
        for (std::size_t k = static_cast<std::size_t>(lag); k < samples; ++k)
          num[static_cast<std::size_t>(lag)] += e(k) * e(k - static_cast<std::size_t>(lag));
    }
    at += samples * static_cast<std::size_t>(n);
  }
  if (!(num[0] > 0.0)) return 1.0;
  double tau = 1.0;
  for (int lag = 1; lag <= kMaxLag; ++lag) {
    tau += 2.0 * num[static_cast<std::size_t>(lag)] / num[0];
    if (lag >= 5.0 * tau) break;
  }
  return std::max(1.0, tau);
}

/// The parameters a fit of `form` searches, in order (logs of capacities and conductances, then
/// the law's exponent and floor, then each run's initial offsets), at their starting values with
/// their priors; returns the law the unfitted parts keep.
AirLaw startParameters(FormFit& out, const ThermalParameters& base, std::size_t runs,
                       const IdentificationOptions& options) {
  Layout& lay = out.lay;
  lay.n = static_cast<int>(base.capacity_j_per_k.size());
  lay.fit_n = options.fit_pressure_exponent;
  lay.fit_floor = out.form == AirLawForm::kFloor;
  for (int i = 0; i < lay.n; ++i)
    for (int j = i + 1; j < lay.n; ++j)
      if (base.conductance_w_per_k(i, j) > 0.0) lay.pairs.push_back({i, j});

  const AirLaw start_law = base.air_law.value_or(AirLaw{options.pressure_exponent, 0.0});
  const double n_prior =
      options.fit_pressure_exponent ? start_law.exponent : options.pressure_exponent;
  const double f_prior = start_law.floor > 0.0 ? start_law.floor : options.floor_prior;

  auto& theta = out.theta;
  auto& est = out.estimates;
  const double s_log = options.prior_sd_log;
  auto add = [&](std::string name, double value) {
    theta.push_back(std::log(value));
    est.push_back({std::move(name), value, 0.0, 0.0, s_log * value, "", {}});
  };
  const auto& names = base.node_names;
  for (int i = 0; i < lay.n; ++i)
    add("c " + names[static_cast<std::size_t>(i)] + " (J/K)", base.capacity_j_per_k[i]);
  for (const auto& [i, j] : lay.pairs) {
    add("g " + names[static_cast<std::size_t>(i)] + "-" + names[static_cast<std::size_t>(j)] +
            " (W/K)",
        base.conductance_w_per_k(i, j));
  }
  for (int i = 0; i < lay.n; ++i)
    add("g4 " + names[static_cast<std::size_t>(i)] + " (W/K)", base.air_conductance_w_per_k[i]);
  if (lay.fit_n) {
    theta.push_back(n_prior);
    est.push_back({"n (pressure exponent)", n_prior, 0.0, 0.0, options.exponent_prior_sd, "", {}});
  }
  if (lay.fit_floor) {
    theta.push_back(f_prior);
    est.push_back({"f (radiative floor)", f_prior, 0.0, 0.0, options.floor_prior_sd, "", {}});
  }
  // Each run's initial state: its first readings are noisy (0.1 K), and an error in the slow
  // modes (the payload's mean temperature decays with c3 / g34, over an hour) lasts the whole run;
  // left out, the fit bends the parameters to follow it. Fitted as offsets from the readings.
  if (options.fit_initial_state) lay.initial_runs = static_cast<int>(runs);
  theta.resize(static_cast<std::size_t>(lay.size()), 0.0);
  return AirLaw{n_prior, lay.fit_floor ? f_prior : 0.0};
}

/// The prior on the model's parameters, when each has one (the bounds alone when prior_sd_log
/// is 0: no prior block at all then).
void addPrior(ceres::Problem& problem, FormFit& out, double s_log) {
  const Layout& lay = out.lay;
  std::vector<double> mean, sd;
  for (int k = 0; k < lay.modelSize(); ++k) {
    const double s = out.estimates[static_cast<std::size_t>(k)].prior_sd;
    if (!(s > 0.0)) continue;
    mean.push_back(out.theta[static_cast<std::size_t>(k)]);
    sd.push_back(k < lay.logs() ? s_log : s);
  }
  // The prior covers the first entries of theta in order, so every model parameter needs one.
  if (static_cast<int>(mean.size()) == lay.modelSize()) {
    problem.AddResidualBlock(new PriorResiduals(mean, sd, lay.size()), nullptr, out.theta.data());
  }
}

/// Each parameter's search interval: the logs within a factor of their start, the law's exponent
/// and floor within their physical ranges, the initial offsets within a kelvin.
std::vector<std::pair<double, double>> setBounds(ceres::Problem& problem, FormFit& out,
                                                 double bound_factor) {
  const Layout& lay = out.lay;
  auto& theta = out.theta;
  const double log_f = std::log(bound_factor);
  std::vector<std::pair<double, double>> bounds;
  for (int k = 0; k < lay.logs(); ++k)
    bounds.push_back(
        {theta[static_cast<std::size_t>(k)] - log_f, theta[static_cast<std::size_t>(k)] + log_f});
  if (lay.fit_n) bounds.push_back({0.0, 1.5});
  if (lay.fit_floor) bounds.push_back({0.0, 0.95});
  for (int k = lay.modelSize(); k < lay.size(); ++k) bounds.push_back({-1.0, 1.0});  // offsets
  for (int k = 0; k < lay.size(); ++k) {
    problem.SetParameterLowerBound(theta.data(), k, bounds[static_cast<std::size_t>(k)].first);
    problem.SetParameterUpperBound(theta.data(), k, bounds[static_cast<std::size_t>(k)].second);
  }
  return bounds;
}

/// Two passes: the data weighted as a sensor's 0.1 K first, then as noisy as the residuals say,
/// widened by their autocorrelation time: the prior's weight against the data is only known
/// after a fit.
void solve(ceres::Problem& problem, OutputError& cost, FormFit& out,
           const std::vector<IdentificationRun>& runs, const IdentificationOptions& options) {
  auto measure = [&] {
    cost.setNoise(1.0);
    cost.residualsAt(out.theta.data(), out.residuals.data());
    double ss = 0.0;
    for (double v : out.residuals) ss += v * v;
    return ss;
  };
  out.residuals.assign(static_cast<std::size_t>(cost.num_residuals()), 0.0);
  out.start_ss = measure();
  for (const auto& r : runs)
    for (const auto& y : r.node_c)
      for (int i = 0; i < out.lay.n; ++i) out.count += std::isfinite(y[i]) ? 1 : 0;

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  double noise = 0.1;
  for (int pass = 0; pass < 2; ++pass) {
    cost.setNoise(noise);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    out.iterations += static_cast<int>(summary.iterations.size());
    out.report = summary.BriefReport();
    out.ss = measure();
    out.tau =
        options.correlated_residuals ? autocorrelationTime(runs, out.residuals, out.lay.n) : 1.0;
    const double rms = std::sqrt(out.ss / std::max<double>(1.0, static_cast<double>(out.count)));
    noise = std::max(1e-4, rms * std::sqrt(out.tau));
  }
  out.noise_sd = noise;  // what the second pass weighted the data with
}

/// The posterior covariance of theta (the data, weighted by 1 / noise, and the prior together)
/// into each estimate's value, sd, flag and correlations.
void readCovariance(ceres::Problem& problem, OutputError& cost, FormFit& out,
                    const std::vector<std::pair<double, double>>& bounds) {
  const Layout& lay = out.lay;
  auto& theta = out.theta;
  cost.setNoise(out.noise_sd);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{theta.data(), theta.data()}};
  std::vector<double> c(static_cast<std::size_t>(lay.size() * lay.size()), 0.0);
  const bool have_cov =
      cov.Compute(blocks, &problem) && cov.GetCovarianceBlock(theta.data(), theta.data(), c.data());
  // Without a prior, the covariance is the data's alone, scaled by their noise (as before).
  for (int k = 0; k < lay.modelSize(); ++k) {
    auto& e = out.estimates[static_cast<std::size_t>(k)];
    const double th = theta[static_cast<std::size_t>(k)];
    const double var = have_cov ? c[static_cast<std::size_t>(k * lay.size() + k)] : NAN;
    const bool logged = k < lay.logs();
    e.value = logged ? std::exp(th) : th;
    e.sd = logged ? e.value * std::sqrt(var) : std::sqrt(var);  // d exp(theta) = exp(theta) dtheta
    const auto [lo, hi] = bounds[static_cast<std::size_t>(k)];
    const double tol = 1e-4 * std::max(1.0, hi - lo);
    if (th - lo < tol || hi - th < tol) {
      // A floor of 0 is the power law, not a parameter the data failed to pin.
      if (!(lay.fit_floor && k == lay.modelSize() - 1 && th - lo < tol)) e.flag = "at its bound";
    } else if (!(e.sd <= std::abs(e.value))) {
      e.flag = std::isfinite(e.sd) ? "sd larger than its value" : "sd unknown";
    }
    e.correlation.clear();
    if (have_cov && var > 0.0) {
      for (int j = 0; j < lay.modelSize(); ++j) {
        const double vj = c[static_cast<std::size_t>(j * lay.size() + j)];
        const double r =
            vj > 0.0 ? c[static_cast<std::size_t>(k * lay.size() + j)] / std::sqrt(var * vj) : 0.0;
        e.correlation.push_back(std::clamp(r, -1.0, 1.0));
      }
    }
  }
}

FormFit fitForm(AirLawForm form, const ThermalParameters& base,
                const std::vector<IdentificationRun>& runs, const IdentificationOptions& options) {
  FormFit out;
  out.form = form;
  const AirLaw fixed = startParameters(out, base, runs.size(), options);
  auto* cost = new OutputError(out.lay, base, fixed, runs);
  ceres::Problem problem;  // owns cost
  problem.AddResidualBlock(cost, nullptr, out.theta.data());
  addPrior(problem, out, options.prior_sd_log);
  const auto bounds = setBounds(problem, out, options.bound_factor);
  solve(problem, *cost, out, runs, options);
  readCovariance(problem, *cost, out, bounds);
  out.parameters = unpack(out.lay, base, out.theta.data(), fixed);
  return out;
}

}  // namespace

IdentificationResult identifyModel(const ThermalModel& start,
                                   const std::vector<IdentificationRun>& runs,
                                   const IdentificationOptions& options) {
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
  std::vector<FormFit> fits;
  if (options.law != AirLawForm::kFloor)
    fits.push_back(fitForm(AirLawForm::kPower, start.parameters(), runs, options));
  if (options.law != AirLawForm::kPower)
    fits.push_back(fitForm(AirLawForm::kFloor, start.parameters(), runs, options));

  // Evidence: BIC on the effective number of samples (the most correlated fit's, the same for
  // every form), k the model's parameters.
  double n_eff = 0.0;
  for (const auto& f : fits) {
    const double e = static_cast<double>(f.count) / f.tau;
    n_eff = n_eff > 0.0 ? std::min(n_eff, e) : e;
  }
  n_eff = std::max(n_eff, 2.0);
  IdentificationResult out;
  for (const auto& f : fits) {
    const double mean_ss = f.ss / std::max<double>(1.0, static_cast<double>(f.count));
    out.laws.push_back(
        {f.form, *f.parameters.air_law, std::sqrt(mean_ss),
         n_eff * std::log(std::max(mean_ss, 1e-300)) + f.lay.modelSize() * std::log(n_eff)});
  }
  std::size_t best = 0;
  for (std::size_t i = 1; i < out.laws.size(); ++i)
    if (out.laws[i].bic < out.laws[best].bic) best = i;
  const FormFit& chosen = fits[best];
  if (best != 0) std::swap(out.laws[0], out.laws[best]);
  {
    char buf[256];
    std::string line = airLawFormName(chosen.form);
    if (out.laws.size() > 1) {
      std::snprintf(buf, sizeof buf,
                    " (BIC %.1f against %.1f for the %s, on %.0f effective samples)",
                    out.laws[0].bic, out.laws[1].bic, airLawFormName(out.laws[1].form), n_eff);
      line += buf;
    } else {
      line += " (the only form fitted)";
    }
    out.law_choice = line;
  }

  out.parameters = chosen.parameters;
  out.estimates = chosen.estimates;
  out.iterations = chosen.iterations;
  out.solver_report = chosen.report;
  out.noise_sd_c = chosen.noise_sd;
  out.autocorrelation_samples = chosen.tau;
  out.effective_samples = n_eff;
  const double m = std::max<double>(1.0, static_cast<double>(chosen.count));
  out.start_rmse_c = std::sqrt(chosen.start_ss / m);
  out.final_rmse_c = std::sqrt(chosen.ss / m);
  // Per node over the fitted runs, from the fitted initial states.
  const int n = chosen.lay.n;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(n);
  std::size_t at = 0;
  for (const auto& r : runs) {
    for (std::size_t k = 0; k < r.node_c.size(); ++k) {
      for (int i = 0; i < n; ++i, ++at) {
        if (!std::isfinite(r.node_c[k][i])) continue;
        sum[i] += chosen.residuals[at] * chosen.residuals[at];
        count[i] += 1.0;
      }
    }
  }
  out.fit_rmse_c = (sum.array() / count.array().max(1.0)).sqrt();
  return out;
}

}  // namespace tvac::estimator
