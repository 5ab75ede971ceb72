#include "estimator/sensor_estimator.h"

#include <stdexcept>

namespace tvac::estimator {

SensorEstimator makeSensorEstimator(SensorVariant variant, const ThermalModel& model) {
  const double total = model.totalAirConductance();
  if (!(total > 0.0)) {
    throw std::invalid_argument(
        "sensor estimator: the model has no conductance to the atmosphere, so T4 cannot be "
        "estimated");
  }
  SensorEstimator s;
  s.temperature_weight = model.parameters().air_conductance_w_per_k / total;
  s.disturbance_weight_k_per_w = Eigen::VectorXd::Constant(
      model.size(), variant == SensorVariant::kPhysical ? 1.0 / total : kPaperSensorA);
  return s;
}

}  // namespace tvac::estimator
