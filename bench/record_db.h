#pragma once
/// Read-only access to a campaign record (docs/record.md) for the tools that read it back:
/// export, replay, reports. Opening checks that the file is a campaign record; every failure is an
/// InputError naming the database.

#include <cstdint>
#include <string>

struct sqlite3;
struct sqlite3_stmt;

namespace tvac::bench {

class RecordDb {
 public:
  explicit RecordDb(const std::string& path);
  ~RecordDb();
  RecordDb(const RecordDb&) = delete;
  RecordDb& operator=(const RecordDb&) = delete;

  /// One prepared statement, finalized when it goes out of scope.
  class Query {
   public:
    Query(Query&& other) noexcept : s_(other.s_) { other.s_ = nullptr; }
    Query(const Query&) = delete;
    Query& operator=(const Query&) = delete;
    ~Query();
    Query& bind(int index, std::int64_t value);  ///< 1-based, as SQLite's ?1
    bool step();                                 ///< true while there is a row
    bool isNull(int col) const;
    double real(int col) const;  ///< NaN for NULL
    std::int64_t integer(int col) const;
    std::string text(int col) const;  ///< "" for NULL
    sqlite3_stmt* handle() { return s_; }

   private:
    friend class RecordDb;
    explicit Query(sqlite3_stmt* s) : s_(s) {}
    sqlite3_stmt* s_;
  };

  Query query(const std::string& sql);
  bool hasColumn(const std::string& table, const std::string& column);
  const std::string& path() const { return path_; }
  /// The record's schema version (1 before reports; this version writes kRecordSchema).
  int schema() const { return schema_; }
  /// A run's state as readers must show it: a run recorded as 'running' whose bench is gone
  /// (nobody holds the record's lock) is "interrupted (not closed)".
  std::string runState(const std::string& recorded) const;

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
  int schema_ = 1;
  bool writer_alive_ = false;
};

}  // namespace tvac::bench
