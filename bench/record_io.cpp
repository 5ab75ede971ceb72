#include "bench/record_io.h"

#include <sqlite3.h>

#include <cmath>
#include <cstdio>

#include "common/input_error.h"

namespace tvac::bench {
namespace {

class Db {
 public:
  explicit Db(const std::string& path) : path_(path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      const std::string why = db_ ? sqlite3_errmsg(db_) : "cannot open";
      sqlite3_close(db_);
      db_ = nullptr;
      throw InputError(path, 0, "", "cannot open the campaign database: " + why);
    }
    sqlite3_busy_timeout(db_, 5000);
    // A file that is not a campaign record fails here, with a message saying so.
    sqlite3_stmt* s = prepare("SELECT COUNT(*) FROM runs");
    sqlite3_finalize(s);
  }
  ~Db() { sqlite3_close(db_); }
  sqlite3_stmt* prepare(const std::string& sql) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr) != SQLITE_OK) {
      throw InputError(
          path_, 0, "",
          std::string("not a tvac-bench campaign record (") + sqlite3_errmsg(db_) + ")");
    }
    return s;
  }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

const char* kColumns[] = {"t_s",          "segment",        "payload_seq",
                          "payload_t_ms", "t0_c",           "t1_c",
                          "t2_c",         "t3_c",           "heater_w",
                          "status",       "reference_c",    "reference_t_s",
                          "pressure_kpa", "pressure_t_s",   "air_c",
                          "air_t_s",      "air_setpoint_c", "pressure_setpoint_kpa",
                          "estimate_c"};

std::string text(sqlite3_stmt* s, int col) {
  const auto* p = sqlite3_column_text(s, col);
  return p ? reinterpret_cast<const char*>(p) : "";
}

}  // namespace

std::vector<long> recordedRuns(const std::string& db_path) {
  Db db(db_path);
  std::vector<long> out;
  auto* s = db.prepare("SELECT id FROM runs ORDER BY id");
  while (sqlite3_step(s) == SQLITE_ROW) out.push_back(sqlite3_column_int64(s, 0));
  sqlite3_finalize(s);
  return out;
}

std::size_t exportRunCsv(const std::string& db_path, long run_id, const std::string& out_path) {
  Db db(db_path);
  auto* info = db.prepare(
      "SELECT profile, state, reason, started_utc, software_version FROM runs WHERE id = " +
      std::to_string(run_id));
  if (sqlite3_step(info) != SQLITE_ROW) {
    sqlite3_finalize(info);
    throw InputError(db_path, 0, "run", "no run " + std::to_string(run_id) + " in this record");
  }
  std::FILE* f = std::fopen(out_path.c_str(), "wb");
  if (!f) {
    sqlite3_finalize(info);
    throw InputError(out_path, 0, "", "cannot create the CSV file");
  }
  std::fprintf(f,
               "# tvac-export/1\n# record: %s\n# run: %ld\n# profile: %s\n# state: %s (%s)\n"
               "# started_utc: %s\n# software: %s\n"
               "# units: s, °C, W, kPa; *_t_s is when that stream's reading was taken\n",
               db_path.c_str(), run_id, text(info, 0).c_str(), text(info, 1).c_str(),
               text(info, 2).c_str(), text(info, 3).c_str(), text(info, 4).c_str());
  sqlite3_finalize(info);
  std::string header, select;
  for (const char* c : kColumns) {
    header += (header.empty() ? "" : ",") + std::string(c);
    select += (select.empty() ? "" : ",") + std::string(c);
  }
  std::fprintf(f, "%s\n", header.c_str());
  auto* s =
      db.prepare("SELECT " + select + " FROM samples WHERE run_id = " + std::to_string(run_id) +
                 " ORDER BY rowid");
  std::size_t rows = 0;
  while (sqlite3_step(s) == SQLITE_ROW) {
    for (int i = 0; i < static_cast<int>(std::size(kColumns)); ++i) {
      if (i) std::fputc(',', f);
      switch (sqlite3_column_type(s, i)) {
        case SQLITE_NULL:
          break;  // an empty field: not measured yet (e.g. no reference)
        case SQLITE_INTEGER:
          std::fprintf(f, "%lld", sqlite3_column_int64(s, i));
          break;
        default:
          std::fprintf(f, "%.6g", sqlite3_column_double(s, i));
      }
    }
    std::fputc('\n', f);
    ++rows;
  }
  sqlite3_finalize(s);
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || bad) throw InputError(out_path, 0, "", "writing the CSV failed");
  return rows;
}

std::vector<RecordReplay> replayRecord(const std::string& db_path,
                                       const estimator::ThermalModel& model,
                                       const estimator::EstimatorSettings& settings, long run_id) {
  Db db(db_path);
  std::vector<RecordReplay> out;
  auto* runs = db.prepare("SELECT id, profile, state FROM runs" +
                          (run_id > 0 ? " WHERE id = " + std::to_string(run_id) : std::string()) +
                          " ORDER BY id");
  while (sqlite3_step(runs) == SQLITE_ROW) {
    RecordReplay r;
    r.run_id = sqlite3_column_int64(runs, 0);
    r.profile = text(runs, 1);
    r.state = text(runs, 2);
    auto* s = db.prepare(
        "SELECT payload_t_ms, t0_c, t1_c, t2_c, t3_c, heater_w, pressure_kpa, reference_c, "
        "estimate_c FROM samples WHERE run_id = " +
        std::to_string(r.run_id) + " ORDER BY rowid");
    estimator::ErrorAccumulator recorded, replayed;
    std::unique_ptr<estimator::Estimator> est;
    double period_ms = 0.0, last_ms = 0.0, last_heater = 0.0, last_p = 0.0;
    Eigen::Vector4d y, last_y;
    while (sqlite3_step(s) == SQLITE_ROW) {
      const double t_ms = sqlite3_column_double(s, 0);
      for (int i = 0; i < 4; ++i) y[i] = sqlite3_column_double(s, 1 + i);
      const double heater = sqlite3_column_double(s, 5);
      const double p = sqlite3_column_double(s, 6);
      if (r.samples == 1) period_ms = t_ms - last_ms;
      if (r.samples == 0) {
        // The period is known at the second sample; start with a provisional 1 s estimator
        // and rebuild it then, replaying the first sample.
        last_ms = t_ms;
        last_y = y;
        last_heater = heater;
        last_p = p;
        ++r.samples;
        continue;
      }
      if (!est) {
        est = estimator::makeEstimator(settings, model, std::max(period_ms, 1.0) / 1000.0);
        est->step(last_heater, last_y, last_p);
      } else {
        const long gap = std::lround((t_ms - last_ms) / std::max(period_ms, 1.0));
        for (long k = 1; k < gap && k < 1000; ++k) est->step(last_heater, last_y, last_p);
        if (gap <= 0) est->reset();
      }
      const double e = est->step(heater, y, p);
      const bool has_ref = sqlite3_column_type(s, 7) != SQLITE_NULL;
      if (has_ref) {
        const double ref = sqlite3_column_double(s, 7);
        const double live = sqlite3_column_double(s, 8);
        recorded.add(ref, live);
        replayed.add(ref, e);
        r.max_abs_difference_c = std::max(r.max_abs_difference_c, std::abs(e - live));
      }
      last_ms = t_ms;
      last_y = y;
      last_heater = heater;
      last_p = p;
      ++r.samples;
    }
    sqlite3_finalize(s);
    r.recorded = recorded.result();
    r.replayed = replayed.result();
    out.push_back(r);
  }
  sqlite3_finalize(runs);
  return out;
}

}  // namespace tvac::bench
