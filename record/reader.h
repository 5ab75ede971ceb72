#pragma once
/// The run record's reader (docs/record.md): a campaign record opened read-only and given back as
/// types (record/types.h). Opening checks that the file is a record this version reads (schema
/// kRecordSchema or older); every failure is an InputError naming the database.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "record/types.h"

struct sqlite3;

namespace tvac::record {

class Statement;

/// True if `path` is an SQLite database (by its first 16 bytes), so a command can tell a record
/// from a log. A missing file, a folder or a FIFO is an InputError (a FIFO is never opened).
bool isSqliteFile(const std::string& path);

/// What RecordReader::run() reads besides the run's own row: the samples of a long run are
/// millions of rows, so a caller asks for what it uses.
struct RunParts {
  bool samples = true, readings = true, events = true, metrics = true, limits = true;
};

/// Where a copy of the record elsewhere left off (the lab's sync): from the `offset`-th row of a
/// run on, or, with after_rowid > 0, from the row after that one (no rows skipped over).
struct RowsFrom {
  std::int64_t offset = 0;
  std::int64_t after_rowid = 0;
};

/// A campaign record, read-only. One thread at a time may use a reader (its connection has no
/// mutex of its own); a thread that needs the record opens its own.
class RecordReader {
 public:
  explicit RecordReader(const std::string& path);
  ~RecordReader();
  RecordReader(const RecordReader&) = delete;
  RecordReader& operator=(const RecordReader&) = delete;

  const std::string& path() const { return path_; }
  /// The record's schema version (1 before reports, 2 before metrics by name and limits).
  int schema() const { return schema_; }
  /// True while a bench holds the record's lock (it is being written).
  bool writerAlive() const { return writer_alive_; }

  CampaignInfo campaign() const;
  /// `counts` false: without the samples' count and time span (which read every sample).
  std::vector<RunSummary> runs(bool counts = true) const;
  /// The latest run of each test index, in test order.
  std::vector<std::int64_t> latestRunPerTest() const;
  bool hasRun(std::int64_t id) const;

  using Parts = RunParts;
  static Parts header() { return Parts{false, false, false, false, false}; }

  /// One run; InputError naming the run if it is not there.
  RunRecord run(std::int64_t id, Parts parts = Parts{}) const;
  using RowsFrom = record::RowsFrom;
  /// The run's samples in record order, one at a time (memory stays flat), from `from` on.
  /// Returns the last visited row's rowid (from.after_rowid if none).
  std::int64_t forEachSample(std::int64_t id, const std::function<void(const Sample&)>& visit,
                             RowsFrom from = {}) const;
  /// A companion's estimate as one row of the record.
  struct EstimateRow {
    double t_s = 0.0;
    std::string estimator;
    double estimate_c = 0.0;
  };
  /// The run's readings, events and companion estimates in record order from `from` on; each
  /// returns the last visited row's rowid.
  std::int64_t forEachReading(std::int64_t id, RowsFrom from,
                              const std::function<void(const Reading&)>& visit) const;
  std::int64_t forEachEvent(std::int64_t id, RowsFrom from,
                            const std::function<void(const Event&)>& visit) const;
  std::int64_t forEachEstimate(std::int64_t id, RowsFrom from,
                               const std::function<void(const EstimateRow&)>& visit) const;
  /// The companion estimators' estimates of a run, by label, in sample order (empty before
  /// schema 4 or without companions).
  std::map<std::string, std::vector<std::pair<double, double>>> companionEstimates(
      std::int64_t run_id) const;

 private:
  Statement query(const std::string& sql) const;
  RunSummary summary(Statement& q) const;

  std::string path_;
  sqlite3* db_ = nullptr;
  int schema_ = 1;
  bool writer_alive_ = false;
};

}  // namespace tvac::record
