#include "twin/plant.h"

#include <algorithm>
#include <boost/numeric/odeint/integrate/integrate_adaptive.hpp>
#include <boost/numeric/odeint/stepper/generation.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <cmath>
#include <stdexcept>

namespace tvac::twin {
Plant::Plant(estimator::ThermalParameters payload, ChamberDynamics chamber,
             double air_pressure_exponent, double probe_time_constant_s, double air_pressure_floor)
    : payload_(std::move(payload)),
      chamber_(chamber),
      air_pressure_exponent_(air_pressure_exponent),
      air_pressure_floor_(air_pressure_floor),
      probe_time_constant_s_(probe_time_constant_s) {
  estimator::ThermalModel check(payload_);  // validates the parameters
  payload_ = check.parameters();
  laplacian_ = estimator::conductanceLaplacian(payload_.conductance_w_per_k);
  if (!(probe_time_constant_s_ > 0.0)) {
    throw std::invalid_argument("reference probe time constant must be positive");
  }
  if (!(air_pressure_floor_ >= 0.0 && air_pressure_floor_ <= 1.0)) {
    throw std::invalid_argument("the air conductances' pressure floor must be in [0, 1]");
  }
  if (!(chamber_.temperature_time_constant_s > 0.0 && chamber_.pressure_time_constant_s > 0.0 &&
        chamber_.max_temperature_rate_c_per_s > 0.0 &&
        chamber_.max_pressure_rate_kpa_per_s > 0.0)) {
    throw std::invalid_argument("chamber time constants and rates must be positive");
  }
}

void Plant::derivative(const std::vector<double>& x, std::vector<double>& dxdt,
                       const PlantInputs& in) const {
  const int n = nodes();
  const double air = x[0];
  const double p = x[1];
  dxdt[0] =
      std::clamp((in.air_setpoint_c - air) / chamber_.temperature_time_constant_s,
                 -chamber_.max_temperature_rate_c_per_s, chamber_.max_temperature_rate_c_per_s);
  dxdt[1] = std::clamp((in.pressure_setpoint_kpa - p) / chamber_.pressure_time_constant_s,
                       -chamber_.max_pressure_rate_kpa_per_s, chamber_.max_pressure_rate_kpa_per_s);
  const double f = airFactor(p);
  for (int i = 0; i < n; ++i) {
    double q = 0.0;
    for (int j = 0; j < n; ++j) q -= laplacian_(i, j) * x[2 + j];
    q += payload_.air_conductance_w_per_k[i] * f * (air - x[2 + i]);
    if (i == payload_.heater_node) q += in.heater_w;
    if (in.heat_load_w.size() == n) q += in.heat_load_w[i];
    dxdt[2 + i] = q / payload_.capacity_j_per_k[i];
  }
  dxdt[2 + n] = (air - x[2 + n]) / probe_time_constant_s_;
}

double Plant::airFactor(double pressure_kpa) const {
  return estimator::AirLaw{air_pressure_exponent_, air_pressure_floor_}.factor(pressure_kpa);
}

void Plant::advance(PlantState& s, const PlantInputs& in, double dt_s) const {
  namespace ode = boost::numeric::odeint;
  const int n = nodes();
  std::vector<double> x(static_cast<std::size_t>(n + 3));
  x[0] = s.air_c;
  x[1] = s.pressure_kpa;
  for (int i = 0; i < n; ++i) x[2 + i] = s.node_c[i];
  x[2 + n] = s.probe_c;
  auto system = [&](const std::vector<double>& xs, std::vector<double>& dxdt, double) {
    derivative(xs, dxdt, in);
  };
  // The heater node's time constant is about 1 s; the rate limits are kinks. Adaptive steps
  // handle both.
  ode::integrate_adaptive(
      ode::make_controlled(1e-9, 1e-9, ode::runge_kutta_dopri5<std::vector<double>>()), system, x,
      0.0, dt_s, std::min(dt_s, 0.1));
  s.air_c = x[0];
  s.pressure_kpa = x[1];
  for (int i = 0; i < n; ++i) s.node_c[i] = x[2 + i];
  s.probe_c = x[2 + n];
}

double Plant::storedHeat_j(const PlantState& s) const {
  return payload_.capacity_j_per_k.dot(s.node_c);
}

}  // namespace tvac::twin
