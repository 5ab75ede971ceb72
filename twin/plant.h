#pragma once
/// The physical plant of the offline twin (and, later, of the instrument simulators): chamber air
/// and pressure following their set points with a lag and a rate limit, the payload's nodes driven
/// by the air, and the reference probe lagging the air. Integrated with Boost.Odeint (dopri5).
///
///   dT_air/dt = clamp((T_sp - T_air) / tau_T, -r_T, r_T)
///   dp/dt     = clamp((p_sp - p) / tau_p, -r_p, r_p)
///   c_i dT_i/dt = sum_j g_ij (T_j - T_i) + g_i4(p) (T_air - T_i) + [i = h] Q_heater + Q_load,i
///   g_i4(p) = g_i4 (f + (1 - f) (p / 101.325 kPa)^n)   (thinner air carries less heat; f is a
///             floor that does not thin out, e.g. radiation; f = 0 is the estimator's pure law)
///   dT_probe/dt = (T_air - T_probe) / tau_probe

#include <Eigen/Core>
#include <vector>

#include "estimator/thermal_model.h"

namespace tvac::twin {

struct ChamberDynamics {
  double temperature_time_constant_s = 20.0;
  double max_temperature_rate_c_per_s = 1.0;  // 60 °C/min
  double pressure_time_constant_s = 5.0;
  double max_pressure_rate_kpa_per_s = 100.0 / 60.0;
};

/// Inputs held over one integration interval.
struct PlantInputs {
  double air_setpoint_c = 20.0;
  double pressure_setpoint_kpa = 100.0;
  double heater_w = 0.0;
  Eigen::VectorXd heat_load_w;  ///< per node; empty means none
};

/// State: [T_air, p, T_0 .. T_{N-1}, T_probe].
struct PlantState {
  double air_c = 20.0;
  double pressure_kpa = 100.0;
  Eigen::VectorXd node_c;
  double probe_c = 20.0;
};

class Plant {
 public:
  Plant(estimator::ThermalParameters payload, ChamberDynamics chamber, double air_pressure_exponent,
        double probe_time_constant_s, double air_pressure_floor = 0.0);

  /// The factor f(p) on every air conductance.
  double airFactor(double pressure_kpa) const;

  int nodes() const { return static_cast<int>(payload_.capacity_j_per_k.size()); }
  const estimator::ThermalParameters& payload() const { return payload_; }

  /// Integrates the state over dt_s with the inputs held (adaptive dopri5, tight tolerances).
  void advance(PlantState& state, const PlantInputs& inputs, double dt_s) const;

  /// Heat stored in the payload nodes relative to 0 °C, J: sum c_i T_i.
  double storedHeat_j(const PlantState& state) const;

 private:
  void derivative(const std::vector<double>& x, std::vector<double>& dxdt,
                  const PlantInputs& in) const;

  estimator::ThermalParameters payload_;
  Eigen::MatrixXd laplacian_;
  ChamberDynamics chamber_;
  double air_pressure_exponent_;
  double air_pressure_floor_;
  double probe_time_constant_s_;
};

}  // namespace tvac::twin
