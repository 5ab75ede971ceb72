// `tvac-bench run` end to end, as a user or a script meets it: exit codes, a malformed campaign,
// and a kill -9 mid-run followed by --resume.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "common/loopback.h"
#include "common/run_command.h"
#include "record/reader.h"

extern char** environ;

namespace {

std::string temp(const std::string& name) {
  return (std::filesystem::path(testing::TempDir()) / name).string();
}

using Result = tvac::testing::CommandResult;

Result run(const std::string& args) {
  return tvac::testing::runCommand(std::string(TVAC_BENCH_EXE) + " " + args);
}

// A campaign of `tests` short tests (each 240 s) on whatever instruments --simulate provides.
std::string writeCampaign(const std::string& name, const std::string& limits, int tests = 1,
                          const std::string& payload_format = "") {
  const auto profile = temp(name + "-profile.toml");
  std::ofstream(profile) << "[profile]\nname = \"short\"\nstart_temperature_c = 20.0\n"
                            "start_pressure_kpa = 100.0\n"
                            "[[segment]]\ntype = \"soak\"\nduration_s = 60\n"
                            "[[segment]]\ntype = \"ramp\"\ntemperature_c = -20.0\nduration_s = 60\n"
                            "[[segment]]\ntype = \"soak\"\nduration_s = 120\n";
  std::string text = "[campaign]\nname = \"" + name + "\"\nresults = \"" + name + ".db\"\n";
  for (const char* role : {"chamber", "gauge", "reference", "payload"}) {
    const std::string driver = std::string(role) == "chamber"     ? "watlow-f4t"
                               : std::string(role) == "gauge"     ? "pfeiffer-tpg"
                               : std::string(role) == "reference" ? "fluke-1529"
                                                                  : "tvac-payload";
    text += "[instruments." + std::string(role) + "]\ndriver = \"" + driver +
            "\"\nconnection = \"/tmp/unused/" + role + "\"\n";
    if (std::string(role) == "payload" && !payload_format.empty())
      text += "format = \"" + payload_format + "\"\n";
  }
  for (int i = 0; i < tests; ++i) text += "[[test]]\nprofile = \"" + profile + "\"\n";
  text += limits;
  const auto path = temp(name + ".toml");
  std::ofstream(path) << text;
  return path;
}

// A WAL database is three files: remove them together, or SQLite replays the old log into the
// new database.
void removeDb(const std::string& db) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
}

long queryLong(const std::string& db, const std::string& sql) {
  sqlite3* h = nullptr;
  long n = -1;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_busy_timeout(h, 2000);
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(h, sql.c_str(), -1, &s, nullptr) == SQLITE_OK &&
        sqlite3_step(s) == SQLITE_ROW) {
      n = sqlite3_column_int64(s, 0);
    }
    sqlite3_finalize(s);
  }
  sqlite3_close(h);
  return n;
}

// Starts tvac-bench in the background (stdout to /dev/null).
pid_t spawnBench(std::vector<std::string> args) {
  const std::string exe = TVAC_BENCH_EXE;
  args.insert(args.begin(), exe);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

// Waits (bounded: 20 s) until the record holds at least `n` committed samples.
long waitForSamples(const std::string& db, long n) {
  long have = -1;
  for (int i = 0; i < 1000 && have < n; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    have = queryLong(db, "SELECT COUNT(*) FROM samples");
  }
  return have;
}

/// The first eight digits of the UUID of the record's `index`-th run (reports carry them in their
/// file names).
std::string runUuid8(const std::string& db, std::size_t index) {
  return tvac::record::RecordReader(db).runs().at(index).uuid.substr(0, 8);
}

TEST(RunCli, CtrlCAbortsToTheSafeStateAndExitsWith5) {
  const auto campaign = writeCampaign("interrupt", "");
  const auto db = temp("interrupt.db");
  removeDb(db);
  // Lockstep at most x40: time to catch it mid-run; a busy machine only makes it slower.
  const pid_t pid = spawnBench({"run", "--simulate", "--pace", "40", campaign});
  ASSERT_GE(waitForSamples(db, 30), 30);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 5);
  EXPECT_EQ(queryLong(db,
                      "SELECT COUNT(*) FROM runs WHERE state = 'aborted' AND reason = "
                      "'operator abort (interrupt)'"),
            1);
  // Why, and then what the chamber reads back once the safe state is written.
  EXPECT_EQ(queryLong(db, "SELECT COUNT(*) FROM events WHERE kind = 'safe_state'"), 2);
  EXPECT_EQ(queryLong(db,
                      "SELECT COUNT(*) FROM events WHERE kind = 'safe_state' AND message LIKE "
                      "'the chamber reads back air set point 20.00 °C, pressure set point "
                      "100.00 kPa%'"),
            1);
}

TEST(RunCli, AMalformedCampaignIsRejectedBeforeAnyInstrumentIsTouched) {
  const auto path = temp("malformed.toml");
  std::ofstream(path) << "[campaign]\nname = \"m\"\nresults = \"malformed.db\"\n"
                         "[instruments.chamber]\ndriver = \"watlow-f4t\"\nconnecton = \"x\"\n";
  const auto r = run("run --simulate " + path);
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find(path + ":6: 'instruments.chamber.connecton': unknown field; did you "
                                 "mean 'connection'?"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(temp("malformed.db")));
  EXPECT_EQ(r.output.find("simulators on"), std::string::npos) << "nothing started";
}

TEST(RunCli, ASimulatedCampaignPassesAndAnImpossibleLimitExitsWith4) {
  removeDb(temp("pass.db"));
  removeDb(temp("fail.db"));
  auto r =
      run("run --simulate " + writeCampaign("pass", "[[limit]]\nmetric = \"rmse_c\"\nmax = 40\n"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("passed: all limits met"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("RMSE"), std::string::npos);
  r = run("run --simulate " +
          writeCampaign("fail", "[[limit]]\nmetric = \"rmse_c\"\nmax = 0.001\n"));
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("FAIL rmse_c (whole) <= 0.001"), std::string::npos) << r.output;
  EXPECT_EQ(queryLong(temp("fail.db"), "SELECT COUNT(*) FROM runs WHERE state = 'failed'"), 1);
}

/// The first row of `sql` over record `db` with record `other` attached as "other", each column
/// as a number (empty if the query fails): sample-by-sample comparisons of two runs.
std::vector<double> compareRecords(const std::string& db, const std::string& other,
                                   const std::string& sql) {
  std::vector<double> row;
  sqlite3* h = nullptr;
  sqlite3_stmt* st = nullptr;
  const auto attach = "ATTACH DATABASE '" + other + "' AS other";
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK &&
      sqlite3_exec(h, attach.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK &&
      sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr) == SQLITE_OK &&
      sqlite3_step(st) == SQLITE_ROW) {
    for (int i = 0; i < sqlite3_column_count(st); ++i) row.push_back(sqlite3_column_double(st, i));
  }
  sqlite3_finalize(st);
  sqlite3_close(h);
  EXPECT_FALSE(row.empty()) << sql;
  return row;
}

// The chamber on the LAN: the same campaign with its F4T on tcp://127.0.0.1:PORT (the simulator
// listens there and speaks Modbus TCP) records exactly what it records on a serial line (lockstep,
// one seed: every sample's estimate and air equal).
TEST(RunCli, ACampaignWithItsChamberOnModbusTcpRecordsWhatItDoesOnASerialLine) {
  const std::string limit = "[[limit]]\nmetric = \"rmse_c\"\nmax = 40\n";
  removeDb(temp("lan-rtu.db"));
  removeDb(temp("lan-tcp.db"));
  auto r = run("run --simulate " + writeCampaign("lan-rtu", limit));
  ASSERT_EQ(r.code, 0) << r.output;
  const auto path = writeCampaign("lan-tcp", limit);
  std::string text;
  {
    std::ifstream in(path);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string from = "connection = \"/tmp/unused/chamber\"";
  text.replace(
      text.find(from), from.size(),
      "connection = \"tcp://127.0.0.1:" + std::to_string(tvac::testing::freeLoopbackPort()) + "\"");
  std::ofstream(path) << text;
  r = run("run --simulate " + path);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rtu_samples = queryLong(temp("lan-rtu.db"), "SELECT COUNT(*) FROM samples");
  EXPECT_GT(rtu_samples, 200);
  EXPECT_EQ(queryLong(temp("lan-tcp.db"), "SELECT COUNT(*) FROM samples"), rtu_samples);
  const auto same = compareRecords(temp("lan-tcp.db"), temp("lan-rtu.db"),
                                   "SELECT COUNT(*) FROM samples a JOIN other.samples b ON "
                                   "a.rowid = b.rowid WHERE a.estimate_c IS NOT b.estimate_c OR "
                                   "a.air_c IS NOT b.air_c");
  ASSERT_EQ(same.size(), 1u);
  EXPECT_EQ(same[0], 0.0);
  // And the reference a thermocouple scanner on the LAN (a DAQ970A, SCPI raw socket, channel
  // 101): the same estimates (they use the payload's frames only); the reference it records
  // is the same simulated probe, read by another instrument (measured: 3e-5 K RMS, the 1529's
  // four decimals).
  const std::string ref_from = "driver = \"fluke-1529\"\nconnection = \"/tmp/unused/reference\"";
  ASSERT_NE(text.find(ref_from), std::string::npos);
  text.replace(text.find(ref_from), ref_from.size(),
               "driver = \"keysight-daq970a\"\nconnection = \"tcp://127.0.0.1:" +
                   std::to_string(tvac::testing::freeLoopbackPort()) + "\"\nchannel = 101");
  text.replace(text.find("lan-tcp.db"), 10, "lan-daq.db");
  const auto daq = temp("lan-daq.toml");
  std::ofstream(daq) << text;
  removeDb(temp("lan-daq.db"));
  r = run("run --simulate " + daq);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto daq_row = compareRecords(
      temp("lan-daq.db"), temp("lan-rtu.db"),
      "SELECT SUM(a.estimate_c IS NOT b.estimate_c), COUNT(*), SQRT(AVG((a.reference_c - "
      "b.reference_c) * (a.reference_c - b.reference_c))) FROM samples a JOIN other.samples b ON "
      "a.rowid = b.rowid");
  ASSERT_EQ(daq_row.size(), 3u);
  EXPECT_EQ(daq_row[0], 0.0);
  EXPECT_EQ(daq_row[1], static_cast<double>(rtu_samples));
  EXPECT_LT(daq_row[2], 1e-3) << "the two references' RMS difference, K";
}

double queryDouble(const std::string& db, const std::string& sql) {
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr);
  const double v = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_double(st, 0) : NAN;
  sqlite3_finalize(st);
  sqlite3_close(h);
  return v;
}

// A payload in its own telemetry format, on the simulators (lockstep, one seed): the same run as
// the bench's own $TVP to the format's resolution, and a format file's mistake stops the
// campaign before anything starts, naming the format file's line.
TEST(RunCli, APayloadInItsOwnDeclaredFormatRunsAsTheBenchsOwnDoes) {
  const std::string limit = "[[limit]]\nmetric = \"rmse_c\"\nmax = 40\n";
  removeDb(temp("fmt-tvp.db"));
  auto r = run("run --simulate " + writeCampaign("fmt-tvp", limit));
  ASSERT_EQ(r.code, 0) << r.output;
  const long samples = queryLong(temp("fmt-tvp.db"), "SELECT COUNT(*) FROM samples");
  EXPECT_GT(samples, 200);
  for (const std::string format :
       {"csv", "nmea-kv", "json-lines", "binary", "mavlink", "mavlink-named"}) {
    SCOPED_TRACE(format);
    const auto name = "fmt-" + format;
    removeDb(temp(name + ".db"));
    r = run("run --simulate " + writeCampaign(name, limit, 1, "builtin:" + format));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(queryLong(temp(name + ".db"), "SELECT COUNT(*) FROM samples"), samples);
    const auto row = compareRecords(
        temp(name + ".db"), temp("fmt-tvp.db"),
        "SELECT MAX(ABS(a.estimate_c - b.estimate_c)), SQRT(AVG((a.estimate_c - b.estimate_c) * "
        "(a.estimate_c - b.estimate_c))), SQRT(AVG((a.estimate_c - a.reference_c) * "
        "(a.estimate_c - a.reference_c))), SQRT(AVG((b.estimate_c - b.reference_c) * "
        "(b.estimate_c - b.reference_c))) FROM samples a JOIN other.samples b ON a.rowid = "
        "b.rowid");
    ASSERT_EQ(row.size(), 4u);
    const double max_diff = row[0], rms_diff = row[1], rmse = row[2], own_rmse = row[3];
    // Measured, RMS / largest: json-lines 0 / 0 (the same numbers), MAVLink's float32 0.009 /
    // 0.014 (and with the board in cdegC 0.010 / 0.022: the difference is $TVP's own three
    // decimals), csv 0.013 / 0.018 (kelvin to 1 mK), binary 0.054 / 0.094 (0.01 °C), nmea-kv
    // 0.17 / 0.26 K (0.01 °C and the heater in 0.1 % of 4 W): T4 is inferred through the model,
    // which amplifies a reading's rounding.
    const double bound = format == "json-lines"                      ? 1e-9
                         : format == "binary" || format == "nmea-kv" ? 0.25
                                                                     : 0.03;
    EXPECT_LT(rms_diff, bound) << "largest " << max_diff;
    EXPECT_NEAR(rmse, own_rmse, 0.2);
  }
  const auto bad = temp("fmt-typo-format.toml");
  std::ofstream(bad) << "format = \"tvac-payload-format/1\"\nname = \"typo\"\n[framing]\n"
                        "knid = \"line\"\n";
  r = run("run --simulate " + writeCampaign("fmt-bad", limit, 1, bad));
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("fmt-typo-format.toml:4"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'framing.knid'"), std::string::npos) << r.output;
}

TEST(RunCli, TheShippedTestOneToThreeCampaignPassesItsLimitsOnTheSimulators) {
  const auto db = temp("shipped.db");
  removeDb(db);
  std::filesystem::remove_all(temp("shipped-reports"));
  const auto r =
      run("run --simulate --db " + db + " " + TVAC_SOURCE_DIR + "/campaigns/simulated.toml");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(queryLong(db, "SELECT COUNT(*) FROM runs WHERE state = 'passed'"), 3);
  EXPECT_NE(r.output.find("AVG"), std::string::npos);
  // Two estimates per sample: the primary (the Kalman filter) in the sample, the paper's observer
  // beside it, at the same instants; each with its metrics and its limit.
  for (int run_id = 1; run_id <= 3; ++run_id) {
    const auto id = std::to_string(run_id);
    const long samples = queryLong(db, "SELECT COUNT(*) FROM samples WHERE run_id = " + id);
    EXPECT_GT(samples, 1000);
    EXPECT_EQ(queryLong(db, "SELECT COUNT(*) FROM estimates WHERE run_id = " + id +
                                " AND estimator = 'physical' AND estimate_c IS NOT NULL"),
              samples);
    EXPECT_EQ(queryLong(db,
                        "SELECT COUNT(*) FROM estimates e JOIN samples s ON s.run_id = "
                        "e.run_id AND s.rowid - (SELECT MIN(rowid) FROM samples WHERE run_id "
                        "= " +
                            id +
                            ") = e.rowid - (SELECT MIN(rowid) FROM estimates WHERE "
                            "run_id = " +
                            id + ") WHERE e.run_id = " + id + " AND s.t_s = e.t_s"),
              samples);
    EXPECT_EQ(queryLong(db, "SELECT COUNT(*) FROM limits WHERE run_id = " + id +
                                " AND description LIKE 'physical: %' AND passed = 1"),
              1);
    // The filter beats the paper's observer on every test, as recorded.
    EXPECT_LT(queryDouble(db, "SELECT value FROM metric_values WHERE run_id = " + id +
                                  " AND scope = 'whole' AND series = 'estimate' AND metric = "
                                  "'rmse_c'"),
              queryDouble(db, "SELECT value FROM metric_values WHERE run_id = " + id +
                                  " AND scope = 'whole' AND series = 'estimate:physical' AND "
                                  "metric = 'rmse_c'"));
  }
  // The report compares them: both live, from the record.
  {
    std::ifstream in(std::filesystem::path(temp("shipped-reports")) /
                     ("report-run-1-test-i-" + runUuid8(db, 0) + ".json"));
    const auto report = nlohmann::json::parse(in);
    std::set<std::string> live;
    for (const auto& e : report.at("comparison").at("estimators"))
      if (e.at("mode") == "live") live.insert(e.at("estimator").get<std::string>());
    EXPECT_EQ(live, (std::set<std::string>{"kalman", "physical"}));
    EXPECT_EQ(report.at("recorded_metrics"), "equal");
  }
  // The export carries the companion beside the primary, a number on every row.
  const auto exported = run("export " + db + " --run 1 --out " + temp("shipped-run-1.csv"));
  ASSERT_EQ(exported.code, 0) << exported.output;
  std::ifstream csv(temp("shipped-run-1.csv"));
  std::string line, header;
  long rows = 0, with_companion = 0, with_sd = 0;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = line;
      continue;
    }
    ++rows;
    const auto last = line.substr(line.rfind(',') + 1);
    with_companion += !last.empty() && std::isfinite(std::stod(last));
    // The Kalman filter's sd beside its estimate (the column before the companion's).
    const auto end = line.rfind(',');
    const auto sd = line.substr(line.rfind(',', end - 1) + 1, end - line.rfind(',', end - 1) - 1);
    with_sd += !sd.empty() && std::stod(sd) > 0.0 && std::stod(sd) < 30.0;
  }
  EXPECT_NE(header.find(",estimate_c,estimate_sd_c,estimate_physical_c"), std::string::npos)
      << header;
  EXPECT_GT(rows, 1000);
  EXPECT_EQ(with_companion, rows);
  EXPECT_EQ(with_sd, rows);
  // Each test's report as it ends, and the summary at the end, beside the record.
  const auto reports = temp("shipped-reports");
  for (const std::string& name :
       {"report-run-1-test-i-" + runUuid8(db, 0), "report-run-2-test-ii-" + runUuid8(db, 1),
        "report-run-3-test-iii-" + runUuid8(db, 2), std::string("campaign-summary")}) {
    for (const char* ext : {".pdf", ".html", ".json"}) {
      EXPECT_TRUE(
          std::filesystem::exists(std::filesystem::path(reports) / (name + std::string(ext))))
          << name << ext << "\n"
          << r.output;
    }
  }
  EXPECT_NE(r.output.find("summary: " + reports + "/campaign-summary.json"), std::string::npos)
      << r.output;
}

// Lockstep (DESIGN.md, "Time"): two runs of the shipped campaign with one seed give the same
// record, row for row, though the second runs beside a thread that keeps a core busy.
TEST(RunCli, TwoLockstepRunsWithOneSeedRecordTheSameRowsHoweverBusyTheMachine) {
  const auto campaign = std::string(TVAC_SOURCE_DIR) + "/campaigns/simulated.toml";
  const auto a = temp("lockstep-a.db"), b = temp("lockstep-b.db");
  removeDb(a);
  removeDb(b);
  const auto first = run("run --simulate --seed 7 --no-report --db " + a + " " + campaign);
  ASSERT_EQ(first.code, 0) << first.output;
  std::atomic<bool> stop{false};
  std::vector<std::thread> hogs;
  for (int i = 0; i < 1; ++i) {
    hogs.emplace_back([&] {
      volatile double x = 1.0;
      while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  }
  const auto second = run("run --simulate --seed 7 --no-report --db " + b + " " + campaign);
  stop = true;
  for (auto& t : hogs) t.join();
  ASSERT_EQ(second.code, 0) << second.output;
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(a.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(h, ("ATTACH '" + b + "' AS b").c_str(), nullptr, nullptr, nullptr),
            SQLITE_OK);
  auto scalar = [&](const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sql;
    const long n = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int64(st, 0) : -1;
    sqlite3_finalize(st);
    return n;
  };
  // Every column of every row; the events but the links' names (the simulators' folder).
  for (const std::string table :
       {"samples", "estimates", "metric_values", "readings", "limits", "run_counts"}) {
    const std::string all = "SELECT * FROM main." + table, other = "SELECT * FROM b." + table;
    EXPECT_GT(scalar("SELECT COUNT(*) FROM main." + table), 0) << table;
    EXPECT_EQ(scalar("SELECT COUNT(*) FROM main." + table),
              scalar("SELECT COUNT(*) FROM b." + table))
        << table;
    EXPECT_EQ(scalar("SELECT COUNT(*) FROM (" + all + " EXCEPT " + other + ")"), 0) << table;
  }
  EXPECT_EQ(scalar("SELECT COUNT(*) FROM (SELECT run_id, t_s, kind, message FROM main.events "
                   "WHERE kind <> 'identified' EXCEPT SELECT run_id, t_s, kind, message FROM "
                   "b.events WHERE kind <> 'identified')"),
            0);
  EXPECT_EQ(scalar("SELECT COUNT(*) FROM main.runs WHERE state = 'passed'"), 3);
  sqlite3_close(h);
  // And what the user reads: the same figures (but the simulators' folder).
  auto figures = [](const std::string& text) { return text.substr(text.find("test 1/3")); };
  EXPECT_EQ(figures(first.output).substr(0, figures(first.output).find("record:")),
            figures(second.output).substr(0, figures(second.output).find("record:")));
}

// The simulated payload is the simulators' own: a campaign whose estimator uses another model (a
// calibrated one) runs on the same payload. (It once took the campaign's model as the payload's
// truth: air links five times stronger made the simulated surface cool five times faster.)
TEST(RunCli, TheSimulatedPayloadDoesNotDependOnTheEstimatorsModel) {
  std::ifstream table3(std::string(TVAC_SOURCE_DIR) + "/estimator/models/table3.toml");
  std::string model((std::istreambuf_iterator<char>(table3)), std::istreambuf_iterator<char>());
  for (const auto& [from, to] :
       std::vector<std::pair<std::string, std::string>>{{"2.63e-4", "1.315e-3"},
                                                        {"7.28e-3", "3.64e-2"},
                                                        {"2.00e-2", "1.00e-1"},
                                                        {"8.63e-2", "4.315e-1"}}) {
    const auto at = model.find("air_conductance_w_per_k = " + from);
    ASSERT_NE(at, std::string::npos) << from;
    model.replace(at, 26 + from.size(), "air_conductance_w_per_k = " + to);
  }
  std::ofstream(temp("strong-air.toml")) << model;
  const auto plain = writeCampaign("payload-plain", "");
  const auto other =
      writeCampaign("payload-other", "[estimator]\nmodel = \"" + temp("strong-air.toml") + "\"\n");
  double surface[2];
  int k = 0;
  for (const auto& campaign : {plain, other}) {
    const auto db = temp(std::string(k ? "payload-other" : "payload-plain") + ".db");
    removeDb(db);
    // Lockstep: the same seed, the same payload, whatever the machine does meanwhile.
    const auto r = run("run --simulate --no-report --db " + db + " " + campaign);
    ASSERT_EQ(r.code, 0) << r.output;
    // The surface's mean over the last 30 s of the 240 s test (noise 0.1 K: 0.02 K on the mean).
    surface[k++] = queryDouble(db,
                               "SELECT AVG(t3_c) FROM samples WHERE t_s > (SELECT MAX(t_s) - 30 "
                               "FROM samples)");
  }
  EXPECT_LT(surface[0], 19.7);  // it did cool
  // The same payload, reading for reading (lockstep: nothing the estimator does reaches the
  // simulated payload). One with the other model's air links would be about 4 K colder by now.
  EXPECT_EQ(surface[0], surface[1]);
}

TEST(RunCli, KillMinus9MidRunLosesNoCommittedSampleAndResumeFinishes) {
  const auto campaign = writeCampaign("crash", "", 2);
  const auto db = temp("crash.db");
  removeDb(db);
  const pid_t pid = spawnBench({"run", "--simulate", "--pace", "40", campaign});
  const long before = waitForSamples(db, 60);
  ASSERT_GE(before, 60) << "the run never got going";
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const long after = queryLong(db, "SELECT COUNT(*) FROM samples");
  EXPECT_GE(after, before) << "a committed sample was lost";
  // The dead bench's simulators' folder goes with it (its watcher removes it); its run is still
  // 'running' in the file. A reader says what it is: the bench died (nobody holds the lock).
  const std::string left = "/tmp/tvac-bench-sim-";
  auto folders = [&] {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator("/tmp")) {
      std::ifstream owner(e.path() / "owner.pid");
      long owner_pid = 0;
      if (e.path().string().starts_with(left) && owner >> owner_pid && owner_pid == pid)
        out.push_back(e.path().string());
    }
    return out;
  };
  for (int i = 0; i < 500 && !folders().empty(); ++i)  // bounded: 10 s on a loaded machine
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(folders().empty()) << "the killed bench's simulator folder is still there";
  EXPECT_EQ(queryLong(db, "SELECT COUNT(*) FROM runs WHERE state = 'running'"), 1);
  const auto exported = run("export " + db + " --out " + temp("crash-export"));
  EXPECT_EQ(exported.code, 0) << exported.output;
  std::ifstream csv(temp("crash-export") + "/run-1.csv");
  std::string csv_text((std::istreambuf_iterator<char>(csv)), {});
  EXPECT_NE(csv_text.find("# state: interrupted (not closed)"), std::string::npos)
      << csv_text.substr(0, 400);

  const auto r = run("run --resume --simulate " + campaign);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("marked interrupted"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("resuming crash at test 1"), std::string::npos) << r.output;
  EXPECT_EQ(queryLong(db, "SELECT COUNT(*) FROM runs WHERE state = 'interrupted'"), 1);
  EXPECT_EQ(queryLong(db, "SELECT COUNT(*) FROM runs WHERE state = 'passed'"), 2);
  EXPECT_GE(queryLong(db, "SELECT COUNT(*) FROM samples WHERE run_id = 1"), before);
  // Nothing left to resume now.
  const auto again = run("run --resume --simulate " + campaign);
  EXPECT_EQ(again.code, 0);
  EXPECT_NE(again.output.find("nothing to resume"), std::string::npos) << again.output;
}

// Regression: at --speed 1e9 the pre-check failed and the process never exited (the simulator's
// thread was stuck integrating the world). Every way out at the fastest allowed real-time speed
// ends promptly: a run left to itself, which cannot keep up and is invalid (overload, exit 7:
// never a pass, never an instrument error), and one stopped at once.
TEST(RunCli, AtTheFastestAllowedSpeedEveryWayOutEndsPromptly) {
  const auto campaign = writeCampaign("fastest", "", 1);
  removeDb(temp("fastest.db"));
  const auto start = std::chrono::steady_clock::now();
  const auto r = run("run --simulate --no-report --speed 5000 " + campaign);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(60)) << r.output;
  // 240 s at x5000 is 48 ms: no machine of this kind reads four instruments 240 times in that.
  EXPECT_EQ(r.code, 7) << r.output;
  EXPECT_NE(r.output.find("  invalid (overload): the bench fell behind its clock"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(queryLong(temp("fastest.db"), "SELECT COUNT(*) FROM runs WHERE state = 'invalid'"), 1);
  // How far behind it fell, in the record.
  EXPECT_GT(queryDouble(temp("fastest.db"), "SELECT value FROM run_counts WHERE name = 'stretch'"),
            0.02);
  removeDb(temp("fastest.db"));
  const pid_t pid = spawnBench({"run", "--simulate", "--no-report", "--speed", "5000", campaign});
  // Stopped once it has its record open: simulators started, somewhere in its first test.
  for (int i = 0; i < 2000 && !std::filesystem::exists(temp("fastest.db")); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto stop = std::chrono::steady_clock::now();
  kill(pid, SIGTERM);
  int status = 0;
  for (int i = 0; i < 3000 && waitpid(pid, &status, WNOHANG) == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const bool exited = WIFEXITED(status) || WIFSIGNALED(status);
  if (!exited) kill(pid, SIGKILL);
  EXPECT_TRUE(exited) << "not gone 30 s after SIGTERM";
  EXPECT_LT(std::chrono::steady_clock::now() - stop, std::chrono::seconds(30));
}

}  // namespace
