#include "analysis/suite_calibration.h"

#include <algorithm>

#include "analysis/calibration.h"
#include "estimator/registry.h"
#include "profiles/chamber_profile.h"
#include "profiles/profile_file.h"
#include "twin/twin.h"

namespace tvac::analysis {

std::vector<estimator::IdentificationRun> twinCalibrationRuns(
    const estimator::ThermalParameters& truth, const twin::TwinConfig& payload) {
  std::vector<estimator::IdentificationRun> runs;
  for (const char* spec : {"builtin:test1", "builtin:test3"}) {
    auto profile = profiles::loadProfile(spec);
    std::erase_if(profile.disturbances, [](const profiles::Disturbance& x) {
      return x.kind == profiles::DisturbanceKind::kHeatLoad;
    });
    twin::TwinConfig config = payload;
    config.mismatch = 0.0;  // the model handed to the twin is the truth itself
    config.sample_period_s = 1.0;
    config.faults = {};
    estimator::IdentificationRun run;
    run.name = profile.name;
    run.period_s = config.sample_period_s;
    twin::runTwin(profile, estimator::ThermalModel(truth), config, [&](const twin::TwinSample& s) {
      run.heater_w.push_back(s.heater_w);
      run.t4_c.push_back(s.reference_c);
      run.pressure_kpa.push_back(s.pressure_kpa);
      run.node_c.push_back(s.node_c);
    });
    runs.push_back(estimator::withProbeLagRemoved(run, config.probe_time_constant_s));
  }
  return runs;
}

SuiteCalibration twinCalibration(const estimator::ThermalModel& prior,
                                 const estimator::IdentificationOptions& options,
                                 std::optional<SuiteTuneOptions> tune) {
  return [prior, options, tune](const estimator::ThermalParameters& truth,
                                const twin::TwinConfig& payload) {
    const auto runs = twinCalibrationRuns(truth, payload);
    const auto result = estimator::identifyModel(prior, runs, options);
    SuiteCalibrated out{estimator::ThermalModel(result.parameters), std::nullopt};
    if (tune) {
      const auto record =
          checkHeldOut(result, prior.parameters(), options.pressure_exponent, runs, {}).record;
      const auto start = estimator::kalmanFilterSettings();
      // With the two runs it was identified on as the recorded runs, as `calibrate` does: they
      // enter the cost and the refusal rule.
      const auto tuned =
          tuneOnSuite(out.model, record, start, runs, *tune, [](const std::string&) {});
      out.kalman = tuned.settings.kalman;
    }
    return out;
  };
}

}  // namespace tvac::analysis
