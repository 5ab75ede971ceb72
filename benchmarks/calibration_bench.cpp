// Calibration speed (issue #15). Run from a release build:
//   build/release/benchmarks/bench_calibration
// Targets: identify on two 25-minute runs at 1 s frames (Test I and III of the twin, a payload
// 20 % off Table 3 with a radiative-floor air law) under 2 s on one core, both air laws fitted;
// the Kalman filter tuned on the scenario suite (24 flights at 1 s) under 30 s.

#include <benchmark/benchmark.h>

#include "analysis/suite_calibration.h"
#include "analysis/suite_tune.h"
#include "estimator/io/model_file.h"
#include "identify/identify.h"
#include "twin/twin.h"

namespace {

using namespace tvac;

std::vector<estimator::IdentificationRun> twinRuns() {
  twin::TwinConfig config;
  config.seed = 4;
  config.air_pressure_floor = 0.3;
  config.air_pressure_exponent = 0.5;
  const auto truth = twin::perturbedParameters(estimator::ThermalModel::paperTable3().parameters(),
                                               0.2, config.seed);
  return analysis::twinCalibrationRuns(truth, config);
}

void BM_Identify(benchmark::State& state) {
  const auto runs = twinRuns();
  estimator::IdentificationOptions o;
  o.law = state.range(0) ? estimator::AirLawForm::kChoose : estimator::AirLawForm::kPower;
  std::size_t samples = 0;
  for (const auto& r : runs) samples += r.node_c.size();
  for (auto _ : state) {
    const auto r = estimator::identifyModel(estimator::ThermalModel::paperTable3(), runs, o);
    benchmark::DoNotOptimize(r.final_rmse_c);
    state.counters["iterations"] = r.iterations;
  }
  state.counters["samples"] = static_cast<double>(samples);
}
BENCHMARK(BM_Identify)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_TuneOnSuite(benchmark::State& state) {
  const auto model = estimator::ThermalModel::paperTable3();
  estimator::EstimatorSettings start;
  start.name = "kalman";
  analysis::SuiteTuneOptions o;
  o.max_evaluations = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const auto r =
        analysis::tuneOnSuite(model, std::nullopt, start, {}, o, [](const std::string&) {});
    benchmark::DoNotOptimize(r.tune.cost_c);
    state.counters["flights"] = static_cast<double>(r.flights);
    state.counters["evaluations"] = r.tune.evaluations;
  }
}
BENCHMARK(BM_TuneOnSuite)->Arg(60)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
