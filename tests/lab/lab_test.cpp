// The lab (docs/lab.md) against real servers: a Mosquitto broker and a PostgreSQL 15 cluster
// that the test fixture starts (scripts/lab-servers.sh fresh, in TVAC_LAB_DIR), independent
// peers to check what arrived (mosquitto_sub, psql), and `tvac-bench run` as a user starts it.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "campaign/campaign.h"
#include "common/input_error.h"
#include "common/run_command.h"
#include "common/url.h"
#include "lab/lab_database.h"
#include "lab/secrets.h"
#include "lab/telemetry.h"
#include "lab/watcher.h"
#include "record/reader.h"
#include "record/writer.h"

extern char** environ;

namespace {

using tvac::testing::runCommand;
namespace fs = std::filesystem;

std::string temp(const std::string& name) { return (fs::path(testing::TempDir()) / name).string(); }

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// ---- without servers ----

TEST(LabUrl, APasswordIsNeverShownWhereverItWasWritten) {
  EXPECT_EQ(tvac::redactedUrl("postgresql://bob:s3cret@db.lab:5432/tvac"),
            "postgresql://bob:***@db.lab:5432/tvac");
  EXPECT_EQ(tvac::redactedUrl("host=db password=s3cret user=bob"), "host=db password=*** user=bob");
  EXPECT_EQ(tvac::redactedUrl("host=db password='s3 cret' user=bob"),
            "host=db password=*** user=bob");
  EXPECT_EQ(tvac::redactedUrl("mqtt://bench@broker:1883"), "mqtt://bench@broker:1883");
  const auto u = tvac::parseUrl("mqtts://bench@[::1]:8883");
  ASSERT_TRUE(u);
  EXPECT_EQ(u->host, "::1");
  EXPECT_EQ(u->port, 8883);
  EXPECT_EQ(u->user, "bench");
  EXPECT_FALSE(tvac::parseUrl("broker:1883"));
  EXPECT_FALSE(tvac::parseUrl("mqtt://broker:99999"));
}

TEST(LabSecrets, AFileOthersMayReadIsRefusedAndTheEnvironmentComesFirst) {
  const auto path = temp("secrets.toml");
  std::ofstream(path) << "mqtt_password = \"from-file\"\ndatabase_password = \"db-file\"\n";
  chmod(path.c_str(), 0644);
  try {
    (void)tvac::lab::loadSecrets(path);
    FAIL() << "a mode 0644 secrets file was read";
  } catch (const tvac::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mode 0644"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("chmod 600"), std::string::npos) << e.what();
  }
  chmod(path.c_str(), 0600);
  unsetenv("TVAC_LAB_MQTT_PASSWORD");
  setenv("TVAC_LAB_DATABASE_PASSWORD", "db-env", 1);
  const auto s = tvac::lab::loadSecrets(path);
  unsetenv("TVAC_LAB_DATABASE_PASSWORD");
  EXPECT_EQ(s.mqtt_password, "from-file");
  EXPECT_EQ(s.database_password, "db-env");
  // A malformed file: the line, never what is on it.
  std::ofstream(path) << "mqtt_password = hunter2\n";
  try {
    (void)tvac::lab::loadSecrets(path);
    FAIL() << "a malformed secrets file was read";
  } catch (const tvac::InputError& e) {
    EXPECT_EQ(std::string(e.what()).find("hunter2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(":1"), std::string::npos) << e.what();
  }
}

std::string campaignText(const std::string& name, const std::string& lab_table, int tests = 1,
                         int soak_s = 120) {
  const auto profile = temp(name + "-profile.toml");
  std::ofstream(profile) << "[profile]\nname = \"short\"\nstart_temperature_c = 20.0\n"
                            "start_pressure_kpa = 100.0\n"
                            "[[segment]]\ntype = \"soak\"\nduration_s = 60\n"
                            "[[segment]]\ntype = \"ramp\"\ntemperature_c = -20.0\nduration_s = 60\n"
                            "[[segment]]\ntype = \"soak\"\nduration_s = "
                         << soak_s << "\n";
  std::string text = "[campaign]\nname = \"" + name + "\"\npayload_serial = \"SN-" + name +
                     "\"\nresults = \"" + name + ".db\"\n";
  for (const char* role : {"chamber", "gauge", "reference", "payload"}) {
    const std::string r = role;
    const std::string driver = r == "chamber"     ? "watlow-f4t"
                               : r == "gauge"     ? "pfeiffer-tpg"
                               : r == "reference" ? "fluke-1529"
                                                  : "tvac-payload";
    text += "[instruments." + r + "]\ndriver = \"" + driver + "\"\nconnection = \"/tmp/unused/" +
            r + "\"\n";
  }
  for (int i = 0; i < tests; ++i) text += "[[test]]\nprofile = \"" + profile + "\"\n";
  return text + lab_table;
}

TEST(LabCampaign, APasswordInTheCampaignIsRefusedNamingTheFieldAndNotShowingIt) {
  auto refused = [](const std::string& table, const std::string& field) {
    try {
      (void)tvac::campaign::parseCampaign(campaignText("pw", table), temp("pw.toml"));
      ADD_FAILURE() << "accepted: " << table;
    } catch (const tvac::InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(field), std::string::npos) << what;
      EXPECT_EQ(what.find("s3cret"), std::string::npos) << what;
    }
  };
  refused("[lab]\nbench = \"b\"\ndatabase = \"postgresql://bob:s3cret@db/lab\"\n", "lab.database");
  refused("[lab]\nbench = \"b\"\nbroker = \"mqtt://bench:s3cret@broker\"\n", "lab.broker");
  // Issue #29: a secret in the address's query was a warning, and the record kept it.
  refused("[lab]\nbench = \"b\"\ndatabase = \"postgresql://bob@db/lab?password=s3cret\"\n",
          "lab.database");
  refused(
      "[lab]\nbench = \"b\"\ndatabase = "
      "\"postgresql://bob@db/lab?sslmode=require&sslpassword=s3cret\"\n",
      "lab.database");
  refused("[lab]\nbench = \"b\"\nbroker = \"mqtt://broker?token=s3cret\"\n", "lab.broker");
  refused("[lab]\nbench = \"b\"\nmqtt_password = \"s3cret\"\n", "lab.mqtt_password");
  refused("[lab]\nbench = \"b/c\"\nbroker = \"mqtt://broker\"\n", "lab.bench");
  const auto c = tvac::campaign::parseCampaign(
      campaignText("ok",
                   "[lab]\nbench = \"b-1\"\nbroker = \"mqtt://broker\"\nsecrets = "
                   "\"s.toml\"\n"),
      temp("ok.toml"));
  ASSERT_TRUE(c.lab);
  EXPECT_EQ(c.lab->bench, "b-1");
  EXPECT_EQ(c.lab->secrets, temp("s.toml"));
}

TEST(LabRun, AForgedSecretAnywhereStopsTheRunAndIsInNoRecordOrOutput) {
  const std::string secret = "S3cretD-271828";
  // Every place a campaign or the command line can carry an address or a field of the lab.
  const std::vector<std::pair<std::string, std::string>> campaign_places{
      {"database = \"postgresql://bob:" + secret + "@db/lab\"", "lab.database"},
      {"database = \"postgresql://bob@db/lab?password=" + secret + "\"", "lab.database"},
      {"database = \"postgresql://bob@db/lab?sslmode=require&sslpassword=" + secret + "\"",
       "lab.database"},
      {"broker = \"mqtt://bench:" + secret + "@broker\"", "lab.broker"},
      {"broker = \"mqtts://broker:8883?token=" + secret + "\"", "lab.broker"},
      {"mqtt_password = \"" + secret + "\"", "lab.mqtt_password"},
      {"database_password = \"" + secret + "\"", "lab.database_password"}};
  int k = 0;
  for (const auto& [line, field] : campaign_places) {
    const std::string name = "forged-" + std::to_string(k++);
    const auto campaign = temp(name + ".toml");
    std::ofstream(campaign) << campaignText(name, "[lab]\nbench = \"b\"\n" + line + "\n");
    const auto r =
        runCommand(std::string(TVAC_BENCH_EXE) + " run --simulate --no-report '" + campaign + "'");
    EXPECT_EQ(r.code, 3) << line << ": " << r.output;
    EXPECT_NE(r.output.find(field), std::string::npos) << line << ": " << r.output;
    EXPECT_EQ(r.output.find(secret), std::string::npos) << line << ": " << r.output;
    EXPECT_FALSE(fs::exists(temp(name + ".db"))) << line << ": a record was written";
  }
  const std::vector<std::string> cli_places{
      "--lab-database 'postgresql://bob:" + secret + "@db/lab'",
      "--lab-database 'postgresql://bob@db/lab?password=" + secret + "'",
      "--lab-broker 'mqtt://bench:" + secret + "@broker'",
      "--lab-broker 'mqtt://broker?token=" + secret + "'"};
  const auto campaign = temp("forged-cli.toml");
  std::ofstream(campaign) << campaignText("forged-cli", "[lab]\nbench = \"b\"\n");
  for (const auto& option : cli_places) {
    const auto r = runCommand(std::string(TVAC_BENCH_EXE) + " run --simulate --no-report " +
                              option + " '" + campaign + "'");
    EXPECT_NE(r.code, 0) << option << ": " << r.output;
    EXPECT_EQ(r.output.find(secret), std::string::npos) << option << ": " << r.output;
    EXPECT_FALSE(fs::exists(temp("forged-cli.db"))) << option << ": a record was written";
  }
  // Nothing under the test's folder holds the secret.
  for (const auto& f : fs::directory_iterator(testing::TempDir())) {
    if (!f.is_regular_file() || !f.path().filename().string().starts_with("forged")) continue;
    if (f.path().extension() == ".toml") continue;  // the forged campaigns themselves
    EXPECT_EQ(readFile(f.path().string()).find(secret), std::string::npos) << f.path();
  }
}

// ---- with the servers ----

struct LabEnv {
  std::string dir;
  std::map<std::string, std::string> vars;
  std::string mqtt_password, bench_db_password;
  const std::string& operator[](const std::string& k) const { return vars.at(k); }
};

const LabEnv& labEnv() {
  static const LabEnv env = [] {
    LabEnv e;
    e.dir = TVAC_LAB_DIR;
    std::istringstream in(readFile(e.dir + "/env"));
    std::string line;
    while (std::getline(in, line)) {
      const auto eq = line.find('=');
      if (eq != std::string::npos) e.vars[line.substr(0, eq)] = line.substr(eq + 1);
    }
    e.mqtt_password = readFile(e.dir + "/mqtt.password");
    // The owner creates the schema once; the desk's role only reads.
    const auto init =
        runCommand(std::string(TVAC_BENCH_EXE) + " lab init '" + e.vars["TVAC_LAB_ADMIN_DATABASE"] +
                   "' --reader tvac_reader " + "--secrets '" + e.dir + "/admin-secrets.toml'");
    EXPECT_EQ(init.code, 0) << init.output;
    e.bench_db_password = tvac::lab::loadSecrets(e.dir + "/secrets.toml").database_password;
    return e;
  }();
  return env;
}

#define REQUIRE_LAB()                                                                        \
  if (!fs::exists(std::string(TVAC_LAB_DIR) + "/env")) {                                     \
    FAIL() << "the lab servers are not running (the lab_servers fixture: " TVAC_LAB_DIR ")"; \
  }

/// The lab desk's view: reads everything, writes nothing.
tvac::lab::LabDatabase labDb() {
  return tvac::lab::LabDatabase(labEnv()["TVAC_LAB_DATABASE"], labEnv().bench_db_password);
}

/// A bench's identities of its own (docs/lab.md, "Security"): its MQTT user, named as the bench
/// (scripts/lab-servers.sh bench), and its database role (lab init --bench --new-secrets), both
/// passwords in one owner-only secrets file.
struct BenchIdentity {
  std::string secrets, broker, broker_tls, database;
  tvac::lab::Secrets passwords;
};

const BenchIdentity& benchIdentity(const std::string& id) {
  static std::map<std::string, BenchIdentity> made;
  if (const auto it = made.find(id); it != made.end()) return it->second;
  const auto& e = labEnv();
  const auto mqtt = runCommand(std::string(TVAC_SOURCE_DIR) + "/scripts/lab-servers.sh bench '" +
                               e.dir + "' " + id);
  EXPECT_EQ(mqtt.code, 0) << mqtt.output;
  const auto role = runCommand(
      std::string(TVAC_BENCH_EXE) + " lab init '" + e["TVAC_LAB_ADMIN_DATABASE"] + "' --bench " +
      id + " --new-secrets '" + e.dir + "/benches' --secrets '" + e.dir + "/admin-secrets.toml'");
  EXPECT_EQ(role.code, 0) << role.output;
  BenchIdentity b;
  b.secrets = e.dir + "/benches/" + id + ".toml";
  b.broker = "mqtt://" + id + "@127.0.0.1:" + e["MQTT_PORT"];
  b.broker_tls = "mqtts://" + id + "@127.0.0.1:" + e["MQTTS_PORT"];
  b.database =
      "postgresql://" + tvac::lab::benchRoleFor(id) + "@127.0.0.1:" + e["PG_PORT"] + "/lab";
  b.passwords = tvac::lab::loadSecrets(b.secrets);
  return made.emplace(id, b).first->second;
}

/// The lab database as bench `id` writes it.
tvac::lab::LabDatabase benchDb(const std::string& id) {
  const auto& b = benchIdentity(id);
  return tvac::lab::LabDatabase(b.database, b.passwords.database_password);
}

void server(const std::string& what) {
  const auto r = runCommand(std::string(TVAC_SOURCE_DIR) + "/scripts/lab-servers.sh " + what +
                            " '" + labEnv().dir + "'");
  ASSERT_EQ(r.code, 0) << what << ": " << r.output;
}

pid_t spawn(const std::vector<std::string>& args, const std::string& out_file,
            const std::vector<std::string>& extra_env = {}) {
  std::vector<std::string> a = args;
  std::vector<char*> argv;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_store;
  for (char** e = environ; *e; ++e) env_store.emplace_back(*e);
  for (const auto& e : extra_env) env_store.push_back(e);
  std::vector<char*> envp;
  for (auto& e : env_store) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_file.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), envp.data()), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// mosquitto_sub on everything under tvac/v1/<bench>/, QoS 1, one "topic payload" per line.
pid_t subscribe(const std::string& bench, const std::string& out_file) {
  const pid_t pid =
      spawn({"mosquitto_sub", "-h", "127.0.0.1", "-p", labEnv()["MQTT_PORT"], "-u", "desk", "-P",
             labEnv().mqtt_password, "-q", "1", "-v", "-t", "tvac/v1/" + bench + "/#"},
            out_file);
  // Subscribed once its first retained message or a probe arrives; a short, bounded wait.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  return pid;
}

void stop(pid_t pid) {
  kill(pid, SIGTERM);
  waitExit(pid);
}

/// What a subscriber saw, per run UUID: the events (t_s, kind, message) and the verdicts.
struct Seen {
  std::map<std::string, std::set<std::tuple<double, std::string, std::string>>> events;
  std::map<std::string, std::string> verdicts;
  std::vector<std::string> statuses;
  std::map<std::string, long> samples;
};

Seen parseSubscription(const std::string& text) {
  Seen seen;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto space = line.find(' ');
    if (space == std::string::npos) continue;
    const std::string topic = line.substr(0, space);
    const auto j = nlohmann::json::parse(line.substr(space + 1), nullptr, false);
    if (j.is_discarded()) continue;
    const auto run_at = topic.find("/run/");
    if (topic.ends_with("/status")) {
      seen.statuses.push_back(j.value("state", ""));
      continue;
    }
    if (run_at == std::string::npos) continue;
    const std::string uuid = topic.substr(run_at + 5, 36);
    if (topic.ends_with("/event")) {
      seen.events[uuid].insert({j["t_s"].get<double>(), j["kind"], j["message"]});
    } else if (topic.ends_with("/verdict")) {
      seen.verdicts[uuid] = j.value("state", "");
    } else if (topic.ends_with("/sample")) {
      ++seen.samples[uuid];
    }
  }
  return seen;
}

/// The lab holds exactly the record: every run, with the same rows and sample checksum.
void expectLabEqualsRecord(const std::string& db_path) {
  const tvac::record::RecordReader reader(db_path);
  auto lab = labDb();
  const auto runs = reader.runs();
  ASSERT_FALSE(runs.empty()) << db_path;
  for (const auto& run : runs) {
    SCOPED_TRACE(db_path + " run " + std::to_string(run.id));
    const auto full = reader.run(run.id);
    const auto got = lab.counts(run.uuid);
    ASSERT_TRUE(got) << "the lab lacks run " << run.uuid;
    EXPECT_EQ(got->samples, static_cast<std::int64_t>(full.samples.size()));
    EXPECT_EQ(got->readings, static_cast<std::int64_t>(full.readings.size()));
    EXPECT_EQ(got->events, static_cast<std::int64_t>(full.events.size()));
    std::int64_t estimates = 0;
    for (const auto& [label, v] : full.companions) estimates += static_cast<std::int64_t>(v.size());
    EXPECT_EQ(got->estimates, estimates);
    EXPECT_EQ(got->state, run.recorded_state);
    const double want = tvac::lab::recordChecksum(full.samples);
    EXPECT_NEAR(got->checksum, want, 1e-9 * std::max(1.0, std::abs(want)));
    if (run.recorded_state != "running" && run.recorded_state != "interrupted") {
      std::int64_t metrics = 0;
      for (const auto& m : full.metrics) metrics += static_cast<std::int64_t>(m.values.size());
      EXPECT_EQ(got->metrics, metrics);
      EXPECT_EQ(got->limits, static_cast<std::int64_t>(full.limits.size()));
    }
  }
}

std::string writeCampaign(const std::string& name, int tests = 1, int soak_s = 120) {
  const auto path = temp(name + ".toml");
  const auto& who = benchIdentity(name);
  std::ofstream(path) << campaignText(name,
                                      "[lab]\nbench = \"" + name + "\"\nbroker = \"" + who.broker +
                                          "\"\ndatabase = \"" + who.database + "\"\nsecrets = \"" +
                                          who.secrets + "\"\n",
                                      tests, soak_s);
  for (const char* suffix : {".db", ".db-wal", ".db-shm"}) fs::remove(temp(name + suffix));
  return path;
}

// Lockstep at most `pace` x: slow enough for a test to act mid-run, and a busy machine only
// makes it slower (the record is the same).
pid_t spawnBench(const std::string& campaign, const std::string& log, const std::string& pace,
                 std::vector<std::string> extra = {}) {
  std::vector<std::string> args{TVAC_BENCH_EXE, "run",         "--simulate", "--pace",
                                pace,           "--no-report", campaign};
  args.insert(args.end(), extra.begin(), extra.end());
  return spawn(args, log);
}

long recordSamples(const std::string& db) {
  try {
    const tvac::record::RecordReader r(db);
    long n = 0;
    for (const auto& run : r.runs()) n += run.samples;
    return n;
  } catch (const std::exception&) {
    return 0;
  }
}

void waitForSamples(const std::string& db, long n) {
  for (int i = 0; i < 1500 && recordSamples(db) < n; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_GE(recordSamples(db), n) << db;
}

TEST(LabDatabase, ASyncCopiesEveryRowOnceHoweverOftenItRuns) {
  REQUIRE_LAB();
  const auto db = temp("sync-once.db");
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(db + s);
  auto lab = benchDb("sync-bench");
  tvac::record::Recorder rec(db);
  rec.setCampaign("sync-once", "op", "SN-1", "ch", "", "[campaign]\n");
  const auto run = rec.beginRun(0, "p", "spec", "", "cfg", "model", "v");
  auto add = [&](int from, int to) {
    for (int i = from; i < to; ++i) {
      tvac::record::Sample s;
      s.t_s = i;
      s.estimate_c = i % 7 == 0 ? std::nan("") : 0.5 * i;  // "no value" goes as NULL
      s.reference_c = 1.0 / (i + 1);
      rec.sample(run, s);
      rec.estimate(run, s.t_s, "kalman", 0.25 * i);
      if (i % 10 == 0) rec.event(run, s.t_s, "segment", "e" + std::to_string(i));
      rec.reading(run, s.t_s, "gauge", "pressure_kpa", 100.0 - i);
    }
    rec.commit();
  };
  add(0, 500);
  auto r1 = lab.sync(db, "sync-bench");
  EXPECT_EQ(r1.runs_new, 1);
  EXPECT_EQ(r1.samples, 500);
  EXPECT_EQ(r1.estimates, 500);
  EXPECT_EQ(r1.events, 50);
  EXPECT_EQ(lab.sync(db, "sync-bench").samples, 0);  // again: nothing new
  add(500, 800);
  EXPECT_EQ(lab.sync(db, "sync-bench").samples, 300);
  rec.endRun(run, tvac::record::RunState::kPassed, "all limits met");
  const auto r3 = lab.sync(db, "sync-bench");
  EXPECT_EQ(r3.samples, 0);
  EXPECT_EQ(r3.states, 1);
  expectLabEqualsRecord(db);
  // The lab's copy reads back as the record's types, NULL as NaN.
  const auto back = lab.run(tvac::record::RecordReader(db).runs()[0].uuid);
  ASSERT_EQ(back.samples.size(), 800u);
  EXPECT_TRUE(std::isnan(back.samples[7].estimate_c));
  EXPECT_EQ(back.samples[3].estimate_c, 1.5);
  EXPECT_EQ(back.samples[2].reference_c, 1.0 / 3.0);  // exact: shortest round-trip text
  EXPECT_EQ(back.run.recorded_state, "passed");
  EXPECT_EQ(back.campaign.payload_serial, "SN-1");
}

/// psql, an independent client, running `sql` as `database` with `password`.
tvac::testing::CommandResult psql(const std::string& database, const std::string& password,
                                  const std::string& sql) {
  const auto file = temp("psql.sql");
  std::ofstream(file) << sql << "\n";
  return runCommand("PGPASSWORD='" + password + "' psql -X -q -v ON_ERROR_STOP=1 '" + database +
                    "' -f '" + file + "'");
}

tvac::testing::CommandResult psqlAs(const std::string& id, const std::string& sql) {
  const auto& b = benchIdentity(id);
  return psql(b.database, b.passwords.database_password, sql);
}

/// A record of one run of `name` with `samples` samples, closed passed.
std::string oneRunRecord(const std::string& name, int samples) {
  const auto db = temp(name + ".db");
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(db + s);
  tvac::record::Recorder rec(db);
  rec.setCampaign(name, "op", "SN-" + name, "ch", "", "[campaign]\n");
  const auto run = rec.beginRun(0, "p", "spec", "", "cfg", "model of " + name, "v");
  for (int i = 0; i < samples; ++i) {
    tvac::record::Sample s;
    s.t_s = i;
    s.estimate_c = 0.5 * i;
    rec.sample(run, s);
    rec.event(run, s.t_s, "segment", "e" + std::to_string(i));
  }
  rec.endRun(run, tvac::record::RunState::kPassed, "all limits met");
  rec.commit();
  return db;
}

TEST(LabDatabase, ABenchRoleMayInsertItsOwnRowsOnlyAndNeverChangeOrDeleteAny) {
  REQUIRE_LAB();
  const auto victim_db = oneRunRecord("victim", 20);
  benchDb("victim").sync(victim_db, "victim");
  const auto run = tvac::record::RecordReader(victim_db).runs()[0].uuid;
  EXPECT_EQ(psqlAs("forger", "SELECT count(*) FROM tvac.runs").code, 0);  // reads all
  // What a bench may never do, to anyone's rows.
  for (const std::string& sql : std::vector<std::string>{
           "UPDATE tvac.runs SET bench = bench", "DELETE FROM tvac.samples",
           "DROP TABLE tvac.events", "TRUNCATE tvac.samples", "CREATE TABLE tvac.x (i int)",
           "ALTER TABLE tvac.runs ADD y int",
           // The schema's version and who writes for whom are the owner's.
           "INSERT INTO tvac.schema_info (version) VALUES (99)",
           "INSERT INTO tvac.bench_roles VALUES (current_user, 'victim')",
           // Another bench's history: a state, samples (by COPY, as a sync writes them), events,
           // a metric, a campaign or run in its name.
           "INSERT INTO tvac.run_states (run_uuid, position, state, reason) VALUES ('" + run +
               "', 5, 'failed', 'forged')",
           "INSERT INTO tvac.events (run_uuid, n, t_s, kind, message) VALUES ('" + run +
               "', 999, 0, 'fault', 'forged')",
           "INSERT INTO tvac.metric_values (run_uuid, scope, series, metric, value) VALUES ('" +
               run + "', 'whole', 'x', 'rmse_c', 0)",
           "INSERT INTO tvac.campaigns (uuid, bench, name, operator, payload_serial, chamber, "
           "notes, "
           "file_text, created_utc) VALUES (gen_random_uuid(), 'victim', 'x', 'x', 'x', "
           "'x', 'x', 'x', 'x')",
           "INSERT INTO tvac.models (sha256, text) VALUES ('00', 'not its hash')"}) {
    const auto r = psqlAs("forger", sql);
    EXPECT_NE(r.code, 0) << sql << ": " << r.output;
    EXPECT_NE(r.output.find("ERROR"), std::string::npos) << sql << ": " << r.output;
  }
  const auto copy =
      psqlAs("forger", "COPY tvac.events (run_uuid, n, t_s, kind, message) FROM STDIN;\n" + run +
                           "\t998\t0\tfault\tforged\n\\.");
  EXPECT_NE(copy.code, 0) << copy.output;
  EXPECT_NE(copy.output.find("may not write rows of another bench's run"), std::string::npos)
      << copy.output;
  // The victim's run is as its bench left it.
  const auto counts = labDb().counts(run);
  ASSERT_TRUE(counts);
  EXPECT_EQ(counts->state, "passed");
  EXPECT_EQ(counts->samples, 20);
  EXPECT_EQ(counts->events, 20);
  EXPECT_EQ(counts->states, 1);
  // Its own rows the forger may write, by the same sync; another bench's id it may not.
  const auto own_db = oneRunRecord("forger", 5);
  EXPECT_EQ(benchDb("forger").sync(own_db, "forger").samples, 5);
  try {
    benchDb("forger").sync(own_db, "victim");
    FAIL() << "the forger synced as the victim";
  } catch (const tvac::lab::LabDatabaseError& e) {
    EXPECT_TRUE(e.refused());
    EXPECT_NE(std::string(e.what()).find("may not write bench 'victim''s rows"), std::string::npos)
        << e.what();
  }
  // The desk's role reads and writes nothing.
  EXPECT_EQ(psql(labEnv()["TVAC_LAB_DATABASE"], labEnv().bench_db_password,
                 "SELECT count(*) FROM tvac.samples")
                .code,
            0);
  const auto desk =
      psql(labEnv()["TVAC_LAB_DATABASE"], labEnv().bench_db_password,
           "INSERT INTO tvac.run_states (run_uuid, position, state, reason) VALUES ('" + run +
               "', 6, 'failed', 'x')");
  EXPECT_NE(desk.output.find("permission denied"), std::string::npos) << desk.output;
}

TEST(LabTelemetry, ABenchMayPublishOnlyUnderItsOwnTopics) {
  REQUIRE_LAB();
  const auto& forger = benchIdentity("mqtt-forger");
  benchIdentity("mqtt-victim");
  // Everything below is published retained, so what the broker took is there for a subscriber
  // that comes after, however busy the machine (no wait for a subscription to be in place).
  // Our own client, told it is the victim but logged in as the forger: its status and, as it
  // ends, its offline status.
  {
    tvac::lab::TelemetryOptions o;
    o.broker = forger.broker;
    o.bench = "mqtt-victim";
    o.password = forger.passwords.mqtt_password;
    tvac::lab::Telemetry t(o);
    ASSERT_FALSE(t.waitConnected(std::chrono::seconds(5)));
    t.status(R"({"bench":"mqtt-victim","state":"running","forged":1})");
  }
  // An independent client (MQTT 5, which hears the broker's "not authorized"), and the forger
  // on its own topic as the control, last.
  const std::string pub = "mosquitto_pub -V mqttv5 -h 127.0.0.1 -p " + labEnv()["MQTT_PORT"] +
                          " -u mqtt-forger -P " + forger.passwords.mqtt_password + " -q 1 -r ";
  const auto refused = runCommand(pub + "-t tvac/v1/mqtt-victim/status -m forged-2");
  EXPECT_NE(refused.output.find("Not authorized"), std::string::npos) << refused.output;
  EXPECT_EQ(runCommand(pub + "-t tvac/v1/mqtt-forger/status -m own").code, 0);
  // The desk reads what is retained under both benches (until the first live message or 3 s).
  const auto seen = runCommand("mosquitto_sub -h 127.0.0.1 -p " + labEnv()["MQTT_PORT"] +
                               " -u desk -P " + labEnv().mqtt_password +
                               " --retained-only -v -W 3 -t 'tvac/v1/mqtt-victim/#' -t "
                               "'tvac/v1/mqtt-forger/#'")
                        .output;
  EXPECT_EQ(seen.find("tvac/v1/mqtt-victim"), std::string::npos) << seen;
  EXPECT_NE(seen.find("tvac/v1/mqtt-forger/status own"), std::string::npos) << seen;
}

TEST(LabDatabase, AWrongPasswordNamesHostAndUserAndNeverThePassword) {
  REQUIRE_LAB();
  try {
    tvac::lab::LabDatabase bad(labEnv()["TVAC_LAB_DATABASE"], "not-the-Password-42");
    FAIL() << "connected with a wrong password";
  } catch (const tvac::lab::LabDatabaseError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(e.refused());
    EXPECT_NE(what.find("host 127.0.0.1"), std::string::npos) << what;
    EXPECT_NE(what.find("user tvac_reader"), std::string::npos) << what;
    EXPECT_NE(what.find("password authentication failed"), std::string::npos) << what;
    EXPECT_EQ(what.find("not-the-Password-42"), std::string::npos) << what;
  }
}

TEST(LabTelemetry, OverTlsTheBrokerIsCheckedAgainstTheCaFile) {
  REQUIRE_LAB();
  tvac::lab::TelemetryOptions o;
  o.broker = benchIdentity("tls-bench").broker_tls;
  o.bench = "tls-bench";
  o.password = benchIdentity("tls-bench").passwords.mqtt_password;
  o.ca_file = labEnv()["TVAC_LAB_CA_FILE"];
  {
    tvac::lab::Telemetry t(o);
    const auto problem = t.waitConnected(std::chrono::seconds(5));
    ASSERT_FALSE(problem) << problem->message;
    t.status(R"({"bench":"tls-bench","state":"idle"})");
  }
  // An independent client, over TLS too, reads what was left retained.
  const auto got = runCommand("mosquitto_sub -h 127.0.0.1 -p " + labEnv()["MQTTS_PORT"] +
                              " --cafile '" + labEnv()["TVAC_LAB_CA_FILE"] + "' -u desk -P " +
                              labEnv().mqtt_password + " -t tvac/v1/tls-bench/status -C 1 -W 5");
  EXPECT_NE(got.output.find("\"state\":\"offline\""), std::string::npos) << got.output;
  // A broker whose certificate the CA file does not vouch for is never talked to.
  o.ca_file = labEnv()["TVAC_LAB_OTHER_CA_FILE"];
  tvac::lab::Telemetry stranger(o);
  const auto problem = stranger.waitConnected(std::chrono::seconds(3));
  ASSERT_TRUE(problem);
  EXPECT_FALSE(problem->refused);  // TLS failed before the broker could answer
  // And mqtts:// without a CA file is refused before any connection.
  o.ca_file.clear();
  EXPECT_THROW(tvac::lab::Telemetry bad(o), tvac::InputError);
}

TEST(LabRun, AWrongBrokerPasswordStopsTheRunBeforeAnyInstrumentAndLeaksNothing) {
  REQUIRE_LAB();
  const auto campaign = writeCampaign("wrongpw");
  const std::string secret = "Wrong-Secret-314";
  const auto r = runCommand("TVAC_LAB_MQTT_PASSWORD=" + secret + " " + TVAC_BENCH_EXE +
                            " run --simulate --no-report '" + campaign + "'");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("refused user 'wrongpw'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("127.0.0.1:" + labEnv()["MQTT_PORT"]), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(secret), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("simulators on"), std::string::npos) << "instruments were started";
  EXPECT_FALSE(fs::exists(temp("wrongpw.db"))) << "a refused run left a record";
  for (const auto& f : fs::directory_iterator(testing::TempDir())) {
    if (f.path().filename().string().starts_with("wrongpw")) {
      EXPECT_EQ(readFile(f.path().string()).find(secret), std::string::npos) << f.path();
    }
  }
}

TEST(LabRun, ARoleOfAnotherBenchStopsTheRunBeforeAnythingAndLeavesNoTrace) {
  REQUIRE_LAB();
  const auto campaign = writeCampaign("role-thief");
  const auto& victim = benchIdentity("victim");
  const auto r = runCommand("TVAC_LAB_DATABASE_PASSWORD=" + victim.passwords.database_password +
                            " " + TVAC_BENCH_EXE + " run --simulate --no-report --lab-database '" +
                            victim.database + "' '" + campaign + "'");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("may not write bench 'role-thief''s rows"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("simulators on"), std::string::npos) << "instruments were started";
  EXPECT_EQ(r.output.find(victim.passwords.database_password), std::string::npos) << r.output;
  // No record, no lock beside it, and nothing retained on the broker for a bench that never ran.
  for (const auto& f : fs::directory_iterator(testing::TempDir()))
    EXPECT_FALSE(f.path().filename().string().starts_with("role-thief.db")) << f.path();
  const auto retained =
      runCommand("mosquitto_sub -h 127.0.0.1 -p " + labEnv()["MQTT_PORT"] + " -u desk -P " +
                 labEnv().mqtt_password + " -t tvac/v1/role-thief/status -C 1 -W 2");
  EXPECT_EQ(retained.output.find("state"), std::string::npos) << retained.output;
}

TEST(LabRun, ThreeBenchesAtOnceLandExactlyInOneDatabaseAndEveryEventReachesTheBroker) {
  REQUIRE_LAB();
  std::vector<std::string> names{"bench-a", "bench-b", "bench-c"};
  std::vector<pid_t> subs, benches;
  for (const auto& n : names) {
    fs::remove(temp(n + ".log"));
    fs::remove(temp(n + ".mqtt"));
  }
  for (const auto& n : names) subs.push_back(subscribe(n, temp(n + ".mqtt")));
  // The operator window's Lab tab watches through this.
  tvac::lab::LabWatcher watcher({labEnv()["TVAC_LAB_BROKER"], labEnv().mqtt_password, ""});
  watcher.follow("bench-a");  // the window's charts of the bench it shows
  for (const auto& n : names)
    benches.push_back(spawnBench(writeCampaign(n, 2), temp(n + ".log"), "50"));
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(waitExit(benches[i]), 0) << readFile(temp(names[i] + ".log"));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (const pid_t p : subs) stop(p);
  for (const auto& n : names) {
    SCOPED_TRACE(n);
    const auto db = temp(n + ".db");
    expectLabEqualsRecord(db);
    Seen seen = parseSubscription(readFile(temp(n + ".mqtt")));
    const tvac::record::RecordReader reader(db);
    for (const auto& run : reader.runs()) {
      const auto full = reader.run(run.id);
      std::size_t found = 0;
      for (const auto& e : full.events)
        found += seen.events[run.uuid].count({e.t_s, e.kind, e.message});
      EXPECT_EQ(found, full.events.size()) << "events of run " << run.uuid << " not seen";
      EXPECT_EQ(seen.verdicts.at(run.uuid), run.recorded_state);
      EXPECT_GT(seen.samples.at(run.uuid), 0);
    }
    ASSERT_FALSE(seen.statuses.empty());
    // The campaign's life, once each: idle at the start, finished at the end, then offline.
    EXPECT_EQ(seen.statuses.front(), "idle");
    EXPECT_NE(seen.statuses.at(1), "idle") << "idle published twice at the start";
    EXPECT_EQ(std::count(seen.statuses.begin(), seen.statuses.end(), "finished"), 1);
    EXPECT_EQ(seen.statuses.back(), "offline");  // a clean exit says so
  }
  // Every message each bench published is what the contract says (docs/telemetry), checked by
  // an independent validator; the retained latest verdict and the campaign's verdict in the
  // offline status included.
  {
    std::string files;
    for (const auto& n : names) files += " '" + temp(n + ".mqtt") + "'";
    const auto check =
        runCommand("python3 " + std::string(TVAC_SOURCE_DIR) + "/scripts/check-telemetry.py " +
                   TVAC_SOURCE_DIR + "/docs/telemetry" + files);
    EXPECT_EQ(check.code, 0) << check.output;
    for (const char* kind : {"event", "progress", "sample", "status", "verdict"})
      EXPECT_NE(check.output.find(std::string(" ") + kind), std::string::npos) << check.output;
    const auto text = readFile(temp("bench-b.mqtt"));
    EXPECT_NE(text.find("tvac/v1/bench-b/verdict {"), std::string::npos);
    EXPECT_NE(text.find(R"("state":"offline","campaign":")"), std::string::npos);
    EXPECT_NE(text.find(R"("campaign_verdict":"passed","tests_passed":2})"), std::string::npos)
        << text.substr(text.size() > 2000 ? text.size() - 2000 : 0);
  }
  // The watcher saw each bench's runs to their verdicts, and each going offline at the end.
  std::map<std::string, tvac::lab::BenchView> views;
  for (const auto& v : watcher.snapshot()) views[v.bench] = v;
  for (const auto& n : names) {
    ASSERT_EQ(views.count(n), 1u) << n;
    EXPECT_EQ(views[n].state, "offline");
    EXPECT_EQ(views[n].verdict, "passed");
    EXPECT_EQ(views[n].test_index, 1);
    EXPECT_GE(views[n].points.size(), 2u);  // progress at 1 Hz of a ~5 s test
  }
  {
    // The followed bench's samples of its last run (QoS 0: all of them on a quiet local broker,
    // but not promised).
    std::string run;
    const auto samples = watcher.takeSamples(&run);
    const tvac::record::RecordReader reader(temp("bench-a.db"));
    const auto last = reader.runs().back();
    EXPECT_EQ(run, last.uuid);
    EXPECT_LE(samples.size(), static_cast<std::size_t>(last.samples));
    EXPECT_GE(samples.size(), static_cast<std::size_t>(0.9 * static_cast<double>(last.samples)));
  }
  // A run's report from the lab database says what the report from the bench's record says.
  {
    const auto db = temp("bench-a.db");
    const tvac::record::RecordReader reader(db);
    const auto run = reader.runs().at(1);
    // Fresh folders: each holds this run's report and nothing older (a report's name carries its
    // run's UUID, so an earlier test run's would stay beside it).
    fs::remove_all(temp("local-reports"));
    fs::remove_all(temp("lab-reports"));
    const auto local =
        runCommand(std::string(TVAC_BENCH_EXE) + " report '" + db + "' --run " +
                   std::to_string(run.id) + " --format json --out '" + temp("local-reports") + "'");
    ASSERT_EQ(local.code, 0) << local.output;
    const auto remote =
        runCommand(std::string(TVAC_BENCH_EXE) + " report '" + labEnv()["TVAC_LAB_DATABASE"] +
                   "/run/" + run.uuid + "' --format json --out '" + temp("lab-reports") +
                   "' --secrets '" + labEnv().dir + "/secrets.toml'");
    ASSERT_EQ(remote.code, 0) << remote.output;
    auto jsonIn = [](const std::string& dir) {
      for (const auto& f : fs::directory_iterator(dir)) {
        if (f.path().extension() == ".json") return nlohmann::json::parse(readFile(f.path()));
      }
      return nlohmann::json();
    };
    auto a = jsonIn(temp("local-reports"));
    auto b = jsonIn(temp("lab-reports"));
    ASSERT_FALSE(a.is_null());
    ASSERT_FALSE(b.is_null());
    // Everything but where the record was read from: verdict, metrics, limits, events, plots.
    EXPECT_NE(a["run"]["record"], b["run"]["record"]);
    a["run"].erase("record");
    b["run"].erase("record");
    EXPECT_EQ(a, b);
    EXPECT_EQ(b["recorded_metrics"], "equal");
    // Which bench and which run, on the report of either (issue #27).
    EXPECT_EQ(b["run"]["bench"], "bench-a");
    EXPECT_EQ(b["run"]["uuid"], run.uuid);
  }
  // The lab's own query finds them by payload serial and across benches.
  const auto list = runCommand(std::string(TVAC_BENCH_EXE) + " lab runs '" +
                               labEnv()["TVAC_LAB_DATABASE"] + "' --payload SN-bench-b --json " +
                               "--secrets '" + labEnv().dir + "/secrets.toml'");
  ASSERT_EQ(list.code, 0) << list.output;
  const auto j = nlohmann::json::parse(list.output);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["bench"], "bench-b");
  EXPECT_EQ(j[0]["state"], "passed");
  auto listed = [&](const std::string& filters) {
    const auto r =
        runCommand(std::string(TVAC_BENCH_EXE) + " lab runs '" + labEnv()["TVAC_LAB_DATABASE"] +
                   "' --json " + filters + " --secrets '" + labEnv().dir + "/secrets.toml'");
    EXPECT_EQ(r.code, 0) << r.output;
    return nlohmann::json::parse(r.output, nullptr, false).size();
  };
  EXPECT_EQ(listed("--bench bench-c"), 2u);
  EXPECT_EQ(listed("--bench bench-c --verdict passed"), 2u);
  EXPECT_EQ(listed("--bench bench-c --verdict failed"), 0u);
  EXPECT_EQ(listed("--bench bench-c --since 2000-01-01"), 2u);
  EXPECT_EQ(listed("--bench bench-c --since 2999-01-01"), 0u);
}

TEST(LabRun, ABrokerKilledMidRunComesBackWithTheStatusAndTheEventsItMissed) {
  REQUIRE_LAB();
  const std::string name = "broker-kill";
  const auto campaign = writeCampaign(name, 1, 300);
  const auto db = temp(name + ".db");
  fs::remove(temp(name + ".mqtt"));
  fs::remove(temp(name + ".log"));
  pid_t sub = subscribe(name, temp(name + ".mqtt"));
  const pid_t bench = spawnBench(campaign, temp(name + ".log"), "40");
  waitForSamples(db, 30);
  server("mqtt-kill");  // kill -9: no goodbye, nothing kept
  stop(sub);            // it would reconnect: a new one subscribes after the restart
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // events happen meanwhile
  server("mqtt-start");
  sub = subscribe(name, temp(name + ".mqtt"));
  // The status returns (retained) while the run goes on.
  const auto status =
      runCommand("mosquitto_sub -h 127.0.0.1 -p " + labEnv()["MQTT_PORT"] + " -u desk -P " +
                 labEnv().mqtt_password + " -t tvac/v1/" + name + "/status -C 1 -W 10");
  EXPECT_NE(status.output.find("\"state\":\"running\""), std::string::npos) << status.output;
  EXPECT_EQ(waitExit(bench), 0) << readFile(temp(name + ".log"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  stop(sub);
  const Seen seen = parseSubscription(readFile(temp(name + ".mqtt")));
  const tvac::record::RecordReader reader(db);
  const auto full = reader.run(reader.runs().at(0).id);
  const auto uuid = full.run.uuid;
  std::size_t found = 0;
  bool outage_recorded = false;
  for (const auto& e : full.events) {
    found += seen.events.count(uuid) ? seen.events.at(uuid).count({e.t_s, e.kind, e.message}) : 0;
    outage_recorded =
        outage_recorded || (e.kind == "lab" && e.message.find("back after") != std::string::npos);
  }
  EXPECT_EQ(found, full.events.size()) << "QoS 1 events lost across the outage";
  EXPECT_TRUE(outage_recorded) << "the outage is not in the record";
  EXPECT_EQ(seen.verdicts.count(uuid), 1u);
  expectLabEqualsRecord(db);
}

TEST(LabRun, ADatabaseStoppedMidRunIsCaughtUpWhenItReturns) {
  REQUIRE_LAB();
  const std::string name = "db-stop";
  const auto campaign = writeCampaign(name, 1, 300);
  const auto db = temp(name + ".db");
  fs::remove(temp(name + ".log"));
  const pid_t bench = spawnBench(campaign, temp(name + ".log"), "40");
  waitForSamples(db, 30);
  server("pg-stop");
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  server("pg-start");
  EXPECT_EQ(waitExit(bench), 0) << readFile(temp(name + ".log"));
  expectLabEqualsRecord(db);
  const tvac::record::RecordReader reader(db);
  const auto full = reader.run(reader.runs().at(0).id);
  int lost = 0, back = 0;
  for (const auto& e : full.events) {
    lost += e.kind == "lab" && e.message.find(" lost: ") != std::string::npos;
    back += e.kind == "lab" && e.message.find(" back; copied") != std::string::npos;
  }
  EXPECT_EQ(lost, 1);
  EXPECT_EQ(back, 1);
}

TEST(LabRun, ABenchKilledAndResumedLeavesNoSampleMissingOrDoubled) {
  REQUIRE_LAB();
  const std::string name = "kill-resume";
  const auto campaign = writeCampaign(name, 2);
  const auto db = temp(name + ".db");
  fs::remove(temp(name + ".log"));
  const pid_t bench = spawnBench(campaign, temp(name + ".log"), "40");
  waitForSamples(db, 20);
  // Killed once the lab holds part of the first run (the sync runs every 2 s).
  auto lab = labDb();
  const auto uuid = tvac::record::RecordReader(db).runs().at(0).uuid;
  for (int i = 0; i < 500; ++i) {
    const auto c = lab.counts(uuid);
    if (c && c->samples > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(bench, SIGKILL);
  waitExit(bench);
  const auto partial = lab.counts(uuid);
  ASSERT_TRUE(partial);
  EXPECT_GT(partial->samples, 0);
  EXPECT_EQ(partial->state, "running");
  const pid_t resumed = spawnBench(campaign, temp(name + ".log"), "50", {"--resume"});
  EXPECT_EQ(waitExit(resumed), 0) << readFile(temp(name + ".log"));
  expectLabEqualsRecord(db);
  const auto after = lab.counts(uuid);
  ASSERT_TRUE(after);
  EXPECT_EQ(after->state, "interrupted");
  EXPECT_EQ(after->states, 2);  // running, then interrupted: appended, never changed
  // And once more by hand: nothing to copy.
  const auto again = runCommand(std::string(TVAC_BENCH_EXE) + " lab sync '" + db + "' '" +
                                benchIdentity(name).database + "' --bench " + name +
                                " --secrets '" + benchIdentity(name).secrets + "'");
  EXPECT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("copied 0 sample(s)"), std::string::npos) << again.output;
}

}  // namespace
