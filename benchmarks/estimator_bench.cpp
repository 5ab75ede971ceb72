// Estimator throughput and end-to-end replay. Run from a release build:
//   build/release/benchmarks/bench_estimator
// Targets (issue #2): a DOB + T4-estimator step under 100 ns; replay of a 1,000,000-sample log,
// parse to metrics, under 1 s with memory that stays flat.

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "analysis/log_csv.h"
#include "analysis/replay.h"
#include "estimator/dob_estimator.h"
#include "estimator/estimator.h"
#include "profiles/profile_file.h"
#include "twin/twin.h"

namespace {

using tvac::estimator::ThermalModel;

std::vector<Eigen::Vector4d> measurements(std::size_t n) {
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<Eigen::Vector4d> y;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = -20.0 + 20.0 * std::sin(static_cast<double>(k) * 1e-3);
    y.emplace_back(t + 30 + noise(rng), t + 5 + noise(rng), t + 2 + noise(rng), t + noise(rng));
  }
  return y;
}

void BM_EstimatorStep(benchmark::State& state) {
  const auto m = ThermalModel::paperTable3();
  // Through the interface, as replay and the bench call it.
  const auto est = tvac::estimator::makeEstimator({}, m, 4.0);
  const auto y = measurements(4096);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(est->step(1.0, y[k++ & 4095], 50.0));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EstimatorStep);

// Steps `est` once per iteration on recorded-like readings, the heater at 0.5 W and the pressure
// moving slowly between 20 and 100 kPa (a descent and back over about an hour of 1 s steps).
void stepsWithThePressureMoving(benchmark::State& state, tvac::estimator::Estimator& est) {
  const auto y = measurements(4096);
  std::size_t k = 0;
  for (auto _ : state) {
    const double p = 20.0 + 80.0 * (0.5 + 0.5 * std::cos(static_cast<double>(k & 4095) * 1e-3));
    benchmark::DoNotOptimize(est.step(0.5, y[k++ & 4095], p));
  }
  state.SetItemsProcessed(state.iterations());
}

// The Kalman filter's step through the interface at the bench's 1 s period, the pressure moving
// as in an ascent (the discrete model is rebuilt when f(p) moves 0.2 %): the plain filter (0) and
// the default two-mode IMM (1).
void BM_KalmanStep(benchmark::State& state) {
  const auto m = ThermalModel::paperTable3();
  tvac::estimator::EstimatorSettings s;
  s.name = "kalman";
  // 0: one mode; 1: the default (two modes, the gate); 2: without the gate (as before issue
  // #14); 3: the default with the heater-efficiency state.
  if (state.range(0) == 0) s.kalman.manoeuvre_rate_noise_k2_per_s3 = 0.0;
  if (state.range(0) == 2) s.kalman.gate_sd = 0.0;
  if (state.range(0) == 3) s.kalman.heater_efficiency_noise_per_s = 1e-4;
  stepsWithThePressureMoving(state, *tvac::estimator::makeEstimator(s, m, 1.0));
}
BENCHMARK(BM_KalmanStep)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMicrosecond);

// The fixed-lag smoother's step (kalman-lag, the default filter): the filter's step, the gain of
// the step into the new sample, and a backward pass over the window (lag / period samples).
// Args: the frame period in ms and the lag in s.
void BM_KalmanLagStep(benchmark::State& state) {
  const auto m = ThermalModel::paperTable3();
  tvac::estimator::EstimatorSettings s;
  s.name = "kalman-lag";
  const double period_s = static_cast<double>(state.range(0)) / 1000.0;
  s.kalman.lag_s = static_cast<double>(state.range(1));
  stepsWithThePressureMoving(state, *tvac::estimator::makeEstimator(s, m, period_s));
  state.counters["window"] = s.kalman.lag_s / period_s;
}
BENCHMARK(BM_KalmanLagStep)
    ->Args({4000, 30})
    ->Args({4000, 60})
    ->Args({1000, 60})
    ->Args({100, 60})
    ->Unit(benchmark::kMicrosecond);

// The same step when every step is a new step length (a log stamped to the microsecond with
// jitter): each builds its discrete model (one Van Loan exponential), the cost of a cache miss.
void BM_KalmanStepRebuild(benchmark::State& state) {
  const auto m = ThermalModel::paperTable3();
  tvac::estimator::EstimatorSettings s;
  s.name = "kalman";
  if (state.range(0) == 0) s.kalman.manoeuvre_rate_noise_k2_per_s3 = 0.0;
  const auto est = tvac::estimator::makeEstimator(s, m, 1.0);
  const auto y = measurements(4096);
  std::size_t k = 0;
  for (auto _ : state) {
    const double dt = 1.0 + 1e-6 * static_cast<double>(k % 1000000);
    benchmark::DoNotOptimize(est->stepAfter(dt, 0.5, y[k++ & 4095], 50.0));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_KalmanStepRebuild)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_DisturbanceObserverUpdate(benchmark::State& state) {
  const auto m = ThermalModel::paperTable3();
  tvac::estimator::DisturbanceObserver dob(m, Eigen::VectorXd::Constant(1, 0.05), 4.0);
  const auto y = measurements(4096);
  std::size_t k = 0;
  for (auto _ : state) {
    dob.update(1.0, y[k++ & 4095]);
    benchmark::DoNotOptimize(dob.disturbance().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DisturbanceObserverUpdate);

// A log of `rows` samples every `period_s`: Test I on the twin (its 4 s samples), repeated end
// to end on one time base.
std::string makeLog(std::size_t rows, double period_s = 4.0) {
  const auto path = (std::filesystem::temp_directory_path() /
                     ("tvac-bench-replay-" + std::to_string(rows) + "-" +
                      std::to_string(std::lround(period_s * 1000.0)) + "ms.csv"))
                        .string();
  if (std::filesystem::exists(path)) return path;
  const auto model = ThermalModel::paperTable3();
  std::vector<tvac::twin::TwinSample> one;
  tvac::twin::runTwin(tvac::profiles::loadProfile("builtin:test1"), model, {},
                      [&](const tvac::twin::TwinSample& s) { one.push_back(s); });
  const auto tmp = path + ".part";
  {
    tvac::analysis::LogWriter w(
        tmp, {{"sample_period_s", std::to_string(period_s)}, {"profile", "Test I, tiled"}}, 4);
    for (std::size_t k = 0; k < rows; ++k) {
      auto s = one[k % one.size()];
      s.t_s = period_s * static_cast<double>(k);
      w.write(s);
    }
    w.close();
  }
  std::filesystem::rename(tmp, path);
  return path;
}

double peakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

void BM_Replay(benchmark::State& state) {
  const auto rows = static_cast<std::size_t>(state.range(0));
  const auto path = makeLog(rows);
  const auto model = ThermalModel::paperTable3();
  for (auto _ : state) {
    const auto r = tvac::analysis::replayLog(path, model, {});
    benchmark::DoNotOptimize(r.estimate.whole.rmse_c);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(rows));
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(std::filesystem::file_size(path)));
  state.counters["peak_rss_mb"] = peakRssMb();
}
// Shorter logs first: the peak RSS after each shows whether memory grows with the length.
BENCHMARK(BM_Replay)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);

// 24 hours at 10 Hz (864,000 rows), replayed by the Kalman filter (0) and the smoother (1); the
// smoother's memory is its packed inputs, the rows it scores and sqrt(N) checkpoints. Run alone
// (--benchmark_filter=ReplayDay/1) for the smoother's own peak RSS.
void BM_ReplayDay(benchmark::State& state) {
  const std::size_t rows = 864000;
  const auto path = makeLog(rows, 0.1);
  const auto model = ThermalModel::paperTable3();
  tvac::analysis::ReplayOptions o;
  o.estimator.name = state.range(0) == 0 ? "kalman" : "rts";
  const double before = peakRssMb();
  for (auto _ : state) {
    const auto r = tvac::analysis::replayLog(path, model, o);
    benchmark::DoNotOptimize(r.estimate.whole.rmse_c);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(rows));
  state.counters["peak_rss_mb"] = peakRssMb();
  state.counters["bytes_per_sample"] = (peakRssMb() - before) * 1048576.0 / rows;
}
BENCHMARK(BM_ReplayDay)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
