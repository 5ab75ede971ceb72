#include "record/reader.h"

#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "common/input_error.h"
#include "common/text_file.h"
#include "record/lock.h"
#include "record/sample_columns.h"
#include "record/schema.h"
#include "record/statement.h"

namespace tvac::record {

bool isSqliteFile(const std::string& path) {
  checkInputFile(path, std::numeric_limits<std::uintmax_t>::max());
  std::ifstream in(path, std::ios::binary);
  char head[16] = {};
  in.read(head, sizeof head);
  return in.gcount() == 16 && std::string(head, 15) == "SQLite format 3";
}

RecordReader::RecordReader(const std::string& path) : path_(path) {
  if (!std::filesystem::exists(path)) {
    throw InputError(path, 0, "", "no such campaign database (tvac-bench run writes one)");
  }
  checkInputFile(path, std::numeric_limits<std::uintmax_t>::max());  // not a FIFO, device
  // One thread at a time uses a reader (each of ours makes its own): without the connection's
  // mutex, which SQLite would take on every column of every row (a tenth of a long report).
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr) !=
      SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "cannot open";
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(path, 0, "", "cannot open the campaign database: " + why);
  }
  sqlite3_busy_timeout(db_, 5000);
  // A file that is not a campaign record fails here, with a message saying so. (A constructor
  // that throws runs no destructor: the connection is closed here.)
  try {
    const auto kind = inspect(db_);
    if (!kind.ours) {
      throw InputError(path, 0, "",
                       "not a tvac-bench campaign record" +
                           (kind.tables.empty() ? std::string(" (it has no tables)")
                                                : " (its tables: " + kind.tables + ")"));
    }
    schema_ = kind.version;
    if (schema_ > kRecordSchema) {
      throw InputError(path, 0, "",
                       "was written by a newer tvac-bench (record schema " +
                           std::to_string(schema_) + "); this version reads schema " +
                           std::to_string(kRecordSchema) + " and older");
    }
    query("SELECT COUNT(*) FROM runs").step();
    writer_alive_ = RecordLock::writerAlive(path);
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

RecordReader::~RecordReader() { sqlite3_close(db_); }

Statement RecordReader::query(const std::string& sql) const {
  return Statement(db_, sql, path_, "reading the record (is it a tvac-bench campaign record?)");
}

CampaignInfo RecordReader::campaign() const {
  CampaignInfo c;
  auto q =
      query(std::string(
                "SELECT name, operator, payload_serial, chamber, notes, file_text, created_utc, ") +
            (schema_ >= 5 ? "uuid" : "NULL") + " FROM campaign WHERE id = 1");
  if (q.step()) {
    c.name = q.text(0);
    c.operator_name = q.text(1);
    c.payload_serial = q.text(2);
    c.chamber = q.text(3);
    c.notes = q.text(4);
    c.file_text = q.text(5);
    c.created_utc = q.text(6);
    c.uuid = q.text(7);
  }
  return c;
}

RunSummary RecordReader::summary(Statement& q) const {
  RunSummary r;
  r.id = q.integer(0);
  r.test_index = static_cast<int>(q.integer(1));
  r.profile = q.text(2);
  r.profile_spec = q.text(3);
  r.recorded_state = q.text(4);
  r.state = r.recorded_state == "running" && !writer_alive_ ? "interrupted (not closed)"
                                                            : r.recorded_state;
  r.reason = q.text(5);
  r.started_utc = q.text(6);
  r.ended_utc = q.text(7);
  r.samples = q.integer(8);
  r.first_t_s = r.samples ? q.real(9) : 0.0;
  r.last_t_s = r.samples ? q.real(10) : 0.0;
  r.uuid = q.text(11);
  return r;
}

namespace {
// A run's rows from `from` on, in rowid order. A table with an index on run_id (samples,
// estimates) is read along its rowids between the run's first and last, found in the index
// ('+run_id' keeps SQLite off the index for the rows themselves: through it, SQLite would visit
// every row of the run and then sort them by rowid, twice the cost of reading them). A table
// without one is scanned in rowid order, from `after_rowid` on.
std::string rowsOfRun(const char* table, bool indexed, const RowsFrom& from) {
  const std::string t = table;
  std::string where = " WHERE +run_id = ?1 AND rowid > ?3";
  if (indexed) {
    where += " AND rowid BETWEEN (SELECT MIN(rowid) FROM " + t +
             " WHERE run_id = ?1) AND (SELECT MAX(rowid) FROM " + t + " WHERE run_id = ?1)";
  } else if (from.after_rowid <= 0) {
    where = " WHERE run_id = ?1 AND rowid > ?3";
  }
  return " FROM " + t + where + " ORDER BY rowid LIMIT -1 OFFSET ?2";
}

std::string summarySql(int schema, bool counts = true) {
  return std::string(
             "SELECT id, test_index, profile, profile_spec, state, reason, started_utc, "
             "ended_utc, ") +
         (counts ? "(SELECT COUNT(*) FROM samples WHERE run_id = runs.id), "
                   "(SELECT MIN(t_s) FROM samples WHERE run_id = runs.id), "
                   "(SELECT MAX(t_s) FROM samples WHERE run_id = runs.id), "
                 : "0, 0, 0, ") +
         (schema >= 5 ? "uuid" : "NULL") + " FROM runs";
}
}  // namespace

std::vector<RunSummary> RecordReader::runs(bool counts) const {
  std::vector<RunSummary> out;
  auto q = query(summarySql(schema_, counts) + " ORDER BY id");
  while (q.step()) out.push_back(summary(q));
  return out;
}

std::vector<std::int64_t> RecordReader::latestRunPerTest() const {
  std::vector<std::int64_t> out;
  auto q = query("SELECT MAX(id) FROM runs GROUP BY test_index ORDER BY test_index");
  while (q.step()) out.push_back(q.integer(0));
  return out;
}

bool RecordReader::hasRun(std::int64_t id) const {
  return query("SELECT 1 FROM runs WHERE id = ?1").bind(1, id).step();
}

std::map<std::string, std::vector<std::pair<double, double>>> RecordReader::companionEstimates(
    std::int64_t run_id) const {
  std::map<std::string, std::vector<std::pair<double, double>>> out;
  if (schema_ < 4) return out;
  forEachEstimate(run_id, {}, [&](const EstimateRow& e) {
    out[e.estimator].emplace_back(e.t_s, e.estimate_c);
  });
  return out;
}

std::int64_t RecordReader::forEachSample(std::int64_t id,
                                         const std::function<void(const Sample&)>& visit,
                                         RowsFrom from) const {
  // The columns of the column table this record has (NULL for those newer than it), then rowid.
  auto q =
      query("SELECT " + sampleColumnList(schema_) + ", rowid" + rowsOfRun("samples", true, from));
  q.bind(1, id).bind(2, from.offset).bind(3, from.after_rowid);
  const auto& columns = sampleColumns();
  const int rowid = static_cast<int>(columns.size());
  std::int64_t last = from.after_rowid;
  Sample x;
  while (q.step()) {
    for (int c = 0; c < rowid; ++c) columns[static_cast<std::size_t>(c)].set(x, q.real(c));
    last = q.integer(rowid);
    visit(x);
  }
  return last;
}

std::int64_t RecordReader::forEachReading(std::int64_t id, RowsFrom from,
                                          const std::function<void(const Reading&)>& visit) const {
  auto q = query(std::string("SELECT t_s, device, quantity, value, rowid") +
                 rowsOfRun("readings", false, from));
  q.bind(1, id).bind(2, from.offset).bind(3, from.after_rowid);
  std::int64_t last = from.after_rowid;
  while (q.step()) {
    last = q.integer(4);
    visit({q.real(0), q.text(1), q.text(2), q.real(3)});
  }
  return last;
}

std::int64_t RecordReader::forEachEvent(std::int64_t id, RowsFrom from,
                                        const std::function<void(const Event&)>& visit) const {
  auto q =
      query(std::string("SELECT t_s, kind, message, rowid") + rowsOfRun("events", false, from));
  q.bind(1, id).bind(2, from.offset).bind(3, from.after_rowid);
  std::int64_t last = from.after_rowid;
  while (q.step()) {
    last = q.integer(3);
    visit({q.real(0), q.text(1), q.text(2)});
  }
  return last;
}

std::int64_t RecordReader::forEachEstimate(
    std::int64_t id, RowsFrom from, const std::function<void(const EstimateRow&)>& visit) const {
  if (schema_ < 4) return from.after_rowid;
  auto q = query(std::string("SELECT t_s, estimator, estimate_c, rowid") +
                 rowsOfRun("estimates", true, from));
  q.bind(1, id).bind(2, from.offset).bind(3, from.after_rowid);
  std::int64_t last = from.after_rowid;
  while (q.step()) {
    last = q.integer(3);
    visit({q.real(0), q.text(1), q.real(2)});
  }
  return last;
}

RunRecord RecordReader::run(std::int64_t id, Parts parts) const {
  RunRecord r;
  {
    auto q = query(summarySql(schema_) + " WHERE id = ?1");
    if (!q.bind(1, id).step()) {
      throw InputError(path_, 0, "run",
                       "no run " + std::to_string(id) + " in this record (tvac-bench replay " +
                           path_ + " lists them)");
    }
    r.run = summary(q);
  }
  r.campaign = campaign();
  {
    auto q = query(std::string("SELECT config_text, model_text, software_version, ") +
                   (schema_ >= 2 ? "profile_text" : "NULL") + ", " +
                   (schema_ >= 7 ? "settings_text" : "NULL") + " FROM runs WHERE id = ?1");
    q.bind(1, id).step();
    r.config_text = q.text(0);
    r.model_text = q.text(1);
    r.software_version = q.text(2);
    r.profile_text = q.text(3);
    r.settings_text = q.text(4);
  }
  if (parts.samples) forEachSample(id, [&](const Sample& s) { r.samples.push_back(s); });
  if (parts.samples) r.companions = companionEstimates(id);
  if (parts.readings) forEachReading(id, {}, [&](const Reading& x) { r.readings.push_back(x); });
  if (parts.events) forEachEvent(id, {}, [&](const Event& e) { r.events.push_back(e); });
  if (parts.metrics) {
    auto find = [&](const std::string& scope, const std::string& series) -> MetricsRecord& {
      for (auto& m : r.metrics) {
        if (m.scope == scope && m.series == series) return m;
      }
      r.metrics.push_back({scope, series, {}});
      return r.metrics.back();
    };
    if (schema_ >= 3) {
      auto q = query(
          "SELECT scope, series, metric, value FROM metric_values WHERE run_id = ?1 "
          "ORDER BY rowid");
      q.bind(1, id);
      while (q.step()) find(q.text(0), q.text(1)).values[q.text(2)] = q.real(3);
    } else {
      // Before schema 3 the metrics were columns.
      auto q = query(
          "SELECT scope, series, count, max_c, mean_c, min_c, rmse_c, r2, slope, intercept_c "
          "FROM metrics WHERE run_id = ?1 ORDER BY rowid");
      q.bind(1, id);
      const char* names[] = {"count",  "max_c", "mean_c", "min_c",
                             "rmse_c", "r2",    "slope",  "intercept_c"};
      while (q.step()) {
        auto& m = find(q.text(0), q.text(1));
        for (int i = 0; i < 8; ++i) m.values[names[i]] = q.real(2 + i);
      }
    }
  }
  if (parts.limits && schema_ >= 3) {
    r.limits_recorded = true;
    auto q = query(
        "SELECT description, metric, scope, segment, min, max, value, passed FROM limits WHERE "
        "run_id = ?1 ORDER BY position");
    q.bind(1, id);
    while (q.step()) {
      LimitRecord l;
      l.description = q.text(0);
      l.metric = q.text(1);
      l.scope = q.text(2);
      l.segment = q.text(3);
      if (!q.isNull(4)) l.min = q.real(4);
      if (!q.isNull(5)) l.max = q.real(5);
      l.value = q.real(6);
      l.passed = q.integer(7) != 0;
      r.limits.push_back(l);
    }
    // A run that did not close has no limits judged: it is not "recorded, none set".
    if (r.run.recorded_state == "running" || r.run.recorded_state == "interrupted")
      r.limits_recorded = false;
  }
  if (parts.metrics && schema_ >= 6) {
    auto q = query("SELECT name, value FROM run_counts WHERE run_id = ?1 ORDER BY rowid");
    q.bind(1, id);
    while (q.step()) r.counts[q.text(0)] = q.real(1);
  }
  return r;
}

}  // namespace tvac::record
