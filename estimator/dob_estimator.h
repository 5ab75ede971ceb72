#pragma once
/// The paper's live estimator: disturbance observer (eq. 2-5) + T4 sensor estimator (eq. 6-7,
/// 19-22). The pressure is not used: the paper's model has constant conductances.

#include "estimator/disturbance_observer.h"
#include "estimator/estimator.h"
#include "estimator/sensor_estimator.h"

namespace tvac::estimator {

class DobT4Estimator final : public Estimator {
 public:
  /// `variant` selects the sensor estimator; `name` is the registry row's.
  DobT4Estimator(const ThermalModel& model, const EstimatorSettings& settings, double period_s,
                 SensorVariant variant, std::string name)
      : observer_(model, settings.gain_w_per_k_s, period_s, settings.initial),
        sensor_(makeSensorEstimator(variant, model)),
        name_(std::move(name)) {}

  double step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
              double /*pressure_kpa*/ = 0.0) override {
    observer_.update(heater_w, node_c);
    return sensor_.estimate(observer_.disturbance(), node_c);
  }

  double stepAfter(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                   double /*pressure_kpa*/) override {
    observer_.updateAfter(dt_s, heater_w, node_c);
    return sensor_.estimate(observer_.disturbance(), node_c);
  }

  void reset() override { observer_.reset(); }
  std::string name() const override { return name_; }

  const DisturbanceObserver& observer() const { return observer_; }
  const SensorEstimator& sensor() const { return sensor_; }

 private:
  DisturbanceObserver observer_;
  SensorEstimator sensor_;
  std::string name_;
};

}  // namespace tvac::estimator
