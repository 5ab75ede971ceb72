// The lab at scale (docs/lab.md, "Scale"): N1 benches at 1 Hz and N50 at 50 Hz, for S seconds of
// real time, into one broker and one database (scripts/lab-servers.sh: a fresh pair unless
// TVAC_LAB_DIR names a running one). Each bench is what the lab sees of one: its own MQTT user
// and database role, a SQLite record written at its rate (a sample each tick, committed each
// second as the bench does), a Telemetry client publishing every sample, and a sync every 2 s
// as LabSync does. The instruments and simulators are left out: this measures the lab's side.
//
// Counters: samples written; lost on the broker (a desk subscriber counts what arrived); lost in
// the database (after the last sync, the lab's rows against the records'); sync lag p50/p99 (a
// sample's write to the commit of the sync that copied it); CPU of the broker and of the
// database's processes (share of one core over the run).
//
//   build/release/benchmarks/bench_lab_scale --benchmark_filter='BM_LabScale/50/5/600'

#include <benchmark/benchmark.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "lab/lab_database.h"
#include "lab/payloads.h"
#include "lab/telemetry.h"
#include "lab_servers.h"
#include "record/writer.h"

namespace {

using namespace tvac;
using Clock = std::chrono::steady_clock;

// CPU seconds (user + system) of the processes whose command name is `name`, with what their
// reaped children used (a database backend that ended between two readings is in its
// postmaster's children's time).
double cpuSeconds(const std::string& name) {
  double ticks = 0;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const auto pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "stat");
    std::string stat;
    std::getline(in, stat);
    const auto open = stat.find('('), close = stat.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    if (stat.substr(open + 1, close - open - 1) != name) continue;
    std::istringstream rest(stat.substr(close + 2));
    std::string field;
    // Fields 14-17 of proc(5): utime, stime, cutime, cstime.
    for (int i = 3; i <= 17 && rest >> field; ++i) {
      if (i >= 14) ticks += std::stod(field);
    }
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct Bench {
  std::string id, db_path, run_uuid;
  double rate_hz = 1;
  benchmarks::LabBench who;
  std::vector<Clock::time_point> written;  // per sample, guarded by mu
  std::mutex mu;
  std::vector<double> lags_s;  // the sync thread's
  std::int64_t lab_samples = 0;
};

void writer(Bench& b, const std::atomic<bool>& stop) {
  record::Recorder rec(b.db_path);
  rec.setCampaign("scale " + b.id, "op", "SN-" + b.id, "chamber", "", "[campaign]\n");
  const auto run = rec.beginRun(0, "soak", "soak", "", "cfg", "model", "scale");
  {
    std::lock_guard lock(b.mu);
    b.run_uuid = rec.runUuid(run);
  }
  rec.commit();
  lab::TelemetryOptions o;
  o.broker = b.who.broker;
  o.bench = b.id;
  o.password = b.who.passwords.mqtt_password;
  lab::Telemetry t(o);
  (void)t.waitConnected(std::chrono::seconds(5));
  const auto period = std::chrono::duration<double>(1.0 / b.rate_hz);
  const auto start = Clock::now();
  auto last_commit = start;
  std::vector<Clock::time_point> pending;
  for (std::int64_t k = 0; !stop; ++k) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(period * k));
    record::Sample s;
    s.t_s = static_cast<double>(k) / b.rate_hz;
    for (int n = 0; n < 4; ++n) s.node_c[n] = 20.0 + 0.1 * n;
    s.reference_c = 20.0;
    s.estimate_c = 20.05;
    s.pressure_kpa = 100.0;
    rec.sample(run, s);
    pending.push_back(Clock::now());
    t.sample(b.run_uuid, lab::sampleJson(s, "soak", "kalman", {}));
    if (Clock::now() - last_commit >= std::chrono::seconds(1)) {
      rec.commit();
      last_commit = Clock::now();
      std::lock_guard lock(b.mu);
      b.written.insert(b.written.end(), pending.begin(), pending.end());
      pending.clear();
    }
  }
  rec.commit();
  std::lock_guard lock(b.mu);
  b.written.insert(b.written.end(), pending.begin(), pending.end());
}

void syncer(Bench& b, const std::atomic<bool>& stop) {
  lab::LabDatabase db(b.who.database, b.who.passwords.database_password);
  auto once = [&] {
    if (!std::filesystem::exists(b.db_path)) return;
    const auto r = db.sync(b.db_path, b.id);
    const auto done = Clock::now();
    std::lock_guard lock(b.mu);
    for (std::int64_t i = b.lab_samples;
         i < b.lab_samples + r.samples && i < static_cast<std::int64_t>(b.written.size()); ++i)
      b.lags_s.push_back(std::chrono::duration<double>(done - b.written[i]).count());
    b.lab_samples += r.samples;
  };
  while (!stop) {
    for (int i = 0; i < 20 && !stop; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    try {
      once();
    } catch (const std::exception&) {
      // a record being created: the next round
    }
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

void BM_LabScale(benchmark::State& state) {
  const int slow = static_cast<int>(state.range(0)), fast = static_cast<int>(state.range(1));
  const int seconds = static_cast<int>(state.range(2));
  const auto& lab = benchmarks::labServers();
  std::vector<std::string> ids;
  for (int i = 0; i < slow + fast; ++i)
    ids.push_back((i < slow ? "scale-1hz-" : "scale-50hz-") + std::to_string(i));
  const auto who = benchmarks::labBenches(ids);
  const auto dir = std::filesystem::temp_directory_path() / "tvac-lab-scale";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<std::unique_ptr<Bench>> benches;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    auto b = std::make_unique<Bench>();
    b->id = ids[i];
    b->rate_hz = static_cast<int>(i) < slow ? 1.0 : 50.0;
    b->db_path = (dir / (ids[i] + ".db")).string();
    b->who = who[i];
    benches.push_back(std::move(b));
  }
  for (auto _ : state) {
    // The desk: counts the samples that reach the broker's subscribers.
    const auto seen = (dir / "seen.txt").string();
    const std::string sub = "exec mosquitto_sub -h 127.0.0.1 -p " + lab.env.at("MQTT_PORT") +
                            " -u desk -P " + lab.desk.mqtt_password +
                            " -t 'tvac/v1/+/run/+/sample' > '" + seen + "'";
    const pid_t desk = fork();
    if (desk == 0) {
      execl("/bin/sh", "sh", "-c", sub.c_str(), nullptr);
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const double broker0 = cpuSeconds("mosquitto"), db0 = cpuSeconds("postgres");
    const auto t0 = Clock::now();
    std::atomic<bool> stop{false};
    std::vector<std::thread> threads;
    for (auto& b : benches) {
      threads.emplace_back(writer, std::ref(*b), std::cref(stop));
      threads.emplace_back(syncer, std::ref(*b), std::cref(stop));
    }
    std::this_thread::sleep_for(std::chrono::seconds(seconds));
    stop = true;
    for (auto& t : threads) t.join();
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    const double broker_cpu = (cpuSeconds("mosquitto") - broker0) / elapsed;
    const double db_cpu = (cpuSeconds("postgres") - db0) / elapsed;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    kill(desk, SIGTERM);
    waitpid(desk, nullptr, 0);
    // The last sync of each, and what the lab then holds.
    std::int64_t written = 0, lost_db = 0;
    std::vector<double> lags;
    for (auto& b : benches) {
      lab::LabDatabase db(b->who.database, b->who.passwords.database_password);
      db.sync(b->db_path, b->id);
      const auto c = db.counts(b->run_uuid);
      written += static_cast<std::int64_t>(b->written.size());
      lost_db += static_cast<std::int64_t>(b->written.size()) - (c ? c->samples : 0);
      lags.insert(lags.end(), b->lags_s.begin(), b->lags_s.end());
    }
    std::int64_t arrived = 0;
    {
      std::ifstream in(seen);
      std::string line;
      while (std::getline(in, line)) ++arrived;
    }
    state.counters["benches"] = static_cast<double>(benches.size());
    state.counters["samples"] = static_cast<double>(written);
    state.counters["lost_broker"] = static_cast<double>(written - arrived);
    state.counters["lost_db"] = static_cast<double>(lost_db);
    state.counters["lag_p50_s"] = percentile(lags, 0.50);
    state.counters["lag_p99_s"] = percentile(lags, 0.99);
    state.counters["broker_cpu"] = broker_cpu;
    state.counters["db_cpu"] = db_cpu;
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_LabScale)
    ->Args({2, 1, 5})
    ->Args({50, 5, 600})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
