#pragma once
/// The T4 "sensor estimator" (paper eq. 6-7, 19-22): the atmosphere temperature from the
/// observer's disturbance estimate d̂ and the node temperatures y, as a linear map on
/// w = [d̂; y] (eq. 21):  T̂4 = D_s w = a · d̂ + w_y · y.
///
/// - physical: each node gives T4 = T_i + d_i / g_i4 (from d_i = g_i4 (T4 - T_i)); weighting
///   node i by g_i4 (its information about T4) and summing gives
///       T̂4 = (sum_i g_i4 y_i + sum_i d̂_i) / sum_i g_i4,
///   so a_i = 1 / sum g_i4 and w_y,i = g_i4 / sum g_i4. It uses only sum d̂_i, which the observer
///   pins down best: sum_i d_i = sum_i c_i dT_i/dt - u (the conductances between nodes cancel).
/// - paper: eq. 20 as printed, read as eight entries: a = 0.25 K/W on every d̂_i (where the
///   derivation has 1 / sum g_i4 = 8.78 K/W with Table 3) and the same w_y as above.
///   Kept for comparison with the paper's numbers; see docs/estimator.md.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// Which reading of eq. 20 (the registry's "physical" and "paper" observers).
enum class SensorVariant { kPhysical, kPaper };

struct SensorEstimator {
  Eigen::VectorXd disturbance_weight_k_per_w;  ///< a, applied to d̂ (W)
  Eigen::VectorXd temperature_weight;          ///< w_y, applied to y (°C), sums to 1

  double estimate(const Eigen::Ref<const Eigen::VectorXd>& d_hat_w,
                  const Eigen::Ref<const Eigen::VectorXd>& y_c) const {
    return disturbance_weight_k_per_w.dot(d_hat_w) + temperature_weight.dot(y_c);
  }
};

/// The printed value of a in eq. 20.
inline constexpr double kPaperSensorA = 0.25;

/// Builds a variant. Throws std::invalid_argument for a model without any air conductance.
SensorEstimator makeSensorEstimator(SensorVariant variant, const ThermalModel& model);

}  // namespace tvac::estimator
