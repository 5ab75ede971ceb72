#pragma once
/// One prepared SQLite statement, finalized when it goes: the writer's and the reader's one way
/// to bind, step and read. A failure is an InputError naming the database and what was being
/// done ("writing a sample: disk I/O error").

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <string>

namespace tvac::record {

class Statement {
 public:
  /// Prepares `sql` on `db`; `path` and `what` name the failures.
  Statement(sqlite3* db, const std::string& sql, const std::string& path, std::string what);
  ~Statement();
  Statement(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement& operator=(Statement&&) = delete;

  /// Parameters count from 1. NaN and an empty optional are NULL.
  Statement& bind(int index, double value);
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, const std::string& value);
  Statement& bind(int index, std::optional<double> value);
  Statement& bindNull(int index);

  /// The next row: true while there is one; throws on an error.
  bool step();
  /// Steps a statement that returns no row, then resets it for the next binding.
  void run();
  void reset();

  bool isNull(int col) const { return sqlite3_column_type(s_, col) == SQLITE_NULL; }
  /// NULL is NaN.
  double real(int col) const;
  std::int64_t integer(int col) const { return sqlite3_column_int64(s_, col); }
  std::string text(int col) const;

 private:
  [[noreturn]] void fail() const;
  sqlite3_stmt* s_ = nullptr;
  std::string path_, what_;
};

}  // namespace tvac::record
