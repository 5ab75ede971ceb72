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
               db_path.c_str(), run_id, info.text(0).c_str(), db.runState(info.text(1)).c_str(),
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

namespace {

/// Replays one run's samples through a new estimator; calls visit(index, replayed, query) for
/// each sample, the query positioned on it (columns as selected below). The first sample's
/// estimate is known only once the sample period is (at the second sample): it is visited then,
/// with the second sample's row current, so visit(0, ...) must not read the row.
template <typename Visit>
std::size_t replaySamples(RecordDb& db, long run_id, const estimator::ThermalModel& model,
                          const estimator::EstimatorSettings& settings, Visit visit) {
  auto q = db.query(
      "SELECT payload_t_ms, t0_c, t1_c, t2_c, t3_c, heater_w, pressure_kpa, reference_c, "
      "estimate_c FROM samples WHERE run_id = ?1 ORDER BY rowid");
  q.bind(1, run_id);
  std::unique_ptr<estimator::Estimator> est;
  double period_ms = 0.0, last_ms = 0.0, last_heater = 0.0, last_p = 0.0;
  Eigen::Vector4d y, last_y;
  std::size_t n = 0;
  while (q.step()) {
    const double t_ms = q.real(0);
    for (int i = 0; i < 4; ++i) y[i] = q.real(1 + i);
    const double heater = q.real(5);
    const double p = q.real(6);  // NaN before the gauge's first reading, as live
    if (n == 1) period_ms = t_ms - last_ms;
    if (n > 0) {
      if (!est) {
        est = estimator::makeEstimator(settings, model, std::max(period_ms, 1.0) / 1000.0);
        visit(std::size_t{0}, est->step(last_heater, last_y, last_p), q);
      } else {
        const long gap = std::lround((t_ms - last_ms) / std::max(period_ms, 1.0));
        for (long k = 1; k < gap && k < 1000; ++k) est->step(last_heater, last_y, last_p);
        if (gap <= 0) est->reset();
      }
      visit(n, est->step(heater, y, p), q);
    }
    // The period is known at the second sample; the first is replayed then.
    last_ms = t_ms;
    last_y = y;
    last_heater = heater;
    last_p = p;
    ++n;
  }
  return n;
}

}  // namespace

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
    r.state = db.runState(runs.text(2));
    estimator::ErrorAccumulator recorded, replayed;
    r.samples = replaySamples(
        db, r.run_id, model, settings, [&](std::size_t i, double e, const RecordDb::Query& q) {
          if (i == 0 || q.isNull(7)) return;
          const double ref = q.real(7), live = q.real(8);
          recorded.add(ref, live);
          replayed.add(ref, e);
          r.max_abs_difference_c = std::max(r.max_abs_difference_c, std::abs(e - live));
        });
    r.recorded = recorded.result();
    r.replayed = replayed.result();
    out.push_back(r);
  }
  return out;
}

std::vector<double> replayRunEstimate(const std::string& db_path, long run_id,
                                      const estimator::ThermalModel& model,
                                      const estimator::EstimatorSettings& settings) {
  RecordDb db(db_path);
  std::vector<double> out;
  replaySamples(db, run_id, model, settings, [&](std::size_t i, double e, const RecordDb::Query&) {
    if (out.size() <= i) out.resize(i + 1, std::numeric_limits<double>::quiet_NaN());
    out[i] = e;
  });
  return out;
}

RunSeries loadRunSeries(const std::string& db_path, long run_id) {
  RecordDb db(db_path);
  auto q = db.query(
      "SELECT t_s, segment, t0_c, t1_c, t2_c, t3_c, heater_w, reference_c, pressure_kpa, "
      "estimate_c FROM samples WHERE run_id = ?1 ORDER BY rowid");
  q.bind(1, run_id);
  RunSeries s;
  while (q.step()) {
    s.t.push_back(q.real(0));
    s.segment.push_back(static_cast<int>(q.integer(1)));
    for (int i = 0; i < 4; ++i) s.nodes[static_cast<std::size_t>(i)].push_back(q.real(2 + i));
    s.raw.push_back(q.real(5));
    s.heater.push_back(q.real(6));
    s.reference.push_back(q.real(7));
    s.pressure.push_back(q.real(8));
    s.estimate.push_back(q.real(9));
  }
  return s;
}

}  // namespace tvac::bench
