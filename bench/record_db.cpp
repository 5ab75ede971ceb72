#include "bench/record_db.h"

#include <sqlite3.h>

#include <filesystem>
#include <limits>

#include "bench/record_lock.h"
#include "common/input_error.h"

namespace tvac::bench {

RecordDb::RecordDb(const std::string& path) : path_(path) {
  if (!std::filesystem::exists(path)) {
    throw InputError(path, 0, "", "no such campaign database (tvac-bench run writes one)");
  }
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "cannot open";
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(path, 0, "", "cannot open the campaign database: " + why);
  }
  sqlite3_busy_timeout(db_, 5000);
  // A file that is not a campaign record fails here, with a message saying so. (A constructor
  // that throws runs no destructor: the connection is closed here.)
  try {
    auto tables = query(
        "SELECT SUM(name = 'schema_info'), SUM(name = 'runs') FROM sqlite_schema WHERE type = "
        "'table'");
    tables.step();
    if (tables.integer(1) == 0) {
      throw InputError(path, 0, "", "not a tvac-bench campaign record (it has no runs table)");
    }
    if (tables.integer(0) > 0) {
      auto v = query("SELECT MAX(version) FROM schema_info");
      if (v.step() && !v.isNull(0)) schema_ = static_cast<int>(v.integer(0));
    }
    if (schema_ > kRecordSchema) {
      throw InputError(path, 0, "",
                       "was written by a newer tvac-bench (record schema " +
                           std::to_string(schema_) + "); this version reads schema " +
                           std::to_string(kRecordSchema) + " and older");
    }
    query("SELECT COUNT(*) FROM runs");
    writer_alive_ = RecordLock::writerAlive(path);
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

RecordDb::~RecordDb() { sqlite3_close(db_); }

std::string RecordDb::runState(const std::string& recorded) const {
  if (recorded == "running" && !writer_alive_) return "interrupted (not closed)";
  return recorded;
}

RecordDb::Query RecordDb::query(const std::string& sql) {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr) != SQLITE_OK) {
    throw InputError(path_, 0, "",
                     std::string("not a tvac-bench campaign record (") + sqlite3_errmsg(db_) + ")");
  }
  return Query(s);
}

bool RecordDb::hasColumn(const std::string& table, const std::string& column) {
  auto q = query("SELECT 1 FROM pragma_table_info('" + table + "') WHERE name = '" + column + "'");
  return q.step();
}

RecordDb::Query::~Query() { sqlite3_finalize(s_); }

RecordDb::Query& RecordDb::Query::bind(int index, std::int64_t value) {
  sqlite3_bind_int64(s_, index, value);
  return *this;
}

bool RecordDb::Query::step() {
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  sqlite3* db = sqlite3_db_handle(s_);
  throw InputError(sqlite3_db_filename(db, "main"), 0, "",
                   std::string("reading the record failed: ") + sqlite3_errmsg(db));
}

bool RecordDb::Query::isNull(int col) const { return sqlite3_column_type(s_, col) == SQLITE_NULL; }

double RecordDb::Query::real(int col) const {
  return isNull(col) ? std::numeric_limits<double>::quiet_NaN() : sqlite3_column_double(s_, col);
}

std::int64_t RecordDb::Query::integer(int col) const { return sqlite3_column_int64(s_, col); }

std::string RecordDb::Query::text(int col) const {
  const auto* p = sqlite3_column_text(s_, col);
  return p ? reinterpret_cast<const char*>(p) : "";
}

}  // namespace tvac::bench
