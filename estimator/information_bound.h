#pragma once

#include <vector>

#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// What the readings can say about the air (docs/estimator.md, section 8.7): the Cramér-Rao
/// bound on T4 for air that holds one unknown temperature from t = 0 on (just after a corner),
/// the payload's nodes read every `period_s` with independent noise of sd `sensor_sd_c`, the
/// model known, the heater's power known, at one chamber pressure. The nodes' state at t = 0
/// is known to `node_prior_sd_c` each (0: exactly; the sensor's sd: to one reading). For the
/// linear Gaussian model the bound is exact: no unbiased estimate of T4 from the readings up to
/// t has a smaller sd, and a filter with the true model and no process noise reaches it.
///
///   x_k+1 = A_d x_k + b_d T4 + (known),   y_k = x_k + v_k,   v_k ~ N(0, sigma^2 I)
///   theta = (x_0, T4):  y_k = A_d^k x_0 + s_k T4,  s_k = sum_{j<k} A_d^j b_d
///   J = sum_{k=1..K} G_k^T G_k / sigma^2 + diag(1 / sigma_0^2, ..., 0),  G_k = [A_d^k, s_k]
///   sd(T4) >= sqrt((J^-1)_T4,T4)
///
/// Returns the bound after each of `after_s` (s from the corner; readings at period_s,
/// 2 period_s, ... up to it).
std::vector<double> t4BoundSd(const ThermalParameters& model, double pressure_kpa, double period_s,
                              double sensor_sd_c, double node_prior_sd_c,
                              const std::vector<double>& after_s);

}  // namespace tvac::estimator
