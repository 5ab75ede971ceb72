#include "bench/record_io.h"

#include <sqlite3.h>

#include <cmath>
#include <cstdio>

#include "bench/record_db.h"
#include "common/input_error.h"

namespace tvac::bench {
namespace {

const char* kColumns[] = {"t_s",          "segment",        "payload_seq",
                          "payload_t_ms", "t0_c",           "t1_c",
                          "t2_c",         "t3_c",           "heater_w",
                          "status",       "reference_c",    "reference_t_s",
                          "pressure_kpa", "pressure_t_s",   "air_c",
                          "air_t_s",      "air_setpoint_c", "pressure_setpoint_kpa",
                          "estimate_c"};

}  // namespace

std::vector<long> recordedRuns(const std::string& db_path) {
  RecordDb db(db_path);
  std::vector<long> out;
  auto q = db.query("SELECT id FROM runs ORDER BY id");
  while (q.step()) out.push_back(static_cast<long>(q.integer(0)));
  return out;
}

std::size_t exportRunCsv(const std::string& db_path, long run_id, const std::string& out_path) {
  RecordDb db(db_path);
  auto info = db.query(
      "SELECT profile, state, reason, started_utc, software_version FROM runs WHERE id = ?1");
  if (!info.bind(1, run_id).step()) {
    throw InputError(db_path, 0, "run", "no run " + std::to_string(run_id) + " in this record");
  }
  std::FILE* f = std::fopen(out_path.c_str(), "wb");
  if (!f) throw InputError(out_path, 0, "", "cannot create the CSV file");
  std::fprintf(f,
               "# tvac-export/1\n# record: %s\n# run: %ld\n# profile: %s\n# state: %s (%s)\n"
               "# started_utc: %s\n# software: %s\n"
               "# units: s, °C, W, kPa; *_t_s is when that stream's reading was taken\n",
               db_path.c_str(), run_id, info.text(0).c_str(), info.text(1).c_str(),
               info.text(2).c_str(), info.text(3).c_str(), info.text(4).c_str());
  std::string header, select;
  for (const char* c : kColumns) {
    header += (header.empty() ? "" : ",") + std::string(c);
    select += (select.empty() ? "" : ",") + std::string(c);
  }
  std::fprintf(f, "%s\n", header.c_str());
  auto q = db.query("SELECT " + select + " FROM samples WHERE run_id = ?1 ORDER BY rowid");
  q.bind(1, run_id);
  sqlite3_stmt* s = q.handle();
  std::size_t rows = 0;
  while (q.step()) {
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
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || bad) throw InputError(out_path, 0, "", "writing the CSV failed");
  return rows;
}

std::vector<RecordReplay> replayRecord(const std::string& db_path,
                                       const estimator::ThermalModel& model,
                                       const estimator::EstimatorSettings& settings, long run_id) {
  RecordDb db(db_path);
  std::vector<RecordReplay> out;
  auto runs = db.query("SELECT id, profile, state FROM runs WHERE ?1 <= 0 OR id = ?1 ORDER BY id");
  runs.bind(1, run_id);
  while (runs.step()) {
    RecordReplay r;
    r.run_id = static_cast<long>(runs.integer(0));
    r.profile = runs.text(1);
    r.state = runs.text(2);
    auto q = db.query(
        "SELECT payload_t_ms, t0_c, t1_c, t2_c, t3_c, heater_w, pressure_kpa, reference_c, "
        "estimate_c FROM samples WHERE run_id = ?1 ORDER BY rowid");
    q.bind(1, r.run_id);
    estimator::ErrorAccumulator recorded, replayed;
    std::unique_ptr<estimator::Estimator> est;
    double period_ms = 0.0, last_ms = 0.0, last_heater = 0.0, last_p = 0.0;
    Eigen::Vector4d y, last_y;
    while (q.step()) {
      const double t_ms = q.real(0);
      for (int i = 0; i < 4; ++i) y[i] = q.real(1 + i);
      const double heater = q.real(5);
      const double p = q.real(6);  // NaN before the gauge's first reading, as live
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
      if (!q.isNull(7)) {
        const double ref = q.real(7);
        const double live = q.real(8);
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
    r.recorded = recorded.result();
    r.replayed = replayed.result();
    out.push_back(r);
  }
  return out;
}

}  // namespace tvac::bench
