#pragma once
/// Disturbance observer (paper eq. 2-5) in the paper's structure, discretised exactly.
///
///     dx̂/dt = A x̂ + B u + B_d d̂        (eq. 2: a model copy driven by the estimated disturbance)
///     dd̂/dt = G (y - x̂)                 (eq. 5: the output error drives the disturbance estimate)
///
/// As one linear system on z = [x̂; d̂] with the heater power u and the measurement y held over a
/// sample period (zero-order hold):
///
///     dz/dt = [A  B_d; -G  0] z + [B; 0] u + [0; G] y
///     z[k+1] = Phi z[k] + Gamma_u u[k] + Gamma_y y[k]
///
/// G is diagonal (one gain per node, W/(K s)). Per node the homogeneous part behaves like
/// lambda^2 - a_ii lambda + G_i / c_i = 0: lightly damped, and unstable in discrete time once
/// sqrt(G_i / c_i) nears the Nyquist frequency; construction rejects a gain whose discretised
/// observer is unstable. Pure: time enters only through the sample period.

#include <Eigen/Core>
#include <optional>
#include <string>

#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// How the observer's state is set from the first sample.
enum class InitialState {
  kZero,              ///< x̂ = 0, d̂ = 0, as the paper did (large start-up transients).
  kFirstMeasurement,  ///< x̂ = y(0), d̂ = -B_d^-1 (A y(0) + B u(0)): the steady-state disturbance.
};

class DisturbanceObserver {
 public:
  /// `gain_w_per_k_s` has one entry per node, or one entry used for every node.
  /// Throws std::invalid_argument for a non-positive gain, a wrong size, or an unstable observer.
  DisturbanceObserver(const ThermalModel& model, const Eigen::VectorXd& gain_w_per_k_s,
                      double period_s, InitialState initial = InitialState::kFirstMeasurement);

  /// Forgets all samples; the next update() initialises the state again.
  void reset() { initialised_ = false; }

  /// Takes sample k: heater power u[k] (held until the next sample) and measurement y[k].
  /// Afterwards disturbance() is d̂[k] (from samples 0..k-1 and the initial state) and the state
  /// has been propagated to k+1 internally.
  void update(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& y_c);

  /// d̂ at the last sample taken, W (heat into each node from the atmosphere).
  const Eigen::VectorXd& disturbance() const { return d_hat_; }
  /// x̂ at the last sample taken, °C.
  const Eigen::VectorXd& state() const { return x_hat_; }

  int size() const { return n_; }
  double period_s() const { return period_s_; }
  /// Spectral radius of Phi (below 1 for a stable observer).
  double spectralRadius() const { return spectral_radius_; }

 private:
  int n_;
  double period_s_;
  InitialState initial_;
  Eigen::MatrixXd a_;      // continuous A (for initialisation)
  Eigen::VectorXd b_;      // continuous B
  Eigen::VectorXd c_;      // capacities (B_d^-1 = C)
  Eigen::MatrixXd step_;   // [Phi Gamma_u Gamma_y], 2n x (3n + 1)
  Eigen::VectorXd input_;  // [z; u; y]
  Eigen::VectorXd z_;
  Eigen::VectorXd x_hat_;
  Eigen::VectorXd d_hat_;
  double spectral_radius_ = 0.0;
  bool initialised_ = false;
};

/// Poles of the continuous-time observer, eig([A B_d; -G 0]), 1/s; `gain_w_per_k_s` as above.
Eigen::VectorXcd observerPoles(const ThermalModel& model, const Eigen::VectorXd& gain_w_per_k_s);

/// Why an observer with this gain (one value, or one per node) cannot run on `model` at
/// `period_s`: a gain that is not positive, the wrong count, or an unstable discrete observer;
/// none when it can. The one check: the campaign parser asks it, the constructor throws it.
std::optional<std::string> observerProblem(const ThermalModel& model,
                                           const Eigen::VectorXd& gain_w_per_k_s, double period_s);

}  // namespace tvac::estimator
