#include "reports/document.h"

#include <cmath>
#include <cstdio>
#include <map>

namespace tvac::reports {
namespace {

Mark markOf(Verdict v) {
  switch (v) {
    case Verdict::kPass:
      return Mark::kPass;
    case Verdict::kFail:
      return Mark::kFail;
    case Verdict::kIncomplete:
      return Mark::kIncomplete;
  }
  return Mark::kNone;
}

std::string upper(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return s;
}

std::string gainText(const estimator::EstimatorSettings& e) {
  std::string g;
  for (Eigen::Index i = 0; i < e.gain_w_per_k_s.size(); ++i) {
    g += (i ? ", " : "") + formatNumber(e.gain_w_per_k_s[i], 4);
  }
  return e.name + " (G = " + g + " W/(K s), start " +
         (e.initial == estimator::InitialState::kZero ? "zero" : "measured") + ")";
}

std::string duration(double s) {
  char buf[48];
  const long total = std::lround(s);
  std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", total / 3600, (total / 60) % 60, total % 60);
  return buf;
}

/// What the run counted of its payload frames (record schema 6): "1581 of 1581 expected", and
/// where the rest went.
std::string framesText(const std::map<std::string, double>& counts) {
  auto count = [&](const char* name) {
    const auto it = counts.find(name);
    return it == counts.end() ? -1L : std::lround(it->second);
  };
  const long got = count("frames"), want = count("frames_expected");
  if (got < 0 || want < 0) return "(not counted: recorded before schema 6)";
  std::string text = std::to_string(got) + " of " + std::to_string(want) + " expected";
  const long missing = count("frames_missing"), lagging = count("frames_lost_lagging");
  if (missing > 0) {
    text += "; " + std::to_string(missing) + " missing from the payload's sequence";
    if (lagging > 0) text += " (" + std::to_string(lagging) + " lost while the bench lagged)";
  }
  const auto stretch = counts.find("stretch");
  if (stretch != counts.end() && stretch->second > 0.0) {
    text += "; the profile took " + formatNumber(100.0 * stretch->second, 1) +
            " % longer than scheduled";
  }
  return text;
}

/// Table 5's rows for a list of metric columns.
void metricRows(Table& t, const std::vector<const estimator::ErrorMetrics*>& cols,
                const std::string& prefix) {
  // The table's metrics, one row each; the sample count last.
  for (const auto& def : estimator::metricTable()) {
    if (!def.shown || def.name == "count") continue;
    std::vector<Cell> cells{
        {prefix + std::string(def.label) +
         (def.unit.empty() ? std::string() : " (" + std::string(def.unit) + ")")}};
    for (const auto* m : cols) cells.push_back({formatNumber(def.value(*m), def.decimals)});
    t.rows.push_back(cells);
  }
  std::vector<Cell> n{{prefix + "samples"}};
  for (const auto* m : cols) n.push_back({std::to_string(m->count)});
  t.rows.push_back(n);
}

std::vector<bool> numericColumns(std::size_t columns) {
  std::vector<bool> numeric(columns, true);
  numeric[0] = false;
  return numeric;
}

/// The run's facts: what, where, with what, and whether the live metrics agree.
void addRunFacts(Document& d, const TestReport& r, const std::string& test) {
  const auto& h = r.header;
  d.blocks.push_back(KeyValues{{
      {"Campaign", h.campaign},
      {"Test", test + ": " + h.test_name + " (" + h.profile_spec + ")"},
      {"Payload", h.payload_serial.empty() ? "-" : h.payload_serial},
      {"Chamber", h.chamber.empty() ? "-" : h.chamber},
      {"Operator", h.operator_name.empty() ? "-" : h.operator_name},
      {"Started (UTC)", h.started_utc},
      {"Ended (UTC)", h.ended_utc.empty() ? "-" : h.ended_utc},
      {"Run", std::to_string(h.run_id) + " in " + h.record + ", recorded state " + h.state +
                  (h.reason.empty() ? "" : " (" + h.reason + ")")},
      {"Run UUID", h.run_uuid.empty() ? "- (a record from before schema 5)" : h.run_uuid},
      {"Bench", h.bench.empty() ? "-" : h.bench},
      {"Software", h.software_version},
      {"Estimator", gainText(h.estimator)},
      {"Model", h.model_name},
      {"Samples", std::to_string(r.samples) + " payload frames over " +
                      duration(r.last_t_s - r.first_t_s) + ", " + std::to_string(r.with_reference) +
                      " with a reference reading; settled after " + formatNumber(h.settle_s, 0) +
                      " s"},
      {"Payload frames", framesText(h.counts)},
      {"Configuration SHA-256", h.config_sha256},
      {"Model SHA-256", h.model_sha256},
      {"Profile SHA-256",
       h.profile_sha256.empty() ? "(profile text not recorded)" : h.profile_sha256},
      {"Live metrics",
       r.recorded_metrics == "equal"
           ? "equal to this recomputation"
           : (r.recorded_metrics == "absent" ? "not recorded (the run did not close)"
                                             : "DIFFER from this recomputation: check the record")},
  }});
}

/// The acceptance limits as judged.
void addLimits(Document& d, const TestReport& r) {
  d.blocks.push_back(Heading{"Acceptance limits", 2});
  if (r.limits.empty()) {
    d.blocks.push_back(Paragraph{"The campaign sets no acceptance limits."});
  } else {
    Table t;
    t.header = {"limit", "measured", "result"};
    t.numeric = {false, true, false};
    for (const auto& l : r.limits) {
      t.rows.push_back({{l.limit.describe()},
                        {formatNumber(l.value, 3)},
                        {l.passed ? "pass" : "FAIL", l.passed ? Mark::kPass : Mark::kFail}});
    }
    d.blocks.push_back(t);
  }
}

/// Table 5's metrics, whole test and settled.
void addMetrics(Document& d, const TestReport& r) {
  const auto& h = r.header;
  d.blocks.push_back(Heading{"Error metrics, e = T4 reference - value (as Table 5)", 2});
  Table whole;
  whole.header = {"", "raw T3, whole", "estimate, whole", "raw T3, settled", "estimate, settled"};
  whole.numeric = numericColumns(whole.header.size());
  metricRows(whole, {&r.raw_whole, &r.estimate_whole, &r.raw_settled, &r.estimate_settled}, "");
  whole.caption = "Settled: samples from " + formatNumber(h.settle_s, 0) +
                  " s after the first reference reading. Slope and intercept: the least-squares "
                  "line value = slope * reference + intercept; R² its squared correlation.";
  d.blocks.push_back(whole);
}

/// Every shown metric per segment, raw and estimate.
void addSegments(Document& d, const TestReport& r) {
  if (r.segments.empty()) return;
  d.blocks.push_back(Heading{"Per segment", 2});
  Table seg;
  // Every shown metric of the table (estimator/metrics.h) after the sample count.
  seg.header = {"segment", "series", "n"};
  for (const auto& def : estimator::metricTable())
    if (def.shown && def.name != "count") seg.header.emplace_back(def.label);
  seg.numeric = numericColumns(seg.header.size());
  seg.numeric[1] = false;
  for (const auto& s : r.segments) {
    for (int k = 0; k < 2; ++k) {
      const auto& m = k == 0 ? s.raw : s.estimate;
      std::vector<Cell> row{{k == 0 ? std::to_string(s.index + 1) + ". " + s.name : ""},
                            {k == 0 ? "raw T3" : "estimate"},
                            {std::to_string(m.count)}};
      for (const auto& def : estimator::metricTable())
        if (def.shown && def.name != "count")
          row.push_back({formatNumber(def.value(m), def.decimals)});
      seg.rows.push_back(std::move(row));
    }
  }
  seg.caption =
      "°C except R² and slope. A segment's R², slope and intercept say little when the "
      "reference barely moves in it (a soak).";
  d.blocks.push_back(seg);
}

/// The estimators re-computed on this record beside the live one.
void addComparison(Document& d, const TestReport& r) {
  if (r.comparison.size() <= 1) return;
  d.blocks.push_back(Heading{"Estimators on this record", 2});
  Table cmp;
  // The compact metrics of the table, whole test and settled.
  cmp.header = {"estimator", "how"};
  for (const char* part : {"", " settled"})
    for (const auto& def : estimator::metricTable())
      if (def.compact) cmp.header.push_back(std::string(def.label) + part);
  cmp.numeric = numericColumns(cmp.header.size());
  cmp.numeric[1] = false;
  for (const auto& c : r.comparison) {
    std::vector<Cell> row{{c.estimator}, {c.mode}};
    for (const auto* m : {&c.whole, &c.settled})
      for (const auto& def : estimator::metricTable())
        if (def.compact) row.push_back({formatNumber(def.value(*m), def.decimals)});
    cmp.rows.push_back(std::move(row));
  }
  cmp.caption = "°C. " + r.comparison_note + " The verdict judges the live estimate only.";
  d.blocks.push_back(cmp);
}

/// The paper's figures and the payload's own temperatures.
void addPlots(Document& d, const TestReport& r) {
  d.blocks.push_back(Heading{"Plots", 2});
  const double t0 = r.first_t_s, t1 = r.last_t_s > r.first_t_s ? r.last_t_s : r.first_t_s + 1;
  d.blocks.push_back(TimePlot{"Reference, raw T3 and estimate (as Fig. 8)",
                              "temperature (°C)",
                              "pressure (kPa)",
                              t0,
                              t1,
                              {{"T4 reference", &r.reference, Colour::kBlack},
                               {"raw T3 (surface)", &r.raw_t3, Colour::kBlue},
                               {"T4 estimate", &r.estimate, Colour::kRed},
                               {"pressure", &r.pressure, Colour::kGrey, true, true}},
                              r.events});
  d.blocks.push_back(TimePlot{
      "Error over time, e = T4 reference - value",
      "error (°C)",
      "",
      t0,
      t1,
      {{"raw T3", &r.error_raw, Colour::kBlue}, {"estimate", &r.error_estimate, Colour::kRed}},
      r.events,
      true});
  d.blocks.push_back(ScatterPlot{
      "Estimate against reference (as Fig. 9)", "T4 reference (°C)", "T4 estimate (°C)", &r.scatter,
      r.estimate_whole.slope, r.estimate_whole.intercept_c, r.estimate_whole.r2, r.scatter_cell_c});
  d.blocks.push_back(TimePlot{"Internal temperatures and heater power",
                              "temperature (°C)",
                              "heater (W)",
                              t0,
                              t1,
                              {{"T0 heater", &r.nodes[0], Colour::kOrange},
                               {"T1 mainboard", &r.nodes[1], Colour::kGreen},
                               {"T2 enclosed air", &r.nodes[2], Colour::kPurple},
                               {"T3 surface", &r.nodes[3], Colour::kBlue},
                               {"heater power", &r.heater, Colour::kTeal, true, true}},
                              r.events});
}

/// The events of the run.
void addEvents(Document& d, const TestReport& r) {
  d.blocks.push_back(Heading{"Events", 2});
  Table ev;
  ev.header = {"t (s)", "kind", "message"};
  ev.numeric = {true, false, false};
  for (const auto& e : r.events) {
    const auto style = eventStyle(e.kind);
    ev.rows.push_back({{formatNumber(e.t_s, 1)},
                       {e.kind, style == EventStyle::kAlarm ? Mark::kFail : Mark::kNone},
                       {e.message}});
  }
  ev.caption =
      "Time from the start of the run. On the plots: segment changes grey, alarms and "
      "faults red, operator actions orange.";
  d.blocks.push_back(ev);
}

}  // namespace

std::string formatNumber(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.starts_with("-") && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

Document testDocument(const TestReport& r) {
  const auto& h = r.header;
  Document d;
  const std::string test =
      "test " + std::to_string(h.test_index + 1) + " of " + std::to_string(h.test_count);
  d.title = "Acceptance report: " + h.campaign + ", " + test + " (" + h.test_name + ")";
  // On every page: which run of which bench, so that three chambers' "run 1 Test I" can be told
  // apart (issue #27).
  d.footer = h.campaign + " · " + h.test_name + " · run " + std::to_string(h.run_id) +
             (h.run_uuid.empty() ? "" : " · " + h.run_uuid) +
             (h.bench.empty() ? "" : " · bench " + h.bench);
  d.creator = h.software_version;
  // A chamber left without its confirmed safe state is what a reader must see first.
  if (const auto it = h.counts.find("safe_state_confirmed");
      it != h.counts.end() && it->second == 0.0) {
    d.blocks.push_back(Banner{"SAFE STATE NOT CONFIRMED",
                              "the run needed the chamber's safe state and the chamber never "
                              "confirmed it after every retry: check the chamber (" +
                                  h.reason + ")",
                              Mark::kFail});
  }
  d.blocks.push_back(Heading{d.title, 1});
  addRunFacts(d, r, test);
  d.blocks.push_back(Banner{upper(verdictName(r.verdict)), r.verdict_reason, markOf(r.verdict)});
  addLimits(d, r);
  addMetrics(d, r);
  addSegments(d, r);
  addComparison(d, r);
  d.blocks.push_back(PageBreak{});
  addPlots(d, r);
  addEvents(d, r);
  return d;
}

Document campaignDocument(const CampaignSummary& s) {
  const auto& h = s.header;
  Document d;
  d.title = "Campaign summary: " + h.campaign;
  d.footer = h.campaign + " · summary";
  d.creator = h.software_version;
  // A chamber left without its confirmed safe state is what a reader must see first.
  if (const auto it = h.counts.find("safe_state_confirmed");
      it != h.counts.end() && it->second == 0.0) {
    d.blocks.push_back(Banner{"SAFE STATE NOT CONFIRMED",
                              "the run needed the chamber's safe state and the chamber never "
                              "confirmed it after every retry: check the chamber (" +
                                  h.reason + ")",
                              Mark::kFail});
  }
  d.blocks.push_back(Heading{d.title, 1});
  d.blocks.push_back(KeyValues{{
      {"Campaign", h.campaign},
      {"Payload", h.payload_serial.empty() ? "-" : h.payload_serial},
      {"Chamber", h.chamber.empty() ? "-" : h.chamber},
      {"Operator", h.operator_name.empty() ? "-" : h.operator_name},
      {"Record", h.record},
      {"Software", h.software_version},
      {"Tests", std::to_string(s.tests.size()) + " of " + std::to_string(s.tests_in_campaign) +
                    " recorded (the latest run of each)"},
  }});
  std::string detail;
  int passed = 0;
  for (const auto& t : s.tests) passed += t.verdict == Verdict::kPass ? 1 : 0;
  detail = std::to_string(passed) + " of " + std::to_string(s.tests_in_campaign) + " tests passed";
  d.blocks.push_back(Banner{upper(verdictName(s.verdict)), detail, markOf(s.verdict)});

  d.blocks.push_back(Heading{"Errors over each whole test, e = T4 reference - value (Table 5)", 2});
  Table t;
  t.header = {""};
  for (const auto& col : s.tests) t.header.push_back("test " + std::to_string(col.test_index + 1));
  t.header.push_back("AVG");
  t.numeric = numericColumns(t.header.size());
  std::vector<Cell> names{{"test"}}, runs{{"run"}}, verdicts{{"verdict"}};
  for (const auto& col : s.tests) {
    names.push_back({col.test_name});
    runs.push_back({std::to_string(col.run_id) + " (" + col.state + ")"});
    verdicts.push_back({verdictName(col.verdict), markOf(col.verdict)});
  }
  names.push_back({""});
  runs.push_back({""});
  verdicts.push_back({verdictName(s.verdict), markOf(s.verdict)});
  t.rows = {names, runs, verdicts};
  std::vector<const estimator::ErrorMetrics*> raw, est;
  for (const auto& col : s.tests) {
    raw.push_back(&col.raw);
    est.push_back(&col.estimate);
  }
  raw.push_back(&s.raw_average);
  est.push_back(&s.estimate_average);
  metricRows(t, raw, "raw T3 ");
  metricRows(t, est, "estimate ");
  t.caption =
      "AVG is the mean of each metric over the tests (samples: their sum), as the paper's "
      "Table 5.";
  d.blocks.push_back(t);
  return d;
}

}  // namespace tvac::reports
