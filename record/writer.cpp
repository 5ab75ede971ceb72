#include "record/writer.h"

#include <sqlite3.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <memory>

#include "common/input_error.h"
#include "common/utc_text.h"
#include "record/sample_columns.h"
#include "record/schema.h"
#include "record/statement.h"

namespace tvac::record {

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

void Recorder::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "error";
    sqlite3_free(err);
    throw InputError(path_, 0, "", std::string("database: ") + msg);
  }
}

Statement Recorder::prepare(const std::string& sql, std::string what) {
  return Statement(db_, sql, path_, std::move(what));
}

namespace {

// "INSERT INTO samples (run_id, t_s, ...) VALUES (?1, ?2, ...)", from the column table.
std::string insertSampleSql() {
  std::string sql = "INSERT INTO samples (run_id, " + sampleColumnList() + ") VALUES (?1";
  for (std::size_t i = 0; i < sampleColumns().size(); ++i) sql += ", ?" + std::to_string(i + 2);
  return sql + ")";
}

}  // namespace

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
    exec("INSERT INTO schema_info SELECT " + std::to_string(kRecordSchema) +
         " WHERE NOT EXISTS (SELECT 1 FROM schema_info);");
    // A run still 'running' belongs to a process that died: say so.
    exec(
        "UPDATE runs SET state = 'interrupted', reason = 'the bench stopped without closing the "
        "run (crash, kill or power loss)', ended_utc = NULL WHERE state = 'running';");
    interrupted_on_open_ = sqlite3_changes(db_);
    insert_sample_ = std::make_unique<Statement>(prepare(insertSampleSql(), "writing a sample"));
    insert_event_ = std::make_unique<Statement>(
        prepare("INSERT INTO events VALUES (?1,?2,?3,?4)", "writing an event"));
    insert_reading_ = std::make_unique<Statement>(
        prepare("INSERT INTO readings VALUES (?1,?2,?3,?4,?5)", "writing a reading"));
    insert_estimate_ = std::make_unique<Statement>(
        prepare("INSERT INTO estimates VALUES (?1,?2,?3,?4)", "writing an estimate"));
  } catch (...) {
    insert_sample_.reset();
    insert_event_.reset();
    insert_reading_.reset();
    insert_estimate_.reset();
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
  insert_sample_.reset();
  insert_event_.reset();
  insert_reading_.reset();
  insert_estimate_.reset();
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
  prepare(std::string("INSERT INTO campaign (id, name, operator, payload_serial, chamber, notes, "
                      "file_text, created_utc, uuid) VALUES (1,?1,?2,?3,?4,?5,?6,?7,") +
              uuidSql() +
              ") ON CONFLICT(id) DO UPDATE SET "
              "name=excluded.name, operator=excluded.operator, "
              "payload_serial=excluded.payload_serial, chamber=excluded.chamber, "
              "notes=excluded.notes, file_text=excluded.file_text",
          "writing the campaign")
      .bind(1, name)
      .bind(2, op)
      .bind(3, serial)
      .bind(4, chamber)
      .bind(5, notes)
      .bind(6, text)
      .bind(7, utcNowText())
      .run();
}

std::int64_t Recorder::beginRun(int test_index, const std::string& profile, const std::string& spec,
                                const std::string& profile_text, const std::string& config,
                                const std::string& model, const std::string& version,
                                const std::string& settings) {
  commit();
  prepare(std::string("INSERT INTO runs (test_index, profile, profile_spec, state, started_utc, "
                      "config_text, model_text, software_version, profile_text, settings_text, "
                      "uuid) VALUES (?1,?2,?3,'running',?4,?5,?6,?7,?8,?9,") +
              uuidSql() + ")",
          "starting a run")
      .bind(9, settings)
      .bind(1, test_index)
      .bind(2, profile)
      .bind(3, spec)
      .bind(4, utcNowText())
      .bind(5, config)
      .bind(6, model)
      .bind(7, version)
      .bind(8, profile_text)
      .run();
  return sqlite3_last_insert_rowid(db_);
}

std::string Recorder::runUuid(std::int64_t run) {
  auto q = prepare("SELECT uuid FROM runs WHERE id = ?1", "reading a run's UUID");
  q.bind(1, run);
  return q.step() ? q.text(0) : std::string();
}

void Recorder::sample(std::int64_t run, const Sample& x) {
  beginIfNeeded();
  auto& s = *insert_sample_;
  s.bind(1, run);
  int index = 2;
  for (const auto& c : sampleColumns()) {
    const double v = c.get(x);
    if (c.integer)
      s.bind(index++, static_cast<std::int64_t>(v));
    else
      s.bind(index++, v);
  }
  s.run();
}

void Recorder::event(std::int64_t run, double t_s, const std::string& kind,
                     const std::string& message) {
  beginIfNeeded();
  insert_event_->bind(1, run).bind(2, t_s).bind(3, kind).bind(4, message).run();
}

void Recorder::reading(std::int64_t run, double t_s, const char* device, const char* quantity,
                       double value) {
  beginIfNeeded();
  insert_reading_->bind(1, run)
      .bind(2, t_s)
      .bind(3, std::string(device))
      .bind(4, std::string(quantity))
      .bind(5, value)
      .run();
}

void Recorder::estimate(std::int64_t run, double t_s, const std::string& estimator,
                        double estimate_c) {
  beginIfNeeded();
  insert_estimate_->bind(1, run).bind(2, t_s).bind(3, estimator).bind(4, estimate_c).run();
}

void Recorder::metrics(std::int64_t run, const std::string& scope, const std::string& series,
                       const estimator::ErrorMetrics& m) {
  beginIfNeeded();
  auto s = prepare("INSERT INTO metric_values VALUES (?1,?2,?3,?4,?5)", "writing metrics");
  for (const auto& def : estimator::metricTable())
    s.bind(1, run)
        .bind(2, scope)
        .bind(3, series)
        .bind(4, std::string(def.name))
        .bind(5, def.value(m))
        .run();
}

void Recorder::counts(std::int64_t run, const std::map<std::string, double>& counts) {
  beginIfNeeded();
  auto s = prepare("INSERT INTO run_counts VALUES (?1,?2,?3)", "writing the run's counts");
  for (const auto& [name, value] : counts) s.bind(1, run).bind(2, name).bind(3, value).run();
}

void Recorder::limits(std::int64_t run, const std::vector<LimitRecord>& limits) {
  beginIfNeeded();
  auto s = prepare("INSERT INTO limits VALUES (?1,?2,?3,?4,?5,?6,?7,?8,?9,?10)", "writing limits");
  int position = 0;
  for (const auto& l : limits) {
    s.bind(1, run)
        .bind(2, position++)
        .bind(3, l.description)
        .bind(4, l.metric)
        .bind(5, l.scope)
        .bind(6, l.segment)
        .bind(7, l.min)
        .bind(8, l.max)
        .bind(9, l.value)
        .bind(10, l.passed ? 1 : 0)
        .run();
  }
}

void Recorder::endRun(std::int64_t run, RunState state, const std::string& reason) {
  prepare("UPDATE runs SET state = ?1, reason = ?2, ended_utc = ?3 WHERE id = ?4", "closing a run")
      .bind(1, std::string(runStateName(state)))
      .bind(2, reason)
      .bind(3, utcNowText())
      .bind(4, run)
      .run();
  commit();
}

std::int64_t Recorder::importRun(const RunRecord& r) {
  commit();
  exec("BEGIN;");
  in_transaction_ = true;
  prepare(
      "INSERT INTO campaign (id, name, operator, payload_serial, chamber, notes, file_text, "
      "created_utc, uuid) VALUES (1,?1,?2,?3,?4,?5,?6,?7,?8) ON CONFLICT(id) DO NOTHING",
      "importing the campaign")
      .bind(1, r.campaign.name)
      .bind(2, r.campaign.operator_name)
      .bind(3, r.campaign.payload_serial)
      .bind(4, r.campaign.chamber)
      .bind(5, r.campaign.notes)
      .bind(6, r.campaign.file_text)
      .bind(7, r.campaign.created_utc)
      .bind(8, r.campaign.uuid)
      .run();
  auto run = prepare(
      "INSERT INTO runs (id, test_index, profile, profile_spec, state, reason, started_utc, "
      "ended_utc, config_text, model_text, software_version, profile_text, uuid, settings_text) "
      "VALUES (?1,?2,?3,?4,?5,?6,?7,NULLIF(?8, ''),?9,?10,?11,?12,?13,?14)",
      "importing a run");
  // The run keeps its id unless this record already has one of that id.
  if (r.run.id > 0 && !hasRunId(r.run.id)) run.bind(1, r.run.id);
  run.bind(2, r.run.test_index)
      .bind(3, r.run.profile)
      .bind(4, r.run.profile_spec)
      .bind(5, r.run.recorded_state)
      .bind(6, r.run.reason)
      .bind(7, r.run.started_utc)
      .bind(8, r.run.ended_utc)
      .bind(9, r.config_text)
      .bind(10, r.model_text)
      .bind(11, r.software_version)
      .bind(12, r.profile_text)
      .bind(13, r.run.uuid)
      .bind(14, r.settings_text)
      .run();
  const std::int64_t id = sqlite3_last_insert_rowid(db_);
  for (const auto& x : r.samples) sample(id, x);
  for (const auto& [label, values] : r.companions) {
    for (const auto& [t, v] : values) estimate(id, t, label, v);
  }
  for (const auto& x : r.readings)
    reading(id, x.t_s, x.device.c_str(), x.quantity.c_str(), x.value);
  for (const auto& e : r.events) event(id, e.t_s, e.kind, e.message);
  auto metric = prepare("INSERT INTO metric_values VALUES (?1,?2,?3,?4,?5)", "importing metrics");
  for (const auto& m : r.metrics) {
    for (const auto& [name, value] : m.values)
      metric.bind(1, id).bind(2, m.scope).bind(3, m.series).bind(4, name).bind(5, value).run();
  }
  if (r.limits_recorded) limits(id, r.limits);
  counts(id, r.counts);
  commit();
  return id;
}

bool Recorder::hasRunId(std::int64_t id) {
  auto q = prepare("SELECT 1 FROM runs WHERE id = ?1", "looking up a run");
  q.bind(1, id);
  return q.step();
}

std::vector<RunSummary> Recorder::runs() {
  commit();
  std::vector<RunSummary> out;
  auto q = prepare(
      "SELECT id, test_index, profile, state, reason, (SELECT COUNT(*) FROM samples WHERE "
      "run_id = runs.id) FROM runs ORDER BY id",
      "listing the runs");
  while (q.step()) {
    RunSummary r;
    r.id = q.integer(0);
    r.test_index = static_cast<int>(q.integer(1));
    r.profile = q.text(2);
    r.state = r.recorded_state = q.text(3);
    r.reason = q.text(4);
    r.samples = q.integer(5);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace tvac::record
