// Acceptance reports from a real SQLite record: every JSON number against an independent
// two-pass computation from the recorded samples, the PDF's pages rendered by poppler, the HTML
// free of external references, a failed limit failed in all three formats, reproducibility.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "analysis/record_io.h"
#include "bench/sequencer.h"
#include "common/input_error.h"
#include "common/run_command.h"
#include "common/text_file.h"
#include "estimator/frame_clock.h"
#include "estimator/io/model_file.h"
#include "estimator/kalman.h"
#include "profiles/profile_file.h"
#include "record/reader.h"
#include "record/schema.h"
#include "reports/report_data.h"
#include "reports/report_json.h"
#include "reports/report_writer.h"

namespace tvac::reports {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string temp(const std::string& name) {
  return (fs::path(::testing::TempDir()) / name).string();
}

void removeDb(const std::string& db) {
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db + suffix);
}

std::string readFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

constexpr int kSamples = 1500;      // 25 minutes at 1 Hz
constexpr int kNoReferenceYet = 7;  // the first frames arrive before the first reference reading

// The shipped campaign's text plus two segment limits: 'ascent' RMSE <= 0.01 fails, 'ground'
// RMSE <= 50 passes.
std::string campaignText() {
  return readTextFile(std::string(TVAC_SOURCE_DIR) + "/tests/reports/data/dob-campaign.toml") +
         "\n[[limit]]\nmetric = \"rmse_c\"\nscope = \"segment\"\nsegment = \"ascent\"\n"
         "max = 0.01\n\n[[limit]]\nmetric = \"rmse_c\"\nscope = \"segment\"\n"
         "segment = \"ground\"\nmax = 50\n";
}

struct Truth {
  double reference, raw, estimate;
};

Truth truthAt(int k) {
  const double x = k / static_cast<double>(kSamples);
  const double ref = 20.0 - 60.0 * x + 3.0 * std::sin(k / 50.0);
  return {ref, 0.55 * ref + 6.0 + 0.3 * std::cos(k / 13.0), ref + 2.0 * std::sin(k / 37.0) + 0.5};
}

// A record of one Test I run written through the Recorder as the sequencer would write it
// (samples, readings, events, the metrics rows), closed as failed.
std::string writeRecord(const std::string& name) {
  const auto db = temp(name);
  removeDb(db);
  bench::Recorder rec(db);
  const std::string config = campaignText();
  rec.setCampaign("Payload acceptance, simulated chamber", "bench operator", "SIM-0001",
                  "tvac-sim (Watlow F4T)", "notes", config);
  const auto run =
      rec.beginRun(0, "Test I", "builtin:test1", profiles::profileText("builtin:test1"), config,
                   estimator::formatModelFile(estimator::defaultModelFile()), "tvac-bench test",
                   campaign::runSettingsToml(campaign::parseCampaign(config, db + " (run 1)")));
  rec.event(run, 0.0, "start", "test 1: Test I");
  estimator::TestMetricsAccumulator raw(300.0), est(300.0);
  int segment = -1;
  for (int k = 0; k < kSamples; ++k) {
    bench::AlignedSample s;
    s.t_s = 0.5 + k;
    s.segment = std::min(5, k / 250);
    if (s.segment != segment) {
      segment = s.segment;
      rec.event(run, s.t_s, "segment", std::to_string(segment) + " segment");
    }
    const Truth v = truthAt(k);
    s.payload_seq = static_cast<std::uint32_t>(k);
    s.payload_t_ms = static_cast<std::uint64_t>(k) * 1000;
    s.node_c[0] = 30.0 - 0.01 * k;
    s.node_c[1] = 25.0 - 0.01 * k;
    s.node_c[2] = 22.0 - 0.01 * k;
    s.node_c[3] = v.raw;
    s.heater_w = k % 100 < 50 ? 2.0 : 0.0;
    s.pressure_kpa = 100.0 - 0.05 * k;
    s.pressure_t_s = s.t_s;
    s.air_c = v.reference - 1.0;
    s.air_t_s = s.t_s;
    s.air_setpoint_c = v.reference;
    s.pressure_setpoint_kpa = s.pressure_kpa;
    s.estimate_c = v.estimate;
    if (k < kNoReferenceYet) {
      s.reference_c = s.reference_t_s = std::numeric_limits<double>::quiet_NaN();
    } else {
      s.reference_c = v.reference;
      s.reference_t_s = s.t_s - 0.2;
      raw.add(s.t_s, s.segment, v.reference, v.raw);
      est.add(s.t_s, s.segment, v.reference, v.estimate);
    }
    rec.sample(run, s);
  }
  rec.event(run, 700.0, "alarm", "payload_c above 60 (warn)");
  rec.event(run, 800.0, "operator", "paused");
  const auto r = raw.result(), e = est.result();
  rec.metrics(run, "whole", "raw", r.whole);
  rec.metrics(run, "whole", "estimate", e.whole);
  rec.metrics(run, "settled", "raw", r.settled);
  rec.metrics(run, "settled", "estimate", e.settled);
  const char* names[] = {"ground", "ascent", "apogee", "fall to wings", "winged descent", "landed"};
  for (const auto& [seg, m] : e.per_segment) {
    rec.metrics(run, std::string("segment:") + names[seg], "estimate", m);
    rec.metrics(run, std::string("segment:") + names[seg], "raw", r.per_segment.at(seg));
  }
  // The verdict as the sequencer judges and records it at the close.
  const auto c = campaign::parseCampaign(config, db + " (run 1)");
  rec.limits(run,
             bench::limitRecords(campaign::evaluateLimits(c.limits, c.tests.at(0).profile, e)));
  // What the sequencer counts as it closes: here two frames missing from the sequence.
  rec.counts(run, {{"frames_expected", kSamples + 2},
                   {"frames", kSamples},
                   {"frames_missing", 2},
                   {"frames_lost_lagging", 0},
                   {"samples_judged", kSamples - kNoReferenceYet},
                   {"max_lag_s", 0},
                   {"stretch", 0}});
  rec.endRun(run, bench::RunState::kFailed, "1 limit failed");
  rec.commit();
  return db;
}

// ---- the independent computation: plain two-pass formulas over the recorded rows ----

struct Pair {
  double ref, value;
};

struct Expected {
  std::size_t count = 0;
  double max = 0, mean = 0, min = 0, rmse = 0, r2 = 0, slope = 0, intercept = 0;
};

Expected twoPass(const std::vector<Pair>& xs) {
  Expected e;
  e.count = xs.size();
  double sum_e = 0, sum_e2 = 0, mr = 0, mv = 0;
  e.max = -1e300;
  e.min = 1e300;
  for (const auto& p : xs) {
    const double err = p.ref - p.value;
    sum_e += err;
    sum_e2 += err * err;
    e.max = std::max(e.max, err);
    e.min = std::min(e.min, err);
    mr += p.ref;
    mv += p.value;
  }
  const double n = static_cast<double>(xs.size());
  mr /= n;
  mv /= n;
  double sxx = 0, syy = 0, sxy = 0;
  for (const auto& p : xs) {
    sxx += (p.ref - mr) * (p.ref - mr);
    syy += (p.value - mv) * (p.value - mv);
    sxy += (p.ref - mr) * (p.value - mv);
  }
  e.mean = sum_e / n;
  e.rmse = std::sqrt(sum_e2 / n);
  e.slope = sxy / sxx;
  e.intercept = mv - e.slope * mr;
  e.r2 = sxy * sxy / (sxx * syy);
  return e;
}

// Rows read straight from SQLite, not through the report code.
struct Row {
  double t;
  int segment;
  double ref, raw, estimate;
};

std::vector<Row> recordedRows(const std::string& db) {
  sqlite3* h = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h,
                     "SELECT t_s, segment, reference_c, t3_c, estimate_c FROM samples WHERE "
                     "reference_c IS NOT NULL ORDER BY t_s",
                     -1, &s, nullptr);
  std::vector<Row> rows;
  while (sqlite3_step(s) == SQLITE_ROW) {
    rows.push_back({sqlite3_column_double(s, 0), sqlite3_column_int(s, 1),
                    sqlite3_column_double(s, 2), sqlite3_column_double(s, 3),
                    sqlite3_column_double(s, 4)});
  }
  sqlite3_finalize(s);
  sqlite3_close(h);
  return rows;
}

void expectMetrics(const json& j, const Expected& e, const std::string& what) {
  SCOPED_TRACE(what);
  const double tol = 1e-9;
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["count"].get<std::size_t>(), e.count);
  EXPECT_NEAR(j["max_c"].get<double>(), e.max, tol);
  EXPECT_NEAR(j["mean_c"].get<double>(), e.mean, tol);
  EXPECT_NEAR(j["min_c"].get<double>(), e.min, tol);
  EXPECT_NEAR(j["rmse_c"].get<double>(), e.rmse, tol);
  EXPECT_NEAR(j["r2"].get<double>(), e.r2, tol);
  EXPECT_NEAR(j["slope"].get<double>(), e.slope, tol);
  EXPECT_NEAR(j["intercept_c"].get<double>(), e.intercept, tol);
}

std::vector<Pair> select(const std::vector<Row>& rows, bool raw,
                         const std::function<bool(const Row&)>& keep) {
  std::vector<Pair> out;
  for (const auto& r : rows)
    if (keep(r)) out.push_back({r.ref, raw ? r.raw : r.estimate});
  return out;
}

TEST(Reports, EveryJsonNumberEqualsAnIndependentComputationFromTheRecordedSamples) {
  const auto db = writeRecord("numbers.db");
  const json j = json::parse(toJson(loadTestReport(db, 1)));
  const auto rows = recordedRows(db);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kSamples - kNoReferenceYet));
  EXPECT_EQ(j["samples"]["count"], kSamples);
  EXPECT_EQ(j["run"]["counts"]["frames_expected"], kSamples + 2);
  EXPECT_EQ(j["run"]["counts"]["frames_missing"], 2);
  EXPECT_EQ(j["samples"]["with_reference"], kSamples - kNoReferenceYet);
  EXPECT_DOUBLE_EQ(j["samples"]["first_t_s"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["samples"]["last_t_s"].get<double>(), kSamples - 0.5);

  const double t_first = rows.front().t;
  for (bool raw : {true, false}) {
    const std::string series = raw ? "raw" : "estimate";
    expectMetrics(j["metrics"]["whole"][series],
                  twoPass(select(rows, raw, [](const Row&) { return true; })), "whole " + series);
    expectMetrics(j["metrics"]["settled"][series],
                  twoPass(select(rows, raw, [&](const Row& r) { return r.t >= t_first + 300.0; })),
                  "settled " + series);
    const auto& segments = j["metrics"]["segments"];
    ASSERT_EQ(segments.size(), 6u);
    for (int s = 0; s < 6; ++s) {
      expectMetrics(segments[s][series],
                    twoPass(select(rows, raw, [&](const Row& r) { return r.segment == s; })),
                    "segment " + std::to_string(s) + " " + series);
    }
  }
  // Segment names come from the recorded profile (builtin:test1).
  EXPECT_EQ(j["metrics"]["segments"][0]["name"], "ground");
  EXPECT_EQ(j["metrics"]["segments"][1]["name"], "ascent");
  // The live metrics rows equal the recomputation.
  EXPECT_EQ(j["recorded_metrics"], "equal");

  // Limits: the shipped three, then the two segment limits; values from the same computation.
  const auto& limits = j["verdict"]["limits"];
  ASSERT_EQ(limits.size(), 5u);
  const auto whole = twoPass(select(rows, false, [](const Row&) { return true; }));
  EXPECT_NEAR(limits[0]["value"].get<double>(), whole.rmse, 1e-9);
  EXPECT_NEAR(limits[1]["value"].get<double>(), whole.r2, 1e-9);
  const auto settled =
      twoPass(select(rows, false, [&](const Row& r) { return r.t >= t_first + 300.0; }));
  EXPECT_NEAR(limits[2]["value"].get<double>(), std::abs(settled.mean), 1e-9);
  const auto ascent = twoPass(select(rows, false, [](const Row& r) { return r.segment == 1; }));
  EXPECT_NEAR(limits[3]["value"].get<double>(), ascent.rmse, 1e-9);
  EXPECT_FALSE(limits[3]["passed"].get<bool>());
  EXPECT_TRUE(limits[4]["passed"].get<bool>());
  EXPECT_EQ(j["verdict"]["result"], "fail");

  // Header: hashes of the exact recorded texts.
  EXPECT_EQ(j["run"]["config_sha256"], sha256Hex(campaignText()));
  EXPECT_EQ(j["run"]["profile_sha256"], sha256Hex(profiles::profileText("builtin:test1")));
  EXPECT_EQ(j["campaign"]["payload_serial"], "SIM-0001");
  EXPECT_EQ(j["events"].size(), 9u);  // start, 6 segments, alarm, operator
}

TEST(Reports, OtherEstimatorsAreScoredOnTheSameSamplesBesideTheLiveOne) {
  const auto db = writeRecord("comparison.db");
  const json j = json::parse(toJson(loadTestReport(db, 1)));
  const auto& rows = j["comparison"]["estimators"];
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0]["estimator"], "physical");
  EXPECT_EQ(rows[0]["mode"], "live");
  EXPECT_EQ(rows[1]["estimator"], "kalman");
  EXPECT_EQ(rows[1]["mode"], "replay");
  EXPECT_EQ(rows[2]["estimator"], "rts");
  EXPECT_EQ(rows[2]["mode"], "offline");
  // The live row is the report's own metrics; every row counts the same samples.
  EXPECT_EQ(rows[0]["whole"], j["metrics"]["whole"]["estimate"]);
  for (const auto& r : rows) EXPECT_EQ(r["whole"]["count"], kSamples - kNoReferenceYet);
  // The replayed filter's numbers are those of its estimate series from the record, scored by
  // the independent two-pass formulas.
  const auto est = analysis::replayRunEstimate(db, 1, estimator::ThermalModel::paperTable3(), [] {
    estimator::EstimatorSettings s;
    s.name = "kalman";
    return s;
  }());
  const auto rows_db = recordedRows(db);
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < rows_db.size(); ++i)
    pairs.push_back({rows_db[i].ref, est[i + kNoReferenceYet]});
  expectMetrics(rows[1]["whole"], twoPass(pairs), "kalman replay");
  // The smoother's (its forward pass on a thread beside the report's reading): those of
  // smoothT4 over the record's samples placed on the bench's time as the live filter stepped,
  // in one pass here.
  estimator::FilterInputs inputs(4);
  estimator::FrameClock clock(1.0);
  double period = 0.0;
  record::RecordReader(db).forEachSample(1, [&](const record::Sample& x) {
    const auto placed = clock.place(x.payload_t_ms, x.t_s);
    if (placed.dt_s > 0.0 && period <= 0.0) period = placed.dt_s;
    inputs.push(placed.dt_s, x.heater_w, x.node_c, x.pressure_kpa);
  });
  const auto smoothed = estimator::smoothT4(estimator::ThermalModel::paperTable3(),
                                            estimator::KalmanSettings{}, period, inputs);
  ASSERT_EQ(smoothed.size(), rows_db.size() + kNoReferenceYet);
  // Within the chamber's range and 10 K, as every estimate of the run (docs/estimator.md 8.12;
  // the campaign's [chamber] is the default, -40 .. 85 °C).
  std::vector<Pair> smoothed_pairs;
  for (std::size_t i = 0; i < rows_db.size(); ++i)
    smoothed_pairs.push_back(
        {rows_db[i].ref, std::clamp(smoothed[i + kNoReferenceYet], -50.0, 95.0)});
  expectMetrics(rows[2]["whole"], twoPass(smoothed_pairs), "rts offline");
}

TEST(Reports, Sha256MatchesTheStandardTestVectors) {
  EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

// Adding a metric is one row of the metric table: registered here (a test's own), it is in the
// record the writer writes, in the JSON report and in the PDF/HTML metrics tables, and the
// recorded and recomputed values agree.
TEST(Reports, AMetricAddedAsOneRowReachesTheRecordAndTheJsonReport) {
  estimator::registerMetric({"rmse_f", "RMSE in °F", "°F", 2,
                             [](const estimator::ErrorMetrics& m) { return 1.8 * m.rmse_c; }});
  const auto db = writeRecord("registered.db");
  const auto report = loadTestReport(db, 1);
  EXPECT_EQ(report.recorded_metrics, "equal");
  const json j = json::parse(toJson(report));
  const auto& whole = j["metrics"]["whole"]["estimate"];
  ASSERT_TRUE(whole.contains("rmse_f")) << whole.dump();
  EXPECT_DOUBLE_EQ(whole["rmse_f"].get<double>(), 1.8 * whole["rmse_c"].get<double>());
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(h,
                     "SELECT value FROM metric_values WHERE scope = 'whole' AND series = "
                     "'estimate' AND metric = 'rmse_f'",
                     -1, &st, nullptr);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_DOUBLE_EQ(sqlite3_column_double(st, 0), whole["rmse_f"].get<double>());
  sqlite3_finalize(st);
  sqlite3_close(h);
  // A limit may not name it (it was not registered as one): the campaign parser says which may.
  EXPECT_FALSE(estimator::findMetric("rmse_f")->limit);
}

TEST(Reports, AnAlteredMetricsRowIsReportedAsDiffering) {
  const auto db = writeRecord("altered.db");
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_exec(h,
               "UPDATE metric_values SET value = value + 1 WHERE scope = 'whole' AND metric = "
               "'rmse_c'",
               nullptr, nullptr, nullptr);
  sqlite3_close(h);
  EXPECT_EQ(loadTestReport(db, 1).recorded_metrics, "differ");
}

TEST(Reports, TheSameRecordGivesTheSameJsonAndHtmlBytes) {
  const auto db = writeRecord("repro.db");
  const auto a = temp("repro-a"), b = temp("repro-b");
  fs::remove_all(a);
  fs::remove_all(b);
  const auto fa = writeTestReport(db, 1, a, {false, true, true});
  const auto fb = writeTestReport(db, 1, b, {false, true, true});
  ASSERT_EQ(fa.size(), 2u);
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(readFile(fa[i]), readFile(fb[i])) << fa[i];
  }
}

TEST(Reports, TimePlotsAreDecimatedToPixelColumnsAndKeepEveryExtreme) {
  const auto db = writeRecord("decimate.db");
  ReportOptions o;
  o.plot_columns = 100;
  const auto r = loadTestReport(db, 1, o);
  // At most four points per column (first, min, max, last).
  EXPECT_LE(r.estimate.t.size(), 4u * 101u);
  EXPECT_GE(r.estimate.t.size(), 100u);
  double lo = 1e300, hi = -1e300;
  for (int k = 0; k < kSamples; ++k) {
    lo = std::min(lo, truthAt(k).estimate);
    hi = std::max(hi, truthAt(k).estimate);
  }
  EXPECT_DOUBLE_EQ(*std::min_element(r.estimate.v.begin(), r.estimate.v.end()), lo);
  EXPECT_DOUBLE_EQ(*std::max_element(r.estimate.v.begin(), r.estimate.v.end()), hi);
  // The reference starts late: no invented points before its first reading.
  EXPECT_GE(r.reference.t.front(), 0.5 + kNoReferenceYet);
  // Time is in order.
  EXPECT_TRUE(std::is_sorted(r.estimate.t.begin(), r.estimate.t.end()));
}

TEST(Reports, ALongGapInTheDataBreaksThePlottedLine) {
  const auto db = temp("gap.db");
  removeDb(db);
  {
    bench::Recorder rec(db);
    rec.setCampaign("gap", "", "", "", "", campaignText());
    const auto run = rec.beginRun(0, "Test I", "builtin:test1", "", campaignText(), "", "test");
    for (int k = 0; k < 400; ++k) {
      if (k >= 100 && k < 200) continue;  // the payload link was down for 100 s
      bench::AlignedSample s;
      s.t_s = k;
      s.reference_c = s.estimate_c = 20.0 - 0.1 * k;
      rec.sample(run, s);
    }
    rec.endRun(run, bench::RunState::kPassed, "");
  }
  const auto r = loadTestReport(db, 1);
  const auto breaks = std::count_if(r.estimate.v.begin(), r.estimate.v.end(),
                                    [](double v) { return std::isnan(v); });
  EXPECT_EQ(breaks, 1);
}

TEST(Reports, AnUnknownRunAndAFileThatIsNotARecordAreClearErrors) {
  const auto db = writeRecord("errors.db");
  try {
    loadTestReport(db, 42);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no run 42"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("errors.db"), std::string::npos) << e.what();
  }
  const auto text = temp("not-a-record.db");
  std::ofstream(text) << "hello";
  EXPECT_THROW(loadTestReport(text, 1), InputError);
  EXPECT_THROW(loadTestReport(temp("missing.db"), 1), InputError);
  EXPECT_THROW(parseFormats("pdf,docx"), std::invalid_argument);
  const auto f = parseFormats("json,pdf");
  EXPECT_TRUE(f.json && f.pdf && !f.html);
}

TEST(Reports, AnInterruptedRunIsIncompleteNotPassed) {
  const auto db = writeRecord("interrupted.db");
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_exec(
      h, "UPDATE runs SET state = 'interrupted'; DELETE FROM metric_values; DELETE FROM limits",
      nullptr, nullptr, nullptr);
  sqlite3_close(h);
  const auto r = loadTestReport(db, 1);
  EXPECT_EQ(r.verdict, Verdict::kIncomplete);
  EXPECT_EQ(r.recorded_metrics, "absent");
  EXPECT_EQ(loadCampaignSummary(db).verdict, Verdict::kIncomplete);
}

/// Turns a record of this version into what schema 2 wrote (metrics as columns, no limits
/// table) and, for schema 1, without the profile texts: the SQL of those versions' tables.
void downgrade(const std::string& db, int to) {
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  std::string sql =
      "ALTER TABLE runs DROP COLUMN settings_text; DROP TABLE run_counts;"
      "ALTER TABLE runs DROP COLUMN uuid; ALTER TABLE campaign DROP COLUMN uuid;"
      "CREATE TABLE metrics (run_id INTEGER NOT NULL, scope TEXT NOT NULL, series TEXT NOT "
      "NULL, count INTEGER NOT NULL, max_c REAL, mean_c REAL, min_c REAL, rmse_c REAL, r2 REAL, "
      "slope REAL, intercept_c REAL);"
      "INSERT INTO metrics SELECT run_id, scope, series";
  for (const char* m :
       {"count", "max_c", "mean_c", "min_c", "rmse_c", "r2", "slope", "intercept_c"})
    sql += std::string(", MAX(CASE metric WHEN '") + m + "' THEN value END)";
  sql +=
      " FROM metric_values GROUP BY run_id, scope, series;"
      "DROP TABLE metric_values; DROP TABLE limits; UPDATE schema_info SET version = 2;";
  if (to == 1)
    sql += "ALTER TABLE runs DROP COLUMN profile_text; UPDATE schema_info SET version = 1;";
  ASSERT_EQ(sqlite3_exec(h, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
      << sqlite3_errmsg(h);
  sqlite3_close(h);
}

TEST(Reports, ARecordOfTheFirstSchemaIsUpgradedAndStillReports) {
  const auto db = writeRecord("schema1.db");
  const auto now = loadTestReport(db, 1);
  downgrade(db, 1);
  // A first-schema run reads its profile from its spec (a built-in here), its metrics from
  // their columns, and its limits are judged again (it kept none).
  const auto r = loadTestReport(db, 1);
  EXPECT_EQ(r.segments.at(1).name, "ascent");
  EXPECT_EQ(r.header.profile_sha256, "");
  EXPECT_EQ(r.recorded_metrics, "equal");
  EXPECT_EQ(r.limits_source, "judged again");
  ASSERT_EQ(r.limits.size(), now.limits.size());
  for (std::size_t i = 0; i < r.limits.size(); ++i) {
    EXPECT_EQ(r.limits[i].passed, now.limits[i].passed);
    EXPECT_DOUBLE_EQ(r.limits[i].value, now.limits[i].value);
  }
  { bench::Recorder upgrade(db); }  // migrates to this version's schema
  const auto up = loadTestReport(db, 1);
  EXPECT_EQ(up.segments.at(1).name, "ascent");
  EXPECT_EQ(up.recorded_metrics, "equal");  // the columns became rows
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(h, "SELECT version FROM schema_info", -1, &st, nullptr);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), record::kRecordSchema);
  sqlite3_finalize(st);
  sqlite3_close(h);
  // Schema 5: the upgrade gave the campaign and the run a UUID of their own (version 4).
  const record::RecordReader reader(db);
  const std::regex v4("[0-9a-f]{8}-[0-9a-f]{4}-4[0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}");
  EXPECT_TRUE(std::regex_match(reader.campaign().uuid, v4)) << reader.campaign().uuid;
  ASSERT_FALSE(reader.runs().empty());
  EXPECT_TRUE(std::regex_match(reader.runs()[0].uuid, v4)) << reader.runs()[0].uuid;
  EXPECT_NE(reader.runs()[0].uuid, reader.campaign().uuid);
}

TEST(Reports, ARunReportsWhatItRanWithThoughItsCampaignNoLongerReads) {
  const auto db = writeRecord("settings.db");
  const auto before = loadTestReport(db, 1);
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  ASSERT_EQ(sqlite3_exec(h, "UPDATE runs SET config_text = '[campaign'", nullptr, nullptr, nullptr),
            SQLITE_OK);
  const auto after = loadTestReport(db, 1);  // from runs.settings_text alone
  EXPECT_EQ(after.header.estimator.name, before.header.estimator.name);
  EXPECT_EQ(after.header.test_count, before.header.test_count);
  ASSERT_EQ(after.limits.size(), before.limits.size());
  for (std::size_t i = 0; i < after.limits.size(); ++i) {
    EXPECT_EQ(after.limits[i].limit.describe(), before.limits[i].limit.describe());
    EXPECT_EQ(after.limits[i].passed, before.limits[i].passed);
  }
  // All the same but the hash of the (altered) campaign text.
  json a = json::parse(toJson(after)), b = json::parse(toJson(before));
  EXPECT_NE(a["run"]["config_sha256"], b["run"]["config_sha256"]);
  a["run"].erase("config_sha256");
  b["run"].erase("config_sha256");
  EXPECT_EQ(a, b);
  // A run of an older bench (no settings) falls back on its campaign, which must then read.
  ASSERT_EQ(sqlite3_exec(h, "UPDATE runs SET settings_text = NULL", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(h);
  try {
    loadTestReport(db, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "runs.config_text") << e.what();
    EXPECT_NE(std::string(e.what()).find("no longer reads"), std::string::npos) << e.what();
  }
}

TEST(Reports, EveryNewRunHasItsOwnVersion4Uuid) {
  const auto db = writeRecord("uuids.db");
  std::string first;
  {
    bench::Recorder rec(db);
    const auto a = rec.beginRun(0, "p", "spec", "", "", "", "v");
    const auto b = rec.beginRun(1, "p", "spec", "", "", "", "v");
    rec.endRun(a, record::RunState::kAborted, "test");
    rec.endRun(b, record::RunState::kAborted, "test");
  }
  const record::RecordReader reader(db);
  const std::regex v4("[0-9a-f]{8}-[0-9a-f]{4}-4[0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}");
  std::set<std::string> seen;
  for (const auto& r : reader.runs()) {
    EXPECT_TRUE(std::regex_match(r.uuid, v4)) << r.uuid;
    seen.insert(r.uuid);
  }
  EXPECT_EQ(seen.size(), reader.runs().size());
  EXPECT_GE(seen.size(), 3u);
}

// ---- the rendered files ----

int pdfPages(const std::string& pdf) {
  const auto r = testing::runCommand("pdfinfo '" + pdf + "'");
  std::smatch m;
  if (!std::regex_search(r.output, m, std::regex("Pages:\\s+(\\d+)"))) return -1;
  return std::stoi(m[1]);
}

std::string pdfText(const std::string& pdf, int page) {
  return testing::runCommand("pdftotext -layout -f " + std::to_string(page) + " -l " +
                             std::to_string(page) + " '" + pdf + "' -")
      .output;
}

// Renders a page with poppler and reads the PPM back: the fraction of pixels that are not
// white, and of those that are clearly red (the estimate's colour).
struct Ink {
  double dark = 0.0, red = 0.0;
  int width = 0, height = 0;
};

Ink pageInk(const std::string& pdf, int page) {
  const auto prefix = temp("page");
  testing::runCommand("pdftoppm -r 40 -f " + std::to_string(page) + " -l " + std::to_string(page) +
                      " -singlefile '" + pdf + "' '" + prefix + "'");
  const std::string data = readFile(prefix + ".ppm");
  std::istringstream in(data);
  std::string magic;
  int w = 0, h = 0, max = 0;
  in >> magic >> w >> h >> max;
  in.get();
  Ink ink{0, 0, w, h};
  if (magic != "P6" || w <= 0 || h <= 0) return ink;
  const auto* px = reinterpret_cast<const unsigned char*>(data.data()) + in.tellg();
  long dark = 0, red = 0;
  for (long i = 0; i < static_cast<long>(w) * h; ++i) {
    const int r = px[3 * i], g = px[3 * i + 1], b = px[3 * i + 2];
    if (r + g + b < 3 * 235) ++dark;
    if (r > 180 && g < 110 && b < 110) ++red;
  }
  ink.dark = static_cast<double>(dark) / (static_cast<double>(w) * h);
  ink.red = static_cast<double>(red) / (static_cast<double>(w) * h);
  return ink;
}

TEST(Reports, ThePdfIsA4WithNumberedPagesThatRenderToNonBlankImages) {
  const auto db = writeRecord("pdf.db");
  const auto dir = temp("pdf-reports");
  fs::remove_all(dir);
  const auto files = writeTestReport(db, 1, dir, {true, false, false});
  ASSERT_EQ(files.size(), 1u);
  const auto& pdf = files[0];
  // Named after the run's UUID too, which every page's footer carries (issue #27: three
  // chambers' "run 1 Test I" could not be told apart).
  const std::string uuid = record::RecordReader(db).runs().at(0).uuid;
  ASSERT_EQ(uuid.size(), 36u);
  EXPECT_NE(pdf.find("report-run-1-test-i-" + uuid.substr(0, 8) + ".pdf"), std::string::npos)
      << pdf;
  const int pages = pdfPages(pdf);
  ASSERT_GE(pages, 3);  // header and tables; plots; the last plot and the events
  for (int page = 1; page <= pages; ++page)
    EXPECT_NE(pdfText(pdf, page).find(uuid), std::string::npos) << "page " << page;
  EXPECT_NE(testing::runCommand("pdfinfo '" + pdf + "'").output.find("595 x 842 pts (A4)"),
            std::string::npos);
  std::string all;
  for (int p = 1; p <= pages; ++p) {
    const auto text = pdfText(pdf, p);
    all += text;
    EXPECT_NE(text.find("page " + std::to_string(p) + " of " + std::to_string(pages)),
              std::string::npos)
        << "page " << p;
    const auto ink = pageInk(pdf, p);
    EXPECT_EQ(ink.width, 331);  // A4 at 40 dpi
    EXPECT_GT(ink.dark, 0.01) << "page " << p << " is blank";
  }
  // The content a signer looks for, as text (not pictures of text).
  for (const char* s : {"Acceptance limits", "SIM-0001", "RMSE", "Per segment", "winged descent",
                        "Plots", "as Fig. 8", "as Fig. 9", "Events", "Configuration SHA-256"}) {
    EXPECT_NE(all.find(s), std::string::npos) << s;
  }
  // The hash of the exact recorded configuration, copyable as text.
  EXPECT_NE(all.find(sha256Hex(campaignText())), std::string::npos);
  // The plots page carries the red estimate trace.
  bool red = false;
  for (int p = 2; p <= pages; ++p) red = red || pageInk(pdf, p).red > 0.001;
  EXPECT_TRUE(red);
}

TEST(Reports, AFailedLimitShowsFailedInThePdfTheHtmlAndTheJson) {
  const auto db = writeRecord("failed.db");
  const auto dir = temp("failed-reports");
  fs::remove_all(dir);
  const auto files = writeTestReport(db, 1, dir, {true, true, true});
  ASSERT_EQ(files.size(), 3u);
  const json j = json::parse(readFile(files[0]));
  EXPECT_EQ(j["verdict"]["result"], "fail");
  EXPECT_FALSE(j["verdict"]["limits"][3]["passed"].get<bool>());

  const std::string html = readFile(files[1]);
  EXPECT_NE(html.find("<div class=\"banner fail\"><span class=\"verdict\">FAIL</span>"),
            std::string::npos);
  EXPECT_NE(html.find("rmse_c (segment 'ascent') &lt;= 0.01"), std::string::npos);

  const std::string page1 = pdfText(files[2], 1);
  EXPECT_NE(page1.find("FAIL"), std::string::npos);
  std::smatch m;
  EXPECT_TRUE(std::regex_search(page1, m,
                                std::regex("rmse_c \\(segment 'ascent'\\) <= 0.01\\s+"
                                           "[0-9.]+\\s+FAIL")))
      << page1;
}

TEST(Reports, ASafeStateNeverConfirmedIsTheReportsFirstBlock) {
  const auto db = writeRecord("unsafe.db");
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(h,
                           "INSERT INTO run_counts VALUES (1, 'safe_state_confirmed', 0); UPDATE "
                           "runs SET state = 'error', reason = 'SAFE STATE NOT CONFIRMED: chamber "
                           "lost for more than 30 s'",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(h);
  }
  const auto dir = temp("unsafe-reports");
  fs::remove_all(dir);
  const auto files = writeTestReport(db, 1, dir, {false, true, false});
  const std::string html = readFile(files.at(0));
  const auto banner = html.find("SAFE STATE NOT CONFIRMED</span>");
  ASSERT_NE(banner, std::string::npos);
  EXPECT_LT(banner, html.find("<h1")) << "before the title";
  EXPECT_NE(html.find("chamber lost for more than 30 s"), std::string::npos);
}

TEST(Reports, TheHtmlIsSelfContainedWithInlineVectorPlots) {
  const auto db = writeRecord("html.db");
  const auto dir = temp("html-reports");
  fs::remove_all(dir);
  const auto files = writeTestReport(db, 1, dir, {false, true, false});
  const std::string html = readFile(files.at(0));
  EXPECT_TRUE(html.starts_with("<!DOCTYPE html>"));
  // The header says what the run counted of its frames.
  EXPECT_NE(html.find("1500 of 1502 expected; 2 missing from the payload's sequence"),
            std::string::npos);
  // Four plots, each an inline <svg>.
  std::size_t svgs = 0;
  for (auto at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) ++svgs;
  EXPECT_EQ(svgs, 4u);
  // Nothing fetched from anywhere: no external source, link, stylesheet, script or font.
  for (const char* pattern : {"<script", "<link", "@import", "src=", "url(", "<iframe", "<img"}) {
    EXPECT_EQ(html.find(pattern), std::string::npos) << pattern;
  }
  // href only as SVG-internal fragment references, if at all.
  std::regex href("href=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), href); it != std::sregex_iterator();
       ++it) {
    EXPECT_EQ((*it)[1].str().front(), '#') << (*it)[0];
  }
  // http(s) appears only in XML namespace names, which are identifiers, not fetched.
  std::regex http("(\\w+(:\\w+)?)=\"https?://");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), http); it != std::sregex_iterator();
       ++it) {
    EXPECT_TRUE((*it)[1].str().starts_with("xmlns")) << (*it)[0];
  }
}

TEST(Reports, TheCampaignSummaryHasOneColumnPerTestAndTheAverage) {
  // Two runs of test 1 (the latest counts) and one of test 2.
  const auto db = temp("summary.db");
  removeDb(db);
  {
    bench::Recorder rec(db);
    // The shipped limits only: every recorded test passes them.
    const std::string config =
        readTextFile(std::string(TVAC_SOURCE_DIR) + "/tests/reports/data/dob-campaign.toml");
    rec.setCampaign("summary", "", "", "", "", config);
    for (int run = 0; run < 3; ++run) {
      const int test = run == 2 ? 1 : 0;
      const auto id =
          rec.beginRun(test, test ? "Test II" : "Test I", "builtin:test1", "", config, "", "test");
      for (int k = 0; k < 400; ++k) {
        bench::AlignedSample s;
        s.t_s = k;
        s.reference_c = 20.0 - 0.1 * k;
        s.node_c[3] = 20.0;
        s.estimate_c = s.reference_c + (run + 1);  // mean error -(run + 1)
        rec.sample(id, s);
      }
      rec.endRun(id, bench::RunState::kPassed, "");
    }
  }
  const json j = json::parse(toJson(loadCampaignSummary(db)));
  ASSERT_EQ(j["tests"].size(), 2u);
  EXPECT_EQ(j["tests"][0]["run_id"], 2);
  EXPECT_EQ(j["tests"][1]["run_id"], 3);
  EXPECT_NEAR(j["tests"][0]["estimate"]["mean_c"].get<double>(), -2.0, 1e-12);
  EXPECT_NEAR(j["tests"][1]["estimate"]["mean_c"].get<double>(), -3.0, 1e-12);
  EXPECT_NEAR(j["average"]["estimate"]["mean_c"].get<double>(), -2.5, 1e-12);
  EXPECT_NEAR(j["average"]["estimate"]["rmse_c"].get<double>(), 2.5, 1e-12);
  EXPECT_EQ(j["average"]["estimate"]["count"], 800);
  // Two of the campaign's three tests were recorded: the campaign is incomplete.
  EXPECT_EQ(j["tests"][0]["verdict"], "pass");
  EXPECT_EQ(j["tests_in_campaign"], 3);
  EXPECT_EQ(j["verdict"], "incomplete");
}

TEST(Reports, TheReportCommandWritesEveryRunAndTheSummaryAndSaysWhatIsWrong) {
  const auto db = writeRecord("cli.db");
  const auto dir = temp("cli-reports");
  fs::remove_all(dir);
  const std::string exe = TVAC_BENCH_EXE;
  auto r = testing::runCommand(exe + " report " + db + " --out " + dir);
  EXPECT_EQ(r.code, 0) << r.output;
  const std::string run1 =
      "report-run-1-test-i-" + record::RecordReader(db).runs().at(0).uuid.substr(0, 8);
  for (const std::string& f :
       {run1 + ".pdf", run1 + ".html", run1 + ".json", std::string("campaign-summary.pdf"),
        std::string("campaign-summary.html"), std::string("campaign-summary.json")}) {
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  }
  EXPECT_EQ(r.output.find("XDG_RUNTIME_DIR"), std::string::npos) << r.output;
  r = testing::runCommand(exe + " report " + db + " --format docx");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("docx"), std::string::npos) << r.output;
  r = testing::runCommand(exe + " report " + temp("nowhere.db"));
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("nowhere.db"), std::string::npos) << r.output;
  r = testing::runCommand(exe + " report " + db + " --run 9");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("no run 9"), std::string::npos) << r.output;
  r = testing::runCommand(exe + " report --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("--format"), std::string::npos);
}

}  // namespace
}  // namespace tvac::reports

namespace tvac::reports {
namespace {

TEST(DecimationIndex, AnyWindowKeepsItsExtremesInAFewPointsPerColumn) {
  std::vector<double> t, v;
  DecimationIndex grown;
  std::uint64_t state = 12345;
  for (int i = 0; i < 200000; ++i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    t.push_back(0.1 * i);
    v.push_back(std::sin(i / 700.0) + static_cast<double>(state >> 40) / 16777216.0 * 0.1 +
                (i == 123457 ? 9.0 : 0.0) + (i % 5000 == 0 ? std::nan("") : 0.0));
    grown.append(v, v.size() - 1);
  }
  DecimationIndex built;
  built.rebuild(v);
  for (const auto& [t0, t1] : std::vector<std::pair<double, double>>{{0.0, 20000.0},
                                                                     {12000.0, 12400.0},
                                                                     {5000.0, 5010.0},
                                                                     {12345.0, 12346.0},
                                                                     {1234.56, 17654.3},
                                                                     {333.3, 9999.9}}) {
    SCOPED_TRACE(t0);
    const auto a = grown.query(t, v, t0, t1, 500);
    const auto b = built.query(t, v, t0, t1, 500);
    EXPECT_EQ(a.t, b.t);  // appending one by one builds the same pyramid as building at once
    EXPECT_LE(a.t.size(), 4u * 502u);
    double lo = 1e300, hi = -1e300, qlo = 1e300, qhi = -1e300;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] < t0 || t[i] > t1 || std::isnan(v[i])) continue;
      lo = std::min(lo, v[i]);
      hi = std::max(hi, v[i]);
    }
    for (std::size_t i = 0; i < a.t.size(); ++i) {
      if (a.t[i] < t0 || a.t[i] > t1 || std::isnan(a.v[i])) continue;
      qlo = std::min(qlo, a.v[i]);
      qhi = std::max(qhi, a.v[i]);
    }
    EXPECT_DOUBLE_EQ(qlo, lo);
    EXPECT_DOUBLE_EQ(qhi, hi);
    EXPECT_TRUE(std::is_sorted(a.t.begin(), a.t.end()));
  }
}

}  // namespace
}  // namespace tvac::reports
