#include "record/statement.h"

#include <cmath>
#include <limits>

#include "common/input_error.h"

namespace tvac::record {

Statement::Statement(sqlite3* db, const std::string& sql, const std::string& path, std::string what)
    : path_(path), what_(std::move(what)) {
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr) != SQLITE_OK) {
    const std::string why = sqlite3_errmsg(db);
    sqlite3_finalize(s_);
    s_ = nullptr;
    throw InputError(path_, 0, "", what_ + ": " + why);
  }
}

Statement::~Statement() { sqlite3_finalize(s_); }

Statement::Statement(Statement&& other) noexcept
    : s_(other.s_), path_(std::move(other.path_)), what_(std::move(other.what_)) {
  other.s_ = nullptr;
}

void Statement::fail() const {
  throw InputError(path_, 0, "", what_ + ": " + sqlite3_errmsg(sqlite3_db_handle(s_)));
}

Statement& Statement::bind(int index, double value) {
  if (std::isnan(value)) return bindNull(index);
  sqlite3_bind_double(s_, index, value);
  return *this;
}

Statement& Statement::bind(int index, std::int64_t value) {
  sqlite3_bind_int64(s_, index, value);
  return *this;
}

Statement& Statement::bind(int index, const std::string& value) {
  sqlite3_bind_text(s_, index, value.c_str(), static_cast<int>(value.size()), SQLITE_TRANSIENT);
  return *this;
}

Statement& Statement::bind(int index, std::optional<double> value) {
  return value ? bind(index, *value) : bindNull(index);
}

Statement& Statement::bindNull(int index) {
  sqlite3_bind_null(s_, index);
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail();
}

void Statement::run() {
  const int rc = sqlite3_step(s_);
  sqlite3_reset(s_);
  if (rc != SQLITE_DONE && rc != SQLITE_ROW) fail();
}

void Statement::reset() { sqlite3_reset(s_); }

double Statement::real(int col) const {
  return isNull(col) ? std::numeric_limits<double>::quiet_NaN() : sqlite3_column_double(s_, col);
}

std::string Statement::text(int col) const {
  const auto* t = sqlite3_column_text(s_, col);
  return t ? reinterpret_cast<const char*>(t) : "";
}

}  // namespace tvac::record
