#pragma once
/// The interface every live T4 estimator implements, and the factory that builds one by name.
/// Today: the paper's disturbance observer with the "physical" or the "paper" sensor estimator.
/// Later estimators (a Kalman filter, a smoother) come in behind the same interface.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "estimator/disturbance_observer.h"
#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// Settings that select and tune an estimator; the defaults are the ones simulation favoured
/// (ESTIMATOR.md).
struct EstimatorSettings {
  std::string name = "physical";  ///< see estimatorNames()
  /// Observer gain G, W/(K s): one value for every node, or one per node.
  Eigen::VectorXd gain_w_per_k_s = Eigen::VectorXd::Constant(1, 0.05);
  InitialState initial = InitialState::kFirstMeasurement;
};

class Estimator {
 public:
  virtual ~Estimator() = default;

  /// One sample, evenly spaced at the period the estimator was built for: the heater power
  /// (held until the next sample), the node temperatures (°C) and the chamber pressure (kPa;
  /// NaN when unknown). Returns the T4 estimate for this sample, °C.
  virtual double step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                      double pressure_kpa) = 0;

  /// Forgets every sample; the next step() starts over.
  virtual void reset() = 0;

  virtual std::string name() const = 0;
};

/// Names makeEstimator() accepts.
std::vector<std::string> estimatorNames();

/// Builds the named estimator for `model` at a sample period. Throws std::invalid_argument for
/// an unknown name (listing the known ones) or bad settings.
std::unique_ptr<Estimator> makeEstimator(const EstimatorSettings& settings,
                                         const ThermalModel& model, double period_s);

}  // namespace tvac::estimator
