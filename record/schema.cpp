#include "record/schema.h"

#include <sqlite3.h>

#include "common/input_error.h"
#include "record/sample_columns.h"

namespace tvac::record {
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS schema_info (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS campaign (
  id INTEGER PRIMARY KEY CHECK (id = 1),
  name TEXT NOT NULL, operator TEXT, payload_serial TEXT, chamber TEXT, notes TEXT,
  file_text TEXT NOT NULL, created_utc TEXT NOT NULL, uuid TEXT);
CREATE TABLE IF NOT EXISTS runs (
  id INTEGER PRIMARY KEY,
  test_index INTEGER NOT NULL, profile TEXT NOT NULL, profile_spec TEXT NOT NULL,
  state TEXT NOT NULL, reason TEXT NOT NULL DEFAULT '',
  started_utc TEXT NOT NULL, ended_utc TEXT,
  config_text TEXT NOT NULL, model_text TEXT NOT NULL, software_version TEXT NOT NULL,
  profile_text TEXT, uuid TEXT, settings_text TEXT);
@SAMPLES@
CREATE INDEX IF NOT EXISTS samples_by_run ON samples(run_id, t_s);
CREATE TABLE IF NOT EXISTS readings (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  t_s REAL NOT NULL, device TEXT NOT NULL, quantity TEXT NOT NULL, value REAL);
CREATE TABLE IF NOT EXISTS events (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  t_s REAL NOT NULL, kind TEXT NOT NULL, message TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS metric_values (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  scope TEXT NOT NULL, series TEXT NOT NULL, metric TEXT NOT NULL, value REAL);
CREATE TABLE IF NOT EXISTS estimates (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  t_s REAL NOT NULL, estimator TEXT NOT NULL, estimate_c REAL);
CREATE INDEX IF NOT EXISTS estimates_by_run ON estimates(run_id, estimator, t_s);
CREATE TABLE IF NOT EXISTS limits (
  run_id INTEGER NOT NULL REFERENCES runs(id), position INTEGER NOT NULL,
  description TEXT NOT NULL, metric TEXT NOT NULL, scope TEXT NOT NULL, segment TEXT,
  min REAL, max REAL, value REAL, passed INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS run_counts (
  run_id INTEGER NOT NULL REFERENCES runs(id), name TEXT NOT NULL, value REAL);
)sql";

void exec(sqlite3* db, const std::string& path, const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "error";
    sqlite3_free(err);
    throw InputError(path, 0, "", "database: " + msg);
  }
}

}  // namespace

const std::string& schemaSql() {
  // The samples table from the column table (record/sample_columns.cpp).
  static const std::string kSql = [] {
    std::string samples =
        "CREATE TABLE IF NOT EXISTS samples (\n  run_id INTEGER NOT NULL REFERENCES runs(id)";
    for (const auto& c : sampleColumns()) {
      samples += ",\n  " + std::string(c.name) + (c.integer ? " INTEGER" : " REAL") +
                 (c.required ? " NOT NULL" : "");
    }
    samples += ");";
    std::string sql = kSchema;
    sql.replace(sql.find("@SAMPLES@"), 9, samples);
    return sql;
  }();
  return kSql;
}

const char* uuidSql() {
  // Version 4 (random), as RFC 9562 lays it out: 8-4-4-4-12 hex digits, the version nibble 4,
  // the variant bits 10.
  return "(lower(hex(randomblob(4))) || '-' || lower(hex(randomblob(2))) || '-4' || "
         "substr(lower(hex(randomblob(2))), 2) || '-' || substr('89ab', 1 + abs(random() % 4), "
         "1) || substr(lower(hex(randomblob(2))), 2) || '-' || lower(hex(randomblob(6))))";
}

Kind inspect(sqlite3* db) {
  Kind k;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db,
                         "SELECT group_concat(name, ', '), SUM(name = 'schema_info'), "
                         "SUM(name = 'runs') FROM sqlite_schema WHERE type = 'table' AND name NOT "
                         "LIKE 'sqlite_%'",
                         -1, &s, nullptr) != SQLITE_OK) {
    return k;  // not a database SQLite can read: the caller's next statement says so
  }
  if (sqlite3_step(s) == SQLITE_ROW) {
    if (const auto* t = sqlite3_column_text(s, 0)) k.tables = reinterpret_cast<const char*>(t);
    k.empty = k.tables.empty();
    k.ours = sqlite3_column_int(s, 1) > 0 || sqlite3_column_int(s, 2) > 0;
    const bool has_info = sqlite3_column_int(s, 1) > 0;
    sqlite3_finalize(s);
    k.version = 1;
    if (has_info && sqlite3_prepare_v2(db, "SELECT MAX(version) FROM schema_info", -1, &s,
                                       nullptr) == SQLITE_OK) {
      if (sqlite3_step(s) == SQLITE_ROW && sqlite3_column_type(s, 0) != SQLITE_NULL)
        k.version = sqlite3_column_int(s, 0);
      sqlite3_finalize(s);
    }
    return k;
  }
  sqlite3_finalize(s);
  return k;
}

void migrate(sqlite3* db, const std::string& path, int from) {
  if (from >= kRecordSchema) return;
  exec(db, path, "BEGIN;");
  try {
    // 1 -> 2: the profile's text with each run.
    if (from < 2) exec(db, path, "ALTER TABLE runs ADD COLUMN profile_text TEXT;");
    // 2 -> 3: one row per metric by name (a new metric is a row, not a column); limits are
    // recorded from now on (older runs keep none: readers judge them again).
    if (from < 3) {
      exec(db, path, schemaSql());
      bool wide = false;
      sqlite3_stmt* s = nullptr;
      if (sqlite3_prepare_v2(db,
                             "SELECT 1 FROM sqlite_schema WHERE type = 'table' AND name = "
                             "'metrics'",
                             -1, &s, nullptr) == SQLITE_OK) {
        wide = sqlite3_step(s) == SQLITE_ROW;
        sqlite3_finalize(s);
      }
      if (wide) {
        std::string copy;
        for (const char* m :
             {"count", "max_c", "mean_c", "min_c", "rmse_c", "r2", "slope", "intercept_c"}) {
          copy += std::string("INSERT INTO metric_values SELECT run_id, scope, series, '") + m +
                  "', " + m + " FROM metrics;";
        }
        exec(db, path, copy + "DROP TABLE metrics;");
      }
    }
    // 3 -> 4: the companions' estimates (a new table: nothing to copy).
    if (from < 4) exec(db, path, schemaSql());
    // 4 -> 5: a UUID for the campaign and each run, so a lab database can hold runs of many
    // benches (docs/lab.md); older runs get theirs now.
    if (from < 5) {
      exec(db, path,
           std::string("ALTER TABLE campaign ADD COLUMN uuid TEXT; ALTER TABLE runs ADD COLUMN "
                       "uuid TEXT; UPDATE campaign SET uuid = ") +
               uuidSql() + "; UPDATE runs SET uuid = " + uuidSql() + ";");
    }
    // 5 -> 6: what each run counted as it closed (a new table: older runs have none).
    if (from < 6) exec(db, path, schemaSql());
    // 6 -> 7: what each run ran with, resolved (older runs have none: readers fall back on the
    // recorded campaign text).
    if (from < 7) exec(db, path, "ALTER TABLE runs ADD COLUMN settings_text TEXT;");
    // 7 -> 8 and on: the samples' columns newer than the record (older samples hold NULL), each
    // unless the table has it already (a samples table made from a newer column list).
    auto has = [&](std::string_view column) {
      sqlite3_stmt* s = nullptr;
      bool found = false;
      if (sqlite3_prepare_v2(db, "SELECT 1 FROM pragma_table_info('samples') WHERE name = ?", -1,
                             &s, nullptr) == SQLITE_OK) {
        sqlite3_bind_text(s, 1, column.data(), static_cast<int>(column.size()), SQLITE_STATIC);
        found = sqlite3_step(s) == SQLITE_ROW;
      }
      sqlite3_finalize(s);
      return found;
    };
    for (const auto& c : sampleColumns()) {
      if (c.since_schema > from && c.since_schema > 1 && !has(c.name)) {
        exec(db, path,
             "ALTER TABLE samples ADD COLUMN " + std::string(c.name) +
                 (c.integer ? " INTEGER;" : " REAL;"));
      }
    }
    exec(db, path,
         "DELETE FROM schema_info; INSERT INTO schema_info VALUES (" +
             std::to_string(kRecordSchema) + "); COMMIT;");
  } catch (...) {
    sqlite3_exec(db, "ROLLBACK;", nullptr, nullptr, nullptr);
    throw;
  }
}

}  // namespace tvac::record
