#pragma once
/// Lumped-capacitance thermal model of the payload (paper eq. 13-18, ESTIMATOR.md).
///
/// Nodes i = 0..N-1 (the paper: heater T0, mainboard T1, enclosed air T2, surface T3) exchange heat
/// with each other and with the atmosphere T4, which no payload sensor measures:
///
///     c_i dT_i/dt = sum_{j != i} g_ij (T_j - T_i) + d_i + [i = h] u,   d_i = g_i4 (T4 - T_i)
///
/// with u the heater power on node h and d the heat flowing in from the atmosphere (the paper's
/// disturbance, eq. 12). Conductances are positive magnitudes and symmetric (g_ij = g_ji), which
/// is what energy conservation requires; the paper prints them negative and states g_ji = -g_ij
/// (eq. 16), which creates energy from nothing. In state-space form (eq. 1, 18):
///
///     dx/dt = A x + B u + B_d d,   A = -C^-1 L,   B = e_h / c_h,   B_d = C^-1
///
/// where C = diag(c_i) and L is the conductance Laplacian (L_ii = sum_j g_ij, L_ij = -g_ij).
/// Temperatures are in degrees Celsius, heat flows in W, capacities in J/K, conductances in W/K.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace tvac::estimator {

/// How the air conductances scale with the chamber pressure p:
///
///     g_i4(p) = g_i4 (f + (1 - f) (p / p0)^n),   p0 = 101.325 kPa,
///
/// the pure power law with f = 0 (the paper's convection and conduction through thinning air),
/// a floor f > 0 for what does not need air (radiation to the chamber walls). n = 0 or f = 1:
/// conductances that do not depend on pressure. Pressures below 0.1 kPa count as 0.1 kPa.
/// The largest sensor offset a model may carry, K: more is a wrong sensor or a wrong channel.
inline constexpr double kMaxSensorOffsetC = 5.0;

struct AirLaw {
  double exponent = 0.317;  ///< n, in [0, 2]
  double floor = 0.0;       ///< f, in [0, 1]
  static constexpr double kReferencePressureKpa = 101.325;
  double factor(double pressure_kpa) const;
  bool operator==(const AirLaw&) const = default;
};

/// Plain parameters of a thermal model, as read from a model file.
struct ThermalParameters {
  std::vector<std::string> node_names;      ///< one name per node, e.g. "heater"
  Eigen::VectorXd capacity_j_per_k;         ///< c_i > 0
  Eigen::MatrixXd conductance_w_per_k;      ///< g_ij >= 0, symmetric, zero diagonal
  Eigen::VectorXd air_conductance_w_per_k;  ///< g_i4 >= 0, node to atmosphere
  int heater_node = 0;                      ///< node the heater power u enters
  /// The air conductances' pressure law, when the model carries one (an identified model does);
  /// without it, whoever uses the model decides (the Kalman filter's pressure_exponent).
  std::optional<AirLaw> air_law;
  /// Each sensor's offset, °C (a node's reading is its temperature plus this), and the offset's
  /// standard deviation, as a soak measured them (estimator/sensor_offsets.h); empty: none known.
  /// Every estimator built from the model takes them off the readings.
  Eigen::VectorXd sensor_offset_c;
  Eigen::VectorXd sensor_offset_sd_c;
};

/// Continuous-time linear system dx/dt = A x + B u + B_d d.
struct ContinuousSystem {
  Eigen::MatrixXd a;    ///< N x N
  Eigen::VectorXd b;    ///< N, heater input
  Eigen::MatrixXd b_d;  ///< N x N, disturbance input
};

/// Zero-order-hold discretisation: x[k+1] = A_d x[k] + B_d u[k] + Bd_d d[k], inputs held over
/// one period: A_d = e^{AT}, [B_d Bd_d] = integral_0^T e^{As} ds [B B_d].
struct DiscreteSystem {
  double period_s = 0.0;
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
  Eigen::MatrixXd b_d;
};

/// A validated thermal model. Construction throws std::invalid_argument naming the offending
/// node or pair when the parameters are not physical.
class ThermalModel {
 public:
  explicit ThermalModel(ThermalParameters params);

  /// The paper's Table 3 (four nodes), with the signs dropped and g symmetric.
  static ThermalModel paperTable3();

  int size() const { return static_cast<int>(params_.capacity_j_per_k.size()); }
  const ThermalParameters& parameters() const { return params_; }
  const std::string& nodeName(int i) const { return params_.node_names[i]; }

  /// A, B, B_d of eq. 18 (with the misprints of eq. 17 corrected; see docs/estimator.md).
  const ContinuousSystem& continuous() const { return continuous_; }

  /// A with the air links closed: the plant's own dynamics at fixed atmosphere temperature,
  /// A_air = -C^-1 (L + diag(g_i4)). Its eigenvalues are the model's time constants.
  Eigen::MatrixXd closedAirMatrix() const;

  /// The eigenvalues of A (eq. 18), 1/s, in the solver's order.
  Eigen::VectorXcd eigenvalues() const;

  /// The time constants -1/Re(lambda) of closedAirMatrix(), s, shortest first.
  std::vector<double> timeConstants_s() const;

  /// Sum of g_i4: the total conductance to the atmosphere, W/K.
  double totalAirConductance() const { return params_.air_conductance_w_per_k.sum(); }

  /// Exact zero-order-hold discretisation for a sample period > 0.
  DiscreteSystem discretize(double period_s) const;

  /// Heat flow into each node from the atmosphere at atmosphere temperature t4_c, W.
  Eigen::VectorXd airHeatFlow(const Eigen::VectorXd& x_c, double t4_c) const;

 private:
  ThermalParameters params_;
  ContinuousSystem continuous_;
};

/// The payload with its air links scaled by a factor f (the pressure law f(p) of the twin, the
/// Kalman filter and identify), the air as an input: dx/dt = A x + B [u, T4] with
/// A = -C^-1 (L + f diag(g_i4)), B = [e_h / c_h, f C^-1 g_4]. Plain parameters, not validated
/// (identify evaluates trial parameters with it).
struct AirLinkedSystem {
  Eigen::MatrixXd a;  ///< N x N
  Eigen::MatrixXd b;  ///< N x 2: heater power, then T4
};
AirLinkedSystem airLinkedSystem(const ThermalParameters& p, double air_factor);

/// Laplacian L of a symmetric conductance matrix: L_ii = sum_j g_ij, L_ij = -g_ij.
Eigen::MatrixXd conductanceLaplacian(const Eigen::MatrixXd& g);

/// Zero-order-hold discretisation of dx/dt = F x + H v with v held over `period_s`:
/// returns [e^{FT}, integral_0^T e^{Fs} ds H] side by side (n x (n + m)), computed from the
/// exponential of the augmented matrix [[F, H], [0, 0]] T (Van Loan).
Eigen::MatrixXd zeroOrderHold(const Eigen::MatrixXd& f, const Eigen::MatrixXd& h, double period_s);

}  // namespace tvac::estimator
