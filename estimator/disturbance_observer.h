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
/// observer is unstable. Pure: time enters only through the steps' lengths. A step of another
/// length than the period (a jittered or changed frame period, a gap) is discretised for its own
/// length (the models cached by length, to the microsecond): Phi = exp(F dt) is stable for every
/// dt once it is for one, since F's eigenvalues do not depend on it.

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

  /// Takes sample k, a period after sample k-1: heater power u[k] (held until the next sample)
  /// and measurement y[k]. Afterwards disturbance() is d̂[k] (from samples 0..k-1, each held
  /// over its step, and the initial state).
  void update(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& y_c) {
    updateAfter(period_s_, heater_w, y_c);
  }
  /// The same, `dt_s` after sample k-1 (ignored for the first sample).
  void updateAfter(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& y_c);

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
  Eigen::MatrixXd f_, h_;  // continuous: dz/dt = F z + H [u; y]
  Eigen::MatrixXd step_;   // [Phi Gamma_u Gamma_y] for the period, 2n x (3n + 1)
  /// Other step lengths' [Phi Gamma_u Gamma_y], by microseconds (the last one used first).
  std::vector<std::pair<long long, Eigen::MatrixXd>> other_steps_;
  const Eigen::MatrixXd& stepOf(double dt_s);
  Eigen::VectorXd input_;  // [z; u; y] of the sample before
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
