#include "analysis/tables.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "campaign/table5.h"
#include "common/number_text.h"

namespace tvac::analysis {
namespace {

using estimator::ErrorMetrics;

void jsonNumber(std::ostringstream& o, double v) {
  if (!std::isfinite(v)) {
    o << "null";
    return;
  }
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  o << buf;
}

void jsonString(std::ostringstream& o, const std::string& s) {
  o << '"';
  for (char c : s) {
    switch (c) {
      case '"':
        o << "\\\"";
        break;
      case '\\':
        o << "\\\\";
        break;
      case '\n':
        o << "\\n";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          o << buf;
        } else {
          o << c;
        }
    }
  }
  o << '"';
}

void jsonMetrics(std::ostringstream& o, const ErrorMetrics& m) {
  o << "{\"count\":" << m.count;
  for (const auto& def : estimator::metricTable()) {
    if (!def.shown || def.name == "count") continue;
    o << ",\"" << def.name << "\":";
    jsonNumber(o, def.value(m));
  }
  o << "}";
}

void jsonTestMetrics(std::ostringstream& o, const estimator::TestMetrics& m,
                     const std::map<int, std::string>& names) {
  o << "{\"whole\":";
  jsonMetrics(o, m.whole);
  o << ",\"settled\":";
  jsonMetrics(o, m.settled);
  o << ",\"segments\":[";
  bool first = true;
  for (const auto& [index, metrics] : m.per_segment) {
    if (!first) o << ",";
    first = false;
    o << "{\"index\":" << index << ",\"name\":";
    auto it = names.find(index);
    jsonString(o, it == names.end() ? "" : it->second);
    o << ",\"metrics\":";
    jsonMetrics(o, metrics);
    o << "}";
  }
  o << "]}";
}

}  // namespace

void printCampaignTable(std::ostream& out, const std::vector<ReplayResult>& tests) {
  std::vector<campaign::Table5Column> columns;
  for (const auto& t : tests) columns.push_back({t.test_name, t.raw.whole, t.estimate.whole});
  campaign::printCampaignTable(out, columns);
}

void printTestTable(std::ostream& out, const ReplayResult& r, double settle_s) {
  // What was read and how its time was taken: "1800 rows, 36 repeated rows dropped, steps
  // 0.70-1.31 s".
  out << r.test_name << ": " << r.samples << " rows";
  if (r.repeated_rows > 0) out << ", " << r.repeated_rows << " repeated rows dropped";
  if (r.period_forced) {
    out << ", every step taken as " << fixedText(r.period_s, 3) << " s (--period)";
  } else if (r.max_step_s - r.min_step_s <= 1e-3 * r.max_step_s) {
    out << ", every " << fixedText(r.max_step_s, 3) << " s";
  } else {
    out << ", steps " << fixedText(r.min_step_s, 2) << "-" << fixedText(r.max_step_s, 2) << " s";
  }
  out << ", over " << fixedText(r.duration_s, 0) << " s (" << r.log_path << ")\n";
  if (r.missing_samples > 0 || r.missing_values > 0) {
    out << "missing: " << r.missing_samples << " sample(s) not in the log, " << r.missing_values
        << " with a missing node temperature or heater power (estimated through, as live)\n";
  }
  if (!r.events.empty()) {
    out << "estimator events (" << r.events.size() << "):\n";
    for (const auto& [t, text] : r.events)
      out << "  t = " << fixedText(t, 1) << " s: " << text << "\n";
  }
  out << "errors e = T4_ref - value, °C\n";
  campaign::printMetricPairs(out, {"whole test", "after " + fixedText(settle_s, 0) + " s"},
                             {{r.raw.whole, r.estimate.whole}, {r.raw.settled, r.estimate.settled}},
                             "raw " + std::string(r.raw_node == "surface" ? "T3" : r.raw_node));
  out << "\nper segment: RMSE raw / estimate, MEAN raw / estimate, °C\n";
  for (const auto& [index, est] : r.estimate.per_segment) {
    const auto& raw = r.raw.per_segment.at(index);
    auto it = r.segment_names.find(index);
    const std::string name =
        std::to_string(index) + " " + (it == r.segment_names.end() ? "" : it->second);
    out << "  " << padRight(name, 20) << padLeft(fixedText(raw.rmse_c, 2), 8) << " / "
        << padRight(fixedText(est.rmse_c, 2), 8) << padLeft(fixedText(raw.mean_c, 2), 8) << " / "
        << padRight(fixedText(est.mean_c, 2), 8) << " (" << est.count << " samples)\n";
  }
}

std::string replayJson(const std::vector<ReplayResult>& tests,
                       const estimator::EstimatorSettings& estimator, double settle_s) {
  std::ostringstream o;
  o << "{\"schema\":\"tvac-metrics/1\",\"error_definition\":\"T4_ref - value\",\"estimator\":{";
  o << "\"name\":";
  jsonString(o, estimator.name);
  o << ",\"gain_w_per_k_s\":[";
  for (Eigen::Index i = 0; i < estimator.gain_w_per_k_s.size(); ++i) {
    if (i) o << ",";
    jsonNumber(o, estimator.gain_w_per_k_s[i]);
  }
  o << "]";
  o << "},\"settle_s\":";
  jsonNumber(o, settle_s);
  o << ",\"tests\":[";
  std::vector<ErrorMetrics> raws, ests;
  for (std::size_t i = 0; i < tests.size(); ++i) {
    const auto& t = tests[i];
    if (i) o << ",";
    o << "{\"name\":";
    jsonString(o, t.test_name);
    o << ",\"log\":";
    jsonString(o, t.log_path);
    o << ",\"samples\":" << t.samples << ",\"missing_samples\":" << t.missing_samples
      << ",\"missing_values\":" << t.missing_values << ",\"repeated_rows\":" << t.repeated_rows
      << ",\"period_s\":";
    jsonNumber(o, t.period_s);
    o << ",\"period_forced\":" << (t.period_forced ? "true" : "false") << ",\"min_step_s\":";
    jsonNumber(o, t.min_step_s);
    o << ",\"max_step_s\":";
    jsonNumber(o, t.max_step_s);
    o << ",\"duration_s\":";
    jsonNumber(o, t.duration_s);
    o << ",\"raw_node\":";
    jsonString(o, t.raw_node);
    o << ",\"events\":[";
    for (std::size_t k = 0; k < t.events.size(); ++k) {
      o << (k ? "," : "") << "{\"t_s\":";
      jsonNumber(o, t.events[k].first);
      o << ",\"text\":";
      jsonString(o, t.events[k].second);
      o << "}";
    }
    o << "]";
    o << ",\"raw\":";
    jsonTestMetrics(o, t.raw, t.segment_names);
    o << ",\"estimate\":";
    jsonTestMetrics(o, t.estimate, t.segment_names);
    o << "}";
    raws.push_back(t.raw.whole);
    ests.push_back(t.estimate.whole);
  }
  o << "],\"average\":{\"raw\":";
  jsonMetrics(o, estimator::averageOverTests(raws));
  o << ",\"estimate\":";
  jsonMetrics(o, estimator::averageOverTests(ests));
  o << "}}\n";
  return o.str();
}

}  // namespace tvac::analysis
