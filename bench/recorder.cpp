#include "bench/recorder.h"

#include <sqlite3.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <memory>

#include "common/input_error.h"

namespace tvac::bench {
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS schema_info (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS campaign (
  id INTEGER PRIMARY KEY CHECK (id = 1),
  name TEXT NOT NULL, operator TEXT, payload_serial TEXT, chamber TEXT, notes TEXT,
  file_text TEXT NOT NULL, created_utc TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
  id INTEGER PRIMARY KEY,
  test_index INTEGER NOT NULL, profile TEXT NOT NULL, profile_spec TEXT NOT NULL,
  state TEXT NOT NULL, reason TEXT NOT NULL DEFAULT '',
  started_utc TEXT NOT NULL, ended_utc TEXT,
  config_text TEXT NOT NULL, model_text TEXT NOT NULL, software_version TEXT NOT NULL,
  profile_text TEXT);
CREATE TABLE IF NOT EXISTS samples (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  t_s REAL NOT NULL, segment INTEGER NOT NULL,
  payload_seq INTEGER NOT NULL, payload_t_ms INTEGER NOT NULL,
  t0_c REAL, t1_c REAL, t2_c REAL, t3_c REAL, heater_w REAL, status INTEGER,
  reference_c REAL, reference_t_s REAL, pressure_kpa REAL, pressure_t_s REAL,
  air_c REAL, air_t_s REAL, air_setpoint_c REAL, pressure_setpoint_kpa REAL,
  estimate_c REAL);
CREATE INDEX IF NOT EXISTS samples_by_run ON samples(run_id, t_s);
CREATE TABLE IF NOT EXISTS readings (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  t_s REAL NOT NULL, device TEXT NOT NULL, quantity TEXT NOT NULL, value REAL);
CREATE TABLE IF NOT EXISTS events (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  t_s REAL NOT NULL, kind TEXT NOT NULL, message TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS metrics (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  scope TEXT NOT NULL, series TEXT NOT NULL, count INTEGER NOT NULL,
  max_c REAL, mean_c REAL, min_c REAL, rmse_c REAL, r2 REAL, slope REAL, intercept_c REAL);
)sql";

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void bindText(sqlite3_stmt* s, int i, const std::string& v) {
  sqlite3_bind_text(s, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
}

void bindReal(sqlite3_stmt* s, int i, double v) {
  if (std::isnan(v)) {
    sqlite3_bind_null(s, i);
  } else {
    sqlite3_bind_double(s, i, v);
  }
}

}  // namespace

const char* runStateName(RunState s) {
  switch (s) {
    case RunState::kRunning:
      return "running";
    case RunState::kPassed:
      return "passed";
    case RunState::kFailed:
      return "failed";
    case RunState::kAborted:
      return "aborted";
    case RunState::kInterrupted:
      return "interrupted";
    case RunState::kError:
      return "error";
  }
  return "?";
}

void Recorder::fail(const std::string& what) {
  throw InputError(path_, 0, "", what + ": " + (db_ ? sqlite3_errmsg(db_) : "cannot open"));
}

void Recorder::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "error";
    sqlite3_free(err);
    throw InputError(path_, 0, "", std::string("database: ") + msg);
  }
}

sqlite3_stmt* Recorder::prepare(const char* sql) {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, sql, -1, &s, nullptr) != SQLITE_OK) fail("preparing a statement");
  return s;
}

Recorder::Recorder(const std::string& path) : path_(path) {
  // One writer per record: a second bench recording into the same file would interleave runs.
  lock_ = std::make_unique<RecordLock>(path);
  if (!lock_->held()) {
    throw InputError(path, 0, "",
                     "another tvac-bench is recording to this database (it holds " +
                         RecordLock::pathFor(path) + "); wait for it, or give another --db");
  }
  // SQLite would replay a stale write-ahead log into a new database: old runs would reappear.
  if (!std::filesystem::exists(path) && std::filesystem::exists(path + "-wal")) {
    throw InputError(path, 0, "",
                     "the database is missing but its write-ahead log " + path +
                         "-wal is still there; restore the database, or delete " + path +
                         "-wal and " + path + "-shm to start a new record");
  }
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "cannot open";
    sqlite3_close(db_);  // SQLite hands out a connection even when opening fails
    db_ = nullptr;
    throw InputError(path, 0, "", "cannot open the campaign database: " + why);
  }
  // A constructor that throws runs no destructor: what was opened is closed here.
  try {
    sqlite3_busy_timeout(db_, 5000);
    checkIsRecord();
    exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=ON;");
    exec(kSchema);
    exec(("INSERT INTO schema_info SELECT " + std::to_string(kRecordSchema) +
          " WHERE NOT EXISTS (SELECT 1 FROM schema_info);")
             .c_str());
    migrate();
    // A run still 'running' belongs to a process that died: say so.
    exec(
        "UPDATE runs SET state = 'interrupted', reason = 'the bench stopped without closing the "
        "run (crash, kill or power loss)', ended_utc = NULL WHERE state = 'running';");
    interrupted_on_open_ = sqlite3_changes(db_);
    insert_sample_ = prepare(
        "INSERT INTO samples VALUES "
        "(?1,?2,?3,?4,?5,?6,?7,?8,?9,?10,?11,?12,?13,?14,?15,?16,?17,?18,"
        "?19,?20)");
    insert_event_ = prepare("INSERT INTO events VALUES (?1,?2,?3,?4)");
    insert_reading_ = prepare("INSERT INTO readings VALUES (?1,?2,?3,?4,?5)");
  } catch (...) {
    sqlite3_finalize(insert_sample_);
    sqlite3_finalize(insert_event_);
    sqlite3_finalize(insert_reading_);
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
  last_commit_ = std::chrono::steady_clock::now();
}

Recorder::~Recorder() {
  try {
    commit();
  } catch (...) {
    // A destructor cannot report; the WAL keeps what was committed.
  }
  sqlite3_finalize(insert_sample_);
  sqlite3_finalize(insert_event_);
  sqlite3_finalize(insert_reading_);
  sqlite3_close(db_);
}

void Recorder::commit() {
  if (in_transaction_) exec("COMMIT;");
  in_transaction_ = false;
  last_commit_ = std::chrono::steady_clock::now();
}

void Recorder::beginIfNeeded() {
  if (in_transaction_) return;
  exec("BEGIN;");
  in_transaction_ = true;
}

void Recorder::commitIfDue() {
  if (std::chrono::steady_clock::now() - last_commit_ >= std::chrono::seconds(1)) commit();
}

void Recorder::setCampaign(const std::string& name, const std::string& op,
                           const std::string& serial, const std::string& chamber,
                           const std::string& notes, const std::string& text) {
  auto* s = prepare(
      "INSERT INTO campaign VALUES (1,?1,?2,?3,?4,?5,?6,?7) ON CONFLICT(id) DO UPDATE SET "
      "name=excluded.name, operator=excluded.operator, payload_serial=excluded.payload_serial, "
      "chamber=excluded.chamber, notes=excluded.notes, file_text=excluded.file_text");
  bindText(s, 1, name);
  bindText(s, 2, op);
  bindText(s, 3, serial);
  bindText(s, 4, chamber);
  bindText(s, 5, notes);
  bindText(s, 6, text);
  bindText(s, 7, utcNow());
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) fail("writing the campaign");
}

void Recorder::checkIsRecord() {
  // Our schema goes only into a new database or one of our records: never into another SQLite
  // file given by mistake.
  auto* s = prepare(
      "SELECT group_concat(name, ', '), SUM(name = 'schema_info') FROM sqlite_schema WHERE "
      "type = 'table' AND name NOT LIKE 'sqlite_%'");
  std::string tables;
  bool ours = false;
  if (sqlite3_step(s) == SQLITE_ROW) {
    if (const auto* t = sqlite3_column_text(s, 0)) tables = reinterpret_cast<const char*>(t);
    ours = sqlite3_column_int(s, 1) > 0;
  }
  sqlite3_finalize(s);
  if (!tables.empty() && !ours) {
    throw InputError(path_, 0, "",
                     "is an SQLite database but not a tvac-bench record (its tables: " + tables +
                         "); give a new file or a campaign record");
  }
  if (!ours) return;
  auto* v = prepare("SELECT MAX(version) FROM schema_info");
  const int version = sqlite3_step(v) == SQLITE_ROW ? sqlite3_column_int(v, 0) : 0;
  sqlite3_finalize(v);
  if (version > kRecordSchema) {
    throw InputError(path_, 0, "",
                     "was written by a newer tvac-bench (record schema " + std::to_string(version) +
                         "); this version writes schema " + std::to_string(kRecordSchema) +
                         " and will not append to it: record to a new file");
  }
}

void Recorder::migrate() {
  // Version 1 (before reports) had no runs.profile_text: add it; such runs keep NULL there.
  auto* s = prepare("SELECT version FROM schema_info");
  const int version = sqlite3_step(s) == SQLITE_ROW ? sqlite3_column_int(s, 0) : 1;
  sqlite3_finalize(s);
  if (version >= 2) return;
  exec("ALTER TABLE runs ADD COLUMN profile_text TEXT; UPDATE schema_info SET version = 2;");
}

std::int64_t Recorder::beginRun(int test_index, const std::string& profile, const std::string& spec,
                                const std::string& profile_text, const std::string& config,
                                const std::string& model, const std::string& version) {
  commit();
  auto* s = prepare(
      "INSERT INTO runs (test_index, profile, profile_spec, state, started_utc, config_text, "
      "model_text, software_version, profile_text) VALUES (?1,?2,?3,'running',?4,?5,?6,?7,?8)");
  sqlite3_bind_int(s, 1, test_index);
  bindText(s, 2, profile);
  bindText(s, 3, spec);
  bindText(s, 4, utcNow());
  bindText(s, 5, config);
  bindText(s, 6, model);
  bindText(s, 7, version);
  bindText(s, 8, profile_text);
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) fail("starting a run");
  return sqlite3_last_insert_rowid(db_);
}

void Recorder::sample(std::int64_t run, const AlignedSample& x) {
  beginIfNeeded();
  auto* s = insert_sample_;
  sqlite3_bind_int64(s, 1, run);
  bindReal(s, 2, x.t_s);
  sqlite3_bind_int(s, 3, x.segment);
  sqlite3_bind_int64(s, 4, x.payload_seq);
  sqlite3_bind_int64(s, 5, static_cast<sqlite3_int64>(x.payload_t_ms));
  for (int i = 0; i < 4; ++i) bindReal(s, 6 + i, x.node_c[i]);
  bindReal(s, 10, x.heater_w);
  sqlite3_bind_int(s, 11, x.status);
  bindReal(s, 12, x.reference_c);
  bindReal(s, 13, x.reference_t_s);
  bindReal(s, 14, x.pressure_kpa);
  bindReal(s, 15, x.pressure_t_s);
  bindReal(s, 16, x.air_c);
  bindReal(s, 17, x.air_t_s);
  bindReal(s, 18, x.air_setpoint_c);
  bindReal(s, 19, x.pressure_setpoint_kpa);
  bindReal(s, 20, x.estimate_c);
  const int rc = sqlite3_step(s);
  sqlite3_reset(s);
  if (rc != SQLITE_DONE) fail("writing a sample");
}

void Recorder::event(std::int64_t run, double t_s, const std::string& kind,
                     const std::string& message) {
  beginIfNeeded();
  auto* s = insert_event_;
  sqlite3_bind_int64(s, 1, run);
  sqlite3_bind_double(s, 2, t_s);
  bindText(s, 3, kind);
  bindText(s, 4, message);
  const int rc = sqlite3_step(s);
  sqlite3_reset(s);
  if (rc != SQLITE_DONE) fail("writing an event");
}

void Recorder::reading(std::int64_t run, double t_s, const char* device, const char* quantity,
                       double value) {
  beginIfNeeded();
  auto* s = insert_reading_;
  sqlite3_bind_int64(s, 1, run);
  sqlite3_bind_double(s, 2, t_s);
  sqlite3_bind_text(s, 3, device, -1, SQLITE_STATIC);
  sqlite3_bind_text(s, 4, quantity, -1, SQLITE_STATIC);
  bindReal(s, 5, value);
  const int rc = sqlite3_step(s);
  sqlite3_reset(s);
  if (rc != SQLITE_DONE) fail("writing a reading");
}

void Recorder::metrics(std::int64_t run, const std::string& scope, const std::string& series,
                       const estimator::ErrorMetrics& m) {
  auto* s = prepare("INSERT INTO metrics VALUES (?1,?2,?3,?4,?5,?6,?7,?8,?9,?10,?11)");
  sqlite3_bind_int64(s, 1, run);
  bindText(s, 2, scope);
  bindText(s, 3, series);
  sqlite3_bind_int64(s, 4, static_cast<sqlite3_int64>(m.count));
  bindReal(s, 5, m.max_c);
  bindReal(s, 6, m.mean_c);
  bindReal(s, 7, m.min_c);
  bindReal(s, 8, m.rmse_c);
  bindReal(s, 9, m.r2);
  bindReal(s, 10, m.slope);
  bindReal(s, 11, m.intercept_c);
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) fail("writing metrics");
}

void Recorder::endRun(std::int64_t run, RunState state, const std::string& reason) {
  auto* s = prepare("UPDATE runs SET state = ?1, reason = ?2, ended_utc = ?3 WHERE id = ?4");
  bindText(s, 1, runStateName(state));
  bindText(s, 2, reason);
  bindText(s, 3, utcNow());
  sqlite3_bind_int64(s, 4, run);
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) fail("closing a run");
  commit();
}

std::vector<RunInfo> Recorder::runs() {
  commit();
  std::vector<RunInfo> out;
  auto* s = prepare(
      "SELECT id, test_index, profile, state, reason, (SELECT COUNT(*) FROM samples WHERE "
      "run_id = runs.id) FROM runs ORDER BY id");
  while (sqlite3_step(s) == SQLITE_ROW) {
    RunInfo r;
    r.id = sqlite3_column_int64(s, 0);
    r.test_index = sqlite3_column_int(s, 1);
    r.profile = reinterpret_cast<const char*>(sqlite3_column_text(s, 2));
    r.state = reinterpret_cast<const char*>(sqlite3_column_text(s, 3));
    r.reason = reinterpret_cast<const char*>(sqlite3_column_text(s, 4));
    r.samples = sqlite3_column_int64(s, 5);
    out.push_back(std::move(r));
  }
  sqlite3_finalize(s);
  return out;
}

}  // namespace tvac::bench
