#include "record/writer.h"

#include <sqlite3.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <memory>

#include "common/input_error.h"
#include "common/utc_text.h"
#include "record/schema.h"

namespace tvac::record {
namespace {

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
    case RunState::kInvalid:
      return "invalid";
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
    // Our schema goes only into a new database or one of our records: never into another SQLite
    // file given by mistake, nor appended to a record a newer version wrote.
    const auto kind = inspect(db_);
    if (!kind.empty && !kind.ours) {
      throw InputError(path, 0, "",
                       "is an SQLite database but not a tvac-bench record (its tables: " +
                           kind.tables + "); give a new file or a campaign record");
    }
    if (kind.ours && kind.version > kRecordSchema) {
      throw InputError(path, 0, "",
                       "was written by a newer tvac-bench (record schema " +
                           std::to_string(kind.version) + "); this version writes schema " +
                           std::to_string(kRecordSchema) +
                           " and will not append to it: record to a new file");
    }
    exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; PRAGMA foreign_keys=ON;");
    if (kind.ours) migrate(db_, path, kind.version);
    exec(schemaSql());
    exec(("INSERT INTO schema_info SELECT " + std::to_string(kRecordSchema) +
          " WHERE NOT EXISTS (SELECT 1 FROM schema_info);")
             .c_str());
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
    insert_estimate_ = prepare("INSERT INTO estimates VALUES (?1,?2,?3,?4)");
  } catch (...) {
    sqlite3_finalize(insert_estimate_);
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
  sqlite3_finalize(insert_estimate_);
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
      (std::string("INSERT INTO campaign (id, name, operator, payload_serial, chamber, notes, "
                   "file_text, created_utc, uuid) VALUES (1,?1,?2,?3,?4,?5,?6,?7,") +
       uuidSql() +
       ") ON CONFLICT(id) DO UPDATE SET "
       "name=excluded.name, operator=excluded.operator, payload_serial=excluded.payload_serial, "
       "chamber=excluded.chamber, notes=excluded.notes, file_text=excluded.file_text")
          .c_str());
  bindText(s, 1, name);
  bindText(s, 2, op);
  bindText(s, 3, serial);
  bindText(s, 4, chamber);
  bindText(s, 5, notes);
  bindText(s, 6, text);
  bindText(s, 7, utcNowText());
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) fail("writing the campaign");
}

std::int64_t Recorder::beginRun(int test_index, const std::string& profile, const std::string& spec,
                                const std::string& profile_text, const std::string& config,
                                const std::string& model, const std::string& version) {
  commit();
  auto* s = prepare(
      (std::string("INSERT INTO runs (test_index, profile, profile_spec, state, started_utc, "
                   "config_text, model_text, software_version, profile_text, uuid) VALUES "
                   "(?1,?2,?3,'running',?4,?5,?6,?7,?8,") +
       uuidSql() + ")")
          .c_str());
  sqlite3_bind_int(s, 1, test_index);
  bindText(s, 2, profile);
  bindText(s, 3, spec);
  bindText(s, 4, utcNowText());
  bindText(s, 5, config);
  bindText(s, 6, model);
  bindText(s, 7, version);
  bindText(s, 8, profile_text);
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) fail("starting a run");
  return sqlite3_last_insert_rowid(db_);
}

std::string Recorder::runUuid(std::int64_t run) {
  auto* s = prepare("SELECT uuid FROM runs WHERE id = ?1");
  sqlite3_bind_int64(s, 1, run);
  std::string out;
  if (sqlite3_step(s) == SQLITE_ROW) {
    if (const auto* t = sqlite3_column_text(s, 0)) out = reinterpret_cast<const char*>(t);
  }
  sqlite3_finalize(s);
  return out;
}

void Recorder::sample(std::int64_t run, const Sample& x) {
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

void Recorder::estimate(std::int64_t run, double t_s, const std::string& estimator,
                        double estimate_c) {
  beginIfNeeded();
  auto* s = insert_estimate_;
  sqlite3_bind_int64(s, 1, run);
  sqlite3_bind_double(s, 2, t_s);
  sqlite3_bind_text(s, 3, estimator.c_str(), -1, SQLITE_TRANSIENT);
  bindReal(s, 4, estimate_c);
  const int rc = sqlite3_step(s);
  sqlite3_reset(s);
  if (rc != SQLITE_DONE) fail("writing an estimate");
}

void Recorder::metrics(std::int64_t run, const std::string& scope, const std::string& series,
                       const estimator::ErrorMetrics& m) {
  beginIfNeeded();
  auto* s = prepare("INSERT INTO metric_values VALUES (?1,?2,?3,?4,?5)");
  for (const auto& def : estimator::metricTable()) {
    sqlite3_bind_int64(s, 1, run);
    bindText(s, 2, scope);
    bindText(s, 3, series);
    bindText(s, 4, std::string(def.name));
    bindReal(s, 5, def.value(m));
    const int rc = sqlite3_step(s);
    sqlite3_reset(s);
    if (rc != SQLITE_DONE) {
      sqlite3_finalize(s);
      fail("writing metrics");
    }
  }
  sqlite3_finalize(s);
}

void Recorder::counts(std::int64_t run, const std::map<std::string, double>& counts) {
  beginIfNeeded();
  auto* s = prepare("INSERT INTO run_counts VALUES (?1,?2,?3)");
  for (const auto& [name, value] : counts) {
    sqlite3_bind_int64(s, 1, run);
    bindText(s, 2, name);
    bindReal(s, 3, value);
    const int rc = sqlite3_step(s);
    sqlite3_reset(s);
    if (rc != SQLITE_DONE) {
      sqlite3_finalize(s);
      fail("writing the run's counts");
    }
  }
  sqlite3_finalize(s);
}

void Recorder::limits(std::int64_t run, const std::vector<LimitRecord>& limits) {
  beginIfNeeded();
  auto* s = prepare("INSERT INTO limits VALUES (?1,?2,?3,?4,?5,?6,?7,?8,?9,?10)");
  int position = 0;
  for (const auto& l : limits) {
    sqlite3_bind_int64(s, 1, run);
    sqlite3_bind_int(s, 2, position++);
    bindText(s, 3, l.description);
    bindText(s, 4, l.metric);
    bindText(s, 5, l.scope);
    bindText(s, 6, l.segment);
    if (l.min)
      bindReal(s, 7, *l.min);
    else
      sqlite3_bind_null(s, 7);
    if (l.max)
      bindReal(s, 8, *l.max);
    else
      sqlite3_bind_null(s, 8);
    bindReal(s, 9, l.value);
    sqlite3_bind_int(s, 10, l.passed ? 1 : 0);
    const int rc = sqlite3_step(s);
    sqlite3_reset(s);
    if (rc != SQLITE_DONE) {
      sqlite3_finalize(s);
      fail("writing limits");
    }
  }
  sqlite3_finalize(s);
}

void Recorder::endRun(std::int64_t run, RunState state, const std::string& reason) {
  auto* s = prepare("UPDATE runs SET state = ?1, reason = ?2, ended_utc = ?3 WHERE id = ?4");
  bindText(s, 1, runStateName(state));
  bindText(s, 2, reason);
  bindText(s, 3, utcNowText());
  sqlite3_bind_int64(s, 4, run);
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) fail("closing a run");
  commit();
}

std::int64_t Recorder::importRun(const RunRecord& r) {
  commit();
  exec("BEGIN;");
  in_transaction_ = true;
  {
    auto* s = prepare(
        "INSERT INTO campaign (id, name, operator, payload_serial, chamber, notes, file_text, "
        "created_utc, uuid) VALUES (1,?1,?2,?3,?4,?5,?6,?7,?8) ON CONFLICT(id) DO NOTHING");
    bindText(s, 1, r.campaign.name);
    bindText(s, 2, r.campaign.operator_name);
    bindText(s, 3, r.campaign.payload_serial);
    bindText(s, 4, r.campaign.chamber);
    bindText(s, 5, r.campaign.notes);
    bindText(s, 6, r.campaign.file_text);
    bindText(s, 7, r.campaign.created_utc);
    bindText(s, 8, r.campaign.uuid);
    const int rc = sqlite3_step(s);
    sqlite3_finalize(s);
    if (rc != SQLITE_DONE) fail("importing the campaign");
  }
  std::int64_t id = 0;
  {
    auto* s = prepare(
        "INSERT INTO runs (id, test_index, profile, profile_spec, state, reason, started_utc, "
        "ended_utc, config_text, model_text, software_version, profile_text, uuid) VALUES "
        "(?1,?2,?3,?4,?5,?6,?7,NULLIF(?8, ''),?9,?10,?11,?12,?13)");
    // The run keeps its id unless this record already has one of that id.
    if (r.run.id > 0 && !hasRunId(r.run.id)) sqlite3_bind_int64(s, 1, r.run.id);
    sqlite3_bind_int(s, 2, r.run.test_index);
    bindText(s, 3, r.run.profile);
    bindText(s, 4, r.run.profile_spec);
    bindText(s, 5, r.run.recorded_state);
    bindText(s, 6, r.run.reason);
    bindText(s, 7, r.run.started_utc);
    bindText(s, 8, r.run.ended_utc);
    bindText(s, 9, r.config_text);
    bindText(s, 10, r.model_text);
    bindText(s, 11, r.software_version);
    bindText(s, 12, r.profile_text);
    bindText(s, 13, r.run.uuid);
    const int rc = sqlite3_step(s);
    sqlite3_finalize(s);
    if (rc != SQLITE_DONE) fail("importing a run");
    id = sqlite3_last_insert_rowid(db_);
  }
  for (const auto& x : r.samples) sample(id, x);
  for (const auto& [label, values] : r.companions) {
    for (const auto& [t, v] : values) estimate(id, t, label, v);
  }
  // reading() binds its texts without copying: each is bound again before the next step.
  for (const auto& x : r.readings)
    reading(id, x.t_s, x.device.c_str(), x.quantity.c_str(), x.value);
  for (const auto& e : r.events) event(id, e.t_s, e.kind, e.message);
  {
    auto* s = prepare("INSERT INTO metric_values VALUES (?1,?2,?3,?4,?5)");
    for (const auto& m : r.metrics) {
      for (const auto& [metric, value] : m.values) {
        sqlite3_bind_int64(s, 1, id);
        bindText(s, 2, m.scope);
        bindText(s, 3, m.series);
        bindText(s, 4, metric);
        bindReal(s, 5, value);
        const int rc = sqlite3_step(s);
        sqlite3_reset(s);
        if (rc != SQLITE_DONE) {
          sqlite3_finalize(s);
          fail("importing metrics");
        }
      }
    }
    sqlite3_finalize(s);
  }
  if (r.limits_recorded) limits(id, r.limits);
  counts(id, r.counts);
  commit();
  return id;
}

bool Recorder::hasRunId(std::int64_t id) {
  auto* s = prepare("SELECT 1 FROM runs WHERE id = ?1");
  sqlite3_bind_int64(s, 1, id);
  const bool found = sqlite3_step(s) == SQLITE_ROW;
  sqlite3_finalize(s);
  return found;
}

std::vector<RunSummary> Recorder::runs() {
  commit();
  std::vector<RunSummary> out;
  auto* s = prepare(
      "SELECT id, test_index, profile, state, reason, (SELECT COUNT(*) FROM samples WHERE "
      "run_id = runs.id) FROM runs ORDER BY id");
  auto text = [&](int col) {
    const auto* t = sqlite3_column_text(s, col);
    return std::string(t ? reinterpret_cast<const char*>(t) : "");
  };
  while (sqlite3_step(s) == SQLITE_ROW) {
    RunSummary r;
    r.id = sqlite3_column_int64(s, 0);
    r.test_index = sqlite3_column_int(s, 1);
    r.profile = text(2);
    r.state = r.recorded_state = text(3);
    r.reason = text(4);
    r.samples = sqlite3_column_int64(s, 5);
    out.push_back(std::move(r));
  }
  sqlite3_finalize(s);
  return out;
}

}  // namespace tvac::record
