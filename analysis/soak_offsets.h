#pragma once
/// Sensor offsets from the soaks a campaign record holds (estimator/sensor_offsets.h): each run's
/// opening segment, its frames with a fresh reference reading.

#include <cstdint>
#include <string>
#include <vector>

#include "estimator/sensor_offsets.h"
#include "estimator/thermal_model.h"

namespace tvac::analysis {

struct RunSoakOffsets {
  std::int64_t run_id = 0;
  std::string profile;
  estimator::SoakOffsets offsets;
};

/// Every run of the record (or run `run_id` if > 0): what its opening segment says about the
/// sensors of `model`'s payload (the heater's warming by the model's air law, else
/// `pressure_exponent`). InputError for a missing file or run.
std::vector<RunSoakOffsets> recordSoakOffsets(const std::string& db_path,
                                              const estimator::ThermalModel& model,
                                              std::int64_t run_id = 0,
                                              double pressure_exponent = 0.317);

}  // namespace tvac::analysis
