// The lab's figures (issue #16). Run from a release build:
//   build/release/benchmarks/bench_lab
// (it starts a broker and a database of its own unless TVAC_LAB_DIR names running ones).
// BM_TelemetrySample: what a sample costs the tick thread: its JSON and the queue (target: far
// under 0.2 ms; bench_live's BM_LiveRunLab measures the tick's p99 with and without the lab).
// BM_Sync: samples per second copied into the lab database by one sync (COPY); target 100,000.

#include <benchmark/benchmark.h>
#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "lab/lab_database.h"
#include "lab/payloads.h"
#include "lab/telemetry.h"
#include "lab_servers.h"
#include "record/reader.h"
#include "record/schema.h"
#include "record/writer.h"

namespace {

using namespace tvac;

void BM_TelemetrySample(benchmark::State& state) {
  const auto lab = benchmarks::labBench("bench-benchmark");
  lab::TelemetryOptions o;
  o.broker = lab.broker;
  o.bench = "bench-benchmark";
  o.password = lab.passwords.mqtt_password;
  lab::Telemetry t(o);
  if (t.waitConnected(std::chrono::seconds(5))) {
    state.SkipWithError("the broker does not answer");
    return;
  }
  record::Sample s;
  const std::vector<std::pair<std::string, double>> companions{{"dob", 1.5}, {"rts", 2.5}};
  std::int64_t n = 0;
  for (auto _ : state) {
    s.t_s = 0.02 * static_cast<double>(n);
    s.payload_seq = static_cast<std::uint32_t>(n++);
    t.sample("00000000-0000-4000-8000-000000000000",
             lab::sampleJson(s, "ascent", "kalman", companions));
    // A 50 Hz payload, at 100x: the queue drains between samples as it does live.
    if (n % 64 == 0) std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  const auto c = t.counters();
  state.counters["published"] = static_cast<double>(c.published);
  state.counters["dropped"] = static_cast<double>(c.dropped);
  state.SetItemsProcessed(n);
}
BENCHMARK(BM_TelemetrySample)->Unit(benchmark::kMicrosecond);

// A record of `n` samples (and a companion's estimate each), written once.
std::string makeRecord(std::int64_t n) {
  const auto path =
      (std::filesystem::temp_directory_path() / ("tvac-bench-sync-" + std::to_string(n) + ".db"))
          .string();
  if (std::filesystem::exists(path)) return path;
  record::Recorder rec(path);
  rec.setCampaign("sync-bench", "", "SN-BENCH", "", "", "[campaign]\n");
  const auto run = rec.beginRun(0, "p", "spec", "", "", "", "bench");
  record::Sample s;
  for (std::int64_t i = 0; i < n; ++i) {
    s.t_s = 0.02 * static_cast<double>(i);
    s.payload_seq = static_cast<std::uint32_t>(i);
    for (int k = 0; k < 4; ++k) s.node_c[k] = 20.0 - 1e-4 * static_cast<double>(i + k);
    s.estimate_c = 19.0 - 1e-4 * static_cast<double>(i);
    rec.sample(run, s);
  }
  rec.endRun(run, record::RunState::kPassed, "bench");
  return path;
}

void BM_Sync(benchmark::State& state) {
  const std::int64_t n = state.range(0);
  const auto master = makeRecord(n);
  const auto who = benchmarks::labBench("bench-benchmark");
  lab::LabDatabase db(who.database, who.passwords.database_password);
  int copy = 0;
  for (auto _ : state) {
    // Each sync gets a record the lab has not seen: a copy with new UUIDs (not timed).
    state.PauseTiming();
    const auto path = master + ".copy" + std::to_string(copy++);
    std::filesystem::copy_file(master, path, std::filesystem::copy_options::overwrite_existing);
    sqlite3* h = nullptr;
    sqlite3_open(path.c_str(), &h);
    const std::string sql = std::string("UPDATE runs SET uuid = ") + record::uuidSql() +
                            "; UPDATE campaign SET uuid = " + record::uuidSql() + ";";
    sqlite3_exec(h, sql.c_str(), nullptr, nullptr, nullptr);
    sqlite3_close(h);
    state.ResumeTiming();
    const auto r = db.sync(path, "bench-benchmark");
    if (r.samples != n) state.SkipWithError("not every sample was copied");
    state.PauseTiming();
    std::filesystem::remove(path);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_Sync)->Arg(1000)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();

// A sync during a long run, when little is new: what the bench's sync thread pays every 2 s once
// the lab holds a run of `n` samples (10 new ones each round). Target: flat in n.
void BM_SyncAgain(benchmark::State& state) {
  const std::int64_t n = state.range(0);
  const auto path = makeRecord(n) + ".again";
  std::filesystem::copy_file(makeRecord(n), path,
                             std::filesystem::copy_options::overwrite_existing);
  {
    sqlite3* h = nullptr;
    sqlite3_open(path.c_str(), &h);
    const std::string sql = std::string("UPDATE runs SET uuid = ") + record::uuidSql() +
                            ", state = 'running'; UPDATE campaign SET uuid = " + record::uuidSql() +
                            ";";
    sqlite3_exec(h, sql.c_str(), nullptr, nullptr, nullptr);
    sqlite3_close(h);
  }
  const auto who = benchmarks::labBench("bench-benchmark");
  lab::LabDatabase db(who.database, who.passwords.database_password);
  db.sync(path, "bench-benchmark");
  record::Recorder rec(path);
  const auto run = rec.runs().at(0).id;
  record::Sample s;
  std::int64_t i = n;
  for (auto _ : state) {
    state.PauseTiming();
    for (int k = 0; k < 10; ++k, ++i) {
      s.t_s = 0.02 * static_cast<double>(i);
      rec.sample(run, s);
    }
    rec.commit();
    state.ResumeTiming();
    if (db.sync(path, "bench-benchmark").samples != 10) state.SkipWithError("not 10 new samples");
  }
}
BENCHMARK(BM_SyncAgain)->Arg(1000)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
