#include "estimator/estimator.h"

#include <stdexcept>

#include "estimator/dob_estimator.h"

namespace tvac::estimator {

std::vector<std::string> estimatorNames() { return sensorEstimatorNames(); }

std::unique_ptr<Estimator> makeEstimator(const EstimatorSettings& settings,
                                         const ThermalModel& model, double period_s) {
  // Every estimator so far is the paper's observer with one of the sensor estimators; an
  // unknown name is reported by makeSensorEstimator with the list of known ones.
  return std::make_unique<DobT4Estimator>(model, settings, period_s);
}

}  // namespace tvac::estimator
