// Report generation from a campaign record (issue #5). Run from a release build:
//   build/release/benchmarks/bench_report
// BM_Report/1500: a 25-minute test at 1 Hz (target under 1 s for all three formats);
// BM_Report/864000: a 24-hour record at 10 Hz (target under 10 s, memory well under 1 GiB).
// The record is written once per size with the Recorder (not timed). peak_rss_mb is the
// process's peak resident set during the report alone (VmHWM, reset through
// /proc/self/clear_refs before it), so it includes the Qt libraries and the SQLite cache.

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "bench/sequencer.h"
#include "common/text_file.h"
#include "estimator/io/model_file.h"
#include "profiles/profile_file.h"
#include "reports/report_writer.h"

namespace {

using namespace tvac;
namespace fs = std::filesystem;

void writeRecord(const std::string& db, long samples, double rate_hz) {
  const std::string config =
      readTextFile(std::string(TVAC_SOURCE_DIR) + "/campaigns/simulated.toml");
  bench::Recorder rec(db);
  rec.setCampaign("benchmark", "", "", "", "", config);
  const auto run =
      rec.beginRun(0, "Test I", "builtin:test1", profiles::profileText("builtin:test1"), config,
                   estimator::formatModelFile(estimator::defaultModelFile()), "bench");
  const long per_segment = samples / 6 + 1;
  for (long k = 0; k < samples; ++k) {
    bench::AlignedSample s;
    s.t_s = static_cast<double>(k) / rate_hz;
    s.payload_seq =
        static_cast<std::uint32_t>(k);  // the payload's own stamps, as a real one sends them
    s.payload_t_ms = static_cast<std::uint64_t>(std::llround(1000.0 * s.t_s));
    s.segment = static_cast<int>(k / per_segment);
    const double x = static_cast<double>(k) / static_cast<double>(samples);
    s.reference_c = 20.0 - 60.0 * x + 3.0 * std::sin(static_cast<double>(k) / 500.0);
    s.node_c[3] = 0.5 * s.reference_c + 5.0;
    s.node_c[0] = s.node_c[1] = s.node_c[2] = 20.0 - 10.0 * x;
    s.estimate_c = s.reference_c + std::sin(static_cast<double>(k) / 370.0);
    s.pressure_kpa = 100.0 - 80.0 * x;
    s.heater_w = k % 1000 < 500 ? 2.0 : 0.0;
    rec.sample(run, s);
    if (k % 100000 == 0) rec.commit();
  }
  rec.endRun(run, bench::RunState::kPassed, "");
}

std::string makeRecord(long samples, double rate_hz) {
  const auto dir = fs::temp_directory_path() / "tvac-bench-report";
  fs::create_directories(dir);
  const auto db = (dir / ("record-stamped-" + std::to_string(samples) + ".db")).string();
  if (fs::exists(db)) return db;  // written whole by an earlier run (renamed into place)
  const auto part = db + ".part";
  for (const char* s : {"", "-wal", "-shm", ".lock"}) fs::remove(part + s);
  writeRecord(part, samples, rate_hz);
  for (const char* s : {"-wal", "-shm", ".lock"}) fs::remove(part + s);
  fs::rename(part, db);
  return db;
}

long peakRssKb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

void BM_Report(benchmark::State& state) {
  const long samples = state.range(0);
  const std::string db = makeRecord(samples, samples > 100000 ? 10.0 : 1.0);
  const auto out = (fs::temp_directory_path() / "tvac-bench-report" / "out").string();
  std::ofstream("/proc/self/clear_refs") << "5";  // reset the peak resident set
  for (auto _ : state) {
    const auto files = reports::writeTestReport(db, 1, out, reports::Formats{});
    benchmark::DoNotOptimize(files.data());
  }
  state.counters["peak_rss_mb"] = static_cast<double>(peakRssKb()) / 1024.0;
  state.counters["samples"] = static_cast<double>(samples);
}
BENCHMARK(BM_Report)->Arg(1500)->Arg(864000)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
