// The live bench's figures (issue #4). Run from a release build:
//   build/release/benchmarks/bench_live
// BM_LiveRun runs a 20 s real-time test (speed 1) on the simulators, which run in another
// thread of this process; cpu_percent is the sequencer thread's own CPU time over the wall time
// (the simulators' CPU is not counted). Targets: under 2 % of a core at a 1 Hz payload, under
// 10 % at 50 Hz; latency from a frame's arrival to its estimate recorded, p99 under 5 ms.
// BM_LiveRun/RATE/1: the same with the lab's link (telemetry on a broker, the record synced into
// a lab database; lab_servers.h starts them): the tick's p99 with and without it (issue #16:
// publishing adds under 0.2 ms at 50 Hz).
// BM_RecorderInsert: samples per second into SQLite (WAL, one commit a second); target 200,000.
// BM_LockstepCampaign: the shipped Test I-III campaign (campaigns/simulated.toml) on simulators in
// lockstep, as `tvac-bench run --simulate` runs it: simulated seconds per real second (issue #25;
// the window's figure is bench_gui's BM_LockstepCampaignInTheWindow).

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "apps/lab_link.h"
#include "apps/start_simulators.h"
#include "bench/campaign_run.h"
#include "bench/sequencer.h"
#include "campaign/campaign.h"
#include "lab_servers.h"
#include "record/reader.h"
#include "reports/report_writer.h"
#include "sim/server.h"

namespace {

using namespace tvac;

double threadCpu_s() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void BM_LiveRun(benchmark::State& state) {
  const double rate_hz = static_cast<double>(state.range(0));
  // 0: no lab; 1: telemetry and sync; 2: telemetry only; 3: sync only.
  const auto lab_mode = state.range(1);
  const bool with_lab = lab_mode != 0;
  const auto dir = std::filesystem::temp_directory_path() / "tvac-bench-live";
  std::filesystem::create_directories(dir);
  const auto model = estimator::ThermalModel::paperTable3();
  sim::SimOptions o;
  o.dir = (dir / "sim").string();
  o.payload_rate_hz = rate_hz;
  sim::BackgroundSim simulators(model, o);

  const auto profile = (dir / "soak.toml").string();
  std::ofstream(profile)
      << "[profile]\nname = \"soak\"\nstart_temperature_c = 20\n"
         "start_pressure_kpa = 100\n[[segment]]\ntype = \"soak\"\nduration_s = 20\n";
  std::string text =
      "[campaign]\nname = \"live\"\n[run]\npayload_period_s = " + std::to_string(1.0 / rate_hz) +
      "\n";
  for (const auto& [role, driver] :
       std::vector<std::pair<std::string, std::string>>{{"chamber", "watlow-f4t"},
                                                        {"gauge", "pfeiffer-tpg"},
                                                        {"reference", "fluke-1529"},
                                                        {"payload", "tvac-payload"}}) {
    text += "[instruments." + role + "]\ndriver = \"" + driver + "\"\nconnection = \"pty:" + o.dir +
            "/" + role + "\"\n";
  }
  text += "[[test]]\nprofile = \"" + profile + "\"\n";
  if (with_lab) {
    const auto lab = benchmarks::labBench("live-bench");
    text += "[lab]\nbench = \"live-bench\"\nsecrets = \"" + lab.secrets + "\"\n";
    if (lab_mode != 3) text += "broker = \"" + lab.broker + "\"\n";
    if (lab_mode != 2) text += "database = \"" + lab.database + "\"\n";
  }
  const auto c = campaign::parseCampaign(text, (dir / "live.toml").string());

  for (auto _ : state) {
    const auto db = (dir / "live.db").string();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
    bench::Recorder rec(db);
    auto in = bench::makeInstruments(c);
    bench::RealClock clock(1.0);
    bench::Control control;
    bench::Sequencer seq(c, in, rec, clock, control, nullptr);
    std::ostringstream lab_out;
    std::unique_ptr<bench::RunObserver> link;
    if (with_lab) link = apps::makeLabLink(*c.lab, c, db, lab_out);
    seq.observe(link.get());
    const double cpu0 = threadCpu_s();
    const auto t0 = std::chrono::steady_clock::now();
    const auto out = seq.runTest(0);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = threadCpu_s() - cpu0;
    state.counters["cpu_percent"] = 100.0 * cpu / wall;
    state.counters["latency_p50_ms"] = out.latency_p50_ms;
    state.counters["latency_p99_ms"] = out.latency_p99_ms;
    state.counters["latency_max_ms"] = out.latency_max_ms;
    state.counters["samples"] = static_cast<double>(out.samples);
    if (out.state != bench::RunState::kPassed) state.SkipWithError(out.reason.c_str());
  }
}
BENCHMARK(BM_LiveRun)
    ->Args({1, 0})
    ->Args({50, 0})
    ->Args({50, 1})
    ->Args({50, 2})
    ->Args({50, 3})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

void BM_RecorderInsert(benchmark::State& state) {
  const auto db = (std::filesystem::temp_directory_path() / "tvac-bench-insert.db").string();
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
  bench::Recorder rec(db);
  const auto run = rec.beginRun(0, "bench", "bench", "", "", "", "bench");
  bench::AlignedSample s;
  std::int64_t n = 0;
  for (auto _ : state) {
    s.t_s = static_cast<double>(n) * 0.02;
    s.payload_seq = static_cast<std::uint32_t>(n);
    s.node_c[3] = 20.0 + 1e-3 * static_cast<double>(n % 1000);
    rec.sample(run, s);
    rec.commitIfDue();
    ++n;
  }
  rec.commit();
  state.SetItemsProcessed(n);
}
BENCHMARK(BM_RecorderInsert);

void BM_LockstepCampaign(benchmark::State& state) {
  const auto db =
      (std::filesystem::temp_directory_path() / "tvac-bench-lockstep-campaign.db").string();
  for (auto _ : state) {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
    bench::RunOptions o;
    o.campaign_path = std::string(TVAC_SOURCE_DIR) + "/campaigns/simulated.toml";
    o.simulate = true;
    o.start_simulators = apps::startSimulators;
    o.db_path = db;
    if (state.range(0) == 1) {
      auto hooks = reports::reportAsTestsEnd(reports::Formats{});
      o.after_test = std::move(hooks.after_test);
      o.after_campaign = std::move(hooks.after_campaign);
    }
    double total_s = 0.0;
    std::size_t samples = 0;
    bench::Control control;
    std::ostringstream out;
    const auto t0 = std::chrono::steady_clock::now();
    const int code = bench::runCampaign(o, control, out);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const tvac::record::RecordReader r(db);
    for (const auto& run : r.runs()) {
      total_s += run.last_t_s;
      samples += static_cast<std::size_t>(run.samples);
    }
    state.counters["simulated_s"] = total_s;
    state.counters["sim_s_per_real_s"] = total_s / wall;
    state.counters["samples"] = static_cast<double>(samples);
    if (code != 0) state.SkipWithError(out.str().c_str());
  }
}
// Arg 0: no reports (`run --no-report`); 1: each test's reports as it ends (PDF, HTML, JSON), as
// the window writes them.
BENCHMARK(BM_LockstepCampaign)
    ->Arg(0)
    ->Arg(1)
    ->Iterations(3)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
