#include "estimator/disturbance_observer.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace tvac::estimator {
namespace {

/// The gain per node, or why there is none.
std::optional<std::string> perNodeGain(const ThermalModel& model, const Eigen::VectorXd& gain,
                                       Eigen::VectorXd& g) {
  const int n = model.size();
  if (gain.size() == 1) {
    g = Eigen::VectorXd::Constant(n, gain[0]);
  } else if (gain.size() == n) {
    g = gain;
  } else {
    return "observer gain: give one value or one per node (" + std::to_string(n) + "), got " +
           std::to_string(gain.size());
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(g[i]) || g[i] <= 0.0) {
      return "observer gain of " + model.nodeName(i) + " must be positive, got " +
             std::to_string(g[i]) + " W/(K s)";
    }
  }
  return std::nullopt;
}

Eigen::VectorXd perNodeGain(const ThermalModel& model, const Eigen::VectorXd& gain) {
  Eigen::VectorXd g;
  if (auto problem = perNodeGain(model, gain, g)) throw std::invalid_argument(*problem);
  return g;
}

// dz/dt = F z + H [u; y] on z = [x̂; d̂].
Eigen::MatrixXd observerMatrix(const ThermalModel& model, const Eigen::VectorXd& g) {
  const int n = model.size();
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  f.topLeftCorner(n, n) = model.continuous().a;
  f.topRightCorner(n, n) = model.continuous().b_d;
  f.bottomLeftCorner(n, n) = -Eigen::MatrixXd(g.asDiagonal());
  return f;
}

std::string unstable(const Eigen::VectorXd& g, double period_s, double radius) {
  return "observer gain " + std::to_string(g.maxCoeff()) + " W/(K s) at a " +
         std::to_string(period_s) +
         " s sample period gives an unstable observer (spectral radius " + std::to_string(radius) +
         "); lower the gain or sample faster";
}

}  // namespace

std::optional<std::string> observerProblem(const ThermalModel& model, const Eigen::VectorXd& gain,
                                           double period_s) {
  Eigen::VectorXd g;
  if (auto problem = perNodeGain(model, gain, g)) return problem;
  const Eigen::MatrixXd f = observerMatrix(model, g);
  const Eigen::MatrixXd phi = (f * period_s).exp();
  const double radius = phi.eigenvalues().cwiseAbs().maxCoeff();
  if (!(radius < 1.0)) return unstable(g, period_s, radius);
  return std::nullopt;
}

Eigen::VectorXcd observerPoles(const ThermalModel& model, const Eigen::VectorXd& gain) {
  return observerMatrix(model, perNodeGain(model, gain)).eigenvalues();
}

DisturbanceObserver::DisturbanceObserver(const ThermalModel& model,
                                         const Eigen::VectorXd& gain_w_per_k_s, double period_s,
                                         InitialState initial)
    : n_(model.size()), period_s_(period_s), initial_(initial) {
  const Eigen::VectorXd g = perNodeGain(model, gain_w_per_k_s);
  const auto& sys = model.continuous();
  a_ = sys.a;
  b_ = sys.b;
  c_ = model.parameters().capacity_j_per_k;

  f_ = observerMatrix(model, g);
  h_ = Eigen::MatrixXd::Zero(2 * n_, 1 + n_);
  h_.block(0, 0, n_, 1) = sys.b;
  h_.bottomRightCorner(n_, n_) = g.asDiagonal();
  step_ = zeroOrderHold(f_, h_, period_s);

  const Eigen::MatrixXd phi = step_.leftCols(2 * n_);
  spectral_radius_ = phi.eigenvalues().cwiseAbs().maxCoeff();
  if (!(spectral_radius_ < 1.0))
    throw std::invalid_argument(unstable(g, period_s, spectral_radius_));
  input_ = Eigen::VectorXd::Zero(3 * n_ + 1);
  z_ = Eigen::VectorXd::Zero(2 * n_);
  x_hat_ = Eigen::VectorXd::Zero(n_);
  d_hat_ = Eigen::VectorXd::Zero(n_);
}

const Eigen::MatrixXd& DisturbanceObserver::stepOf(double dt_s) {
  const long long us = std::llround(dt_s * 1e6);
  if (us == std::llround(period_s_ * 1e6)) return step_;
  for (std::size_t i = 0; i < other_steps_.size(); ++i) {
    if (other_steps_[i].first != us) continue;
    if (i > 0) std::swap(other_steps_[i], other_steps_[0]);  // the last one used first
    return other_steps_[0].second;
  }
  if (other_steps_.size() >= 64) other_steps_.pop_back();
  other_steps_.insert(other_steps_.begin(),
                      {us, zeroOrderHold(f_, h_, static_cast<double>(us) * 1e-6)});
  return other_steps_[0].second;
}

void DisturbanceObserver::updateAfter(double dt_s, double heater_w,
                                      const Eigen::Ref<const Eigen::VectorXd>& y_c) {
  if (!initialised_) {
    if (initial_ == InitialState::kFirstMeasurement) {
      z_.head(n_) = y_c;
      // Steady state of eq. 1: 0 = A y + B u + B_d d  =>  d = -C (A y + B u).
      z_.tail(n_) = -(c_.asDiagonal() * (a_ * y_c + b_ * heater_w));
    } else {
      z_.setZero();
    }
    initialised_ = true;
  } else {
    // From the sample before to this one, its heater power and measurement held.
    if (!(dt_s > 0.0)) throw std::invalid_argument("observer step must be positive");
    input_.head(2 * n_) = z_;
    z_.noalias() = stepOf(dt_s) * input_;
  }
  x_hat_ = z_.head(n_);
  d_hat_ = z_.tail(n_);
  input_[2 * n_] = heater_w;
  input_.tail(n_) = y_c;
}

}  // namespace tvac::estimator
