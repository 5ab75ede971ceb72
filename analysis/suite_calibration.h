#pragma once
/// The calibration of one payload as a test engineer would run it, on the offline twin: the
/// "calibrated" estimator of the scenario suite (bench/suite.h; docs/estimator.md, section 8.5).
/// In the solver-linking target (tvac_bench_identify), so the suite itself does not link them.

#include <optional>

#include "analysis/suite.h"
#include "analysis/suite_tune.h"
#include "identify/identify.h"

namespace tvac::analysis {

/// Test I and Test III without its unknown heat load (identify has no place for heat it is not
/// told of), recorded at 1 s as the bench records them (the reference probe with its lag, the
/// sensors' noise and resolution, the gauge's noise), then identify from `prior` with the probe's
/// lag removed. The payload is the truth the suite hands over (its parameters and air law).
/// The two runs of that calibration, as identify takes them (the probe's lag removed).
std::vector<estimator::IdentificationRun> twinCalibrationRuns(
    const estimator::ThermalParameters& truth, const twin::TwinConfig& payload);

/// With `tune`, the Kalman filter is then tuned on the suite too (bench/suite_tune.h), flown by
/// payloads drawn from the fit, plus the two calibration runs as recorded runs (tvac-bench
/// calibrate's second step); a refused tune keeps the default settings.
SuiteCalibration twinCalibration(const estimator::ThermalModel& prior,
                                 const estimator::IdentificationOptions& options = {},
                                 std::optional<SuiteTuneOptions> tune = std::nullopt);

}  // namespace tvac::analysis
