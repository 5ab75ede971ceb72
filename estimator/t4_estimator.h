#pragma once
/// The live estimate of the atmosphere temperature: disturbance observer + sensor estimator.

#include <Eigen/Core>

#include "estimator/disturbance_observer.h"
#include "estimator/sensor_estimator.h"

namespace tvac::estimator {

/// Settings that select an estimator; defaults are the ones simulation favoured (ESTIMATOR.md).
struct EstimatorSettings {
  std::string variant = "physical";
  double gain_w_per_k_s = 0.05;
  InitialState initial = InitialState::kFirstMeasurement;
};

class T4Estimator {
 public:
  T4Estimator(const ThermalModel& model, const EstimatorSettings& settings, double period_s)
      : observer_(model, Eigen::VectorXd::Constant(1, settings.gain_w_per_k_s), period_s,
                  settings.initial),
        sensor_(makeSensorEstimator(settings.variant, model)) {}

  /// One sample: heater power and node temperatures in, T̂4 (°C) out.
  double step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& y_c) {
    observer_.update(heater_w, y_c);
    return sensor_.estimate(observer_.disturbance(), y_c);
  }

  void reset() { observer_.reset(); }
  const DisturbanceObserver& observer() const { return observer_; }
  const SensorEstimator& sensor() const { return sensor_; }

 private:
  DisturbanceObserver observer_;
  SensorEstimator sensor_;
};

}  // namespace tvac::estimator
