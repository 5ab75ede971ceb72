#include "estimator/sensor_estimator.h"

#include <stdexcept>

namespace tvac::estimator {

std::vector<std::string> sensorEstimatorNames() { return {"physical", "paper"}; }

SensorEstimator makeSensorEstimator(std::string_view name, const ThermalModel& model) {
  const double total = model.totalAirConductance();
  if (!(total > 0.0)) {
    throw std::invalid_argument(
        "sensor estimator: the model has no conductance to the atmosphere, so T4 cannot be "
        "estimated");
  }
  SensorEstimator s;
  s.name = std::string(name);
  s.temperature_weight = model.parameters().air_conductance_w_per_k / total;
  if (name == "physical") {
    s.disturbance_weight_k_per_w = Eigen::VectorXd::Constant(model.size(), 1.0 / total);
  } else if (name == "paper") {
    s.disturbance_weight_k_per_w = Eigen::VectorXd::Constant(model.size(), kPaperSensorA);
  } else {
    std::string known;
    for (const auto& n : sensorEstimatorNames()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown estimator '" + std::string(name) +
                                "'; choose one of: " + known);
  }
  return s;
}

}  // namespace tvac::estimator
