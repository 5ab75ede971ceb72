#include "estimator/estimator.h"

#include <algorithm>
#include <stdexcept>

#include "estimator/dob_estimator.h"
#include "estimator/kalman.h"

namespace tvac::estimator {

std::vector<std::string> estimatorNames() {
  auto names = sensorEstimatorNames();
  names.push_back("kalman");
  return names;
}

std::unique_ptr<Estimator> makeEstimator(const EstimatorSettings& settings,
                                         const ThermalModel& model, double period_s) {
  if (settings.name == "rts") {
    throw std::invalid_argument(
        "'rts' is the fixed-interval smoother: it needs the whole record, so it runs in replay "
        "(tvac-bench replay LOG --estimator rts), not live");
  }
  if (settings.name == "kalman") {
    return std::make_unique<KalmanT4Estimator>(model, settings.kalman, period_s);
  }
  const auto names = estimatorNames();
  if (std::find(names.begin(), names.end(), settings.name) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown estimator '" + settings.name + "'; choose one of: " +
                                known + " (and 'rts', the smoother, in replay)");
  }
  // The others are the paper's observer with one of the sensor estimators.
  return std::make_unique<DobT4Estimator>(model, settings, period_s);
}

}  // namespace tvac::estimator
