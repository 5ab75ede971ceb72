#pragma once
/// The record's schema (docs/record.md) and its migrations. Schema 1: before reports (no
/// runs.profile_text); 2: profile texts; 3: metrics one row per metric by name, and the
/// acceptance limits as judged when the run closed; 4: the companion estimators' estimates, one
/// row per sample and estimator; 5: a UUID for the campaign and for each run; 6: what each run
/// counted as it closed (run_counts); 7: what each run ran with, resolved (runs.settings_text);
/// 8: the primary estimate's standard deviation per sample (samples.estimate_sd_c).

struct sqlite3;

#include <string>

namespace tvac::record {

inline constexpr int kRecordSchema = 8;

/// The tables this version writes (CREATE ... IF NOT EXISTS).
const std::string& schemaSql();

/// An SQL expression that gives a new random (version 4) UUID as text.
const char* uuidSql();

/// What a database holds: nothing yet, one of our records (its version), or something else.
struct Kind {
  bool empty = true;   ///< no tables at all: a new file
  bool ours = false;   ///< a tvac-bench record
  int version = 0;     ///< its schema (1 if it predates schema_info)
  std::string tables;  ///< the tables of something else, for the message
};
Kind inspect(sqlite3* db);

/// Brings a record of an older schema up to kRecordSchema, in one transaction. Throws
/// InputError naming `path` if SQLite refuses.
void migrate(sqlite3* db, const std::string& path, int from_version);

}  // namespace tvac::record
