#include "bench/tables.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/number_text.h"

namespace tvac::bench {
namespace {

using estimator::ErrorMetrics;

std::string pad(const std::string& s, std::size_t width) {
  // Width counted in code points, so "R²" lines up.
  std::size_t cps = 0;
  for (unsigned char c : s) cps += (c & 0xC0) != 0x80;
  return cps >= width ? s : std::string(width - cps, ' ') + s;
}

std::string padRight(const std::string& s, std::size_t width) {
  std::size_t cps = 0;
  for (unsigned char c : s) cps += (c & 0xC0) != 0x80;
  return cps >= width ? s : s + std::string(width - cps, ' ');
}

void printPairTable(std::ostream& out, const std::vector<std::string>& groups,
                    const std::vector<std::pair<ErrorMetrics, ErrorMetrics>>& cols,
                    const std::string& raw_label) {
  constexpr std::size_t kLabel = 10, kCell = 10;
  out << padRight("", kLabel);
  for (const auto& g : groups) out << pad(g, 2 * kCell);
  out << "\n" << padRight("metric", kLabel);
  for (std::size_t i = 0; i < groups.size(); ++i)
    out << pad(raw_label, kCell) << pad("estimate", kCell);
  out << "\n";
  // The metric table's rows, the sample count last.
  std::vector<const estimator::MetricDef*> rows;
  for (const auto& def : estimator::metricTable()) {
    if (def.shown && def.name != "count") rows.push_back(&def);
  }
  rows.push_back(estimator::findMetric("count"));
  for (const auto* row : rows) {
    out << padRight(std::string(row->label), kLabel);
    for (const auto& [raw, est] : cols) {
      out << pad(fixedText(row->value(raw), row->decimals), kCell)
          << pad(fixedText(row->value(est), row->decimals), kCell);
    }
    out << "\n";
  }
}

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

void printTestTable(std::ostream& out, const ReplayResult& r, double settle_s) {
  out << r.test_name << ": " << r.samples << " samples every " << fixedText(r.period_s, 3)
      << " s over " << fixedText(r.duration_s, 0) << " s (" << r.log_path << ")\n";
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
  printPairTable(out, {"whole test", "after " + fixedText(settle_s, 0) + " s"},
                 {{r.raw.whole, r.estimate.whole}, {r.raw.settled, r.estimate.settled}},
                 "raw " + std::string(r.raw_node == "surface" ? "T3" : r.raw_node));
  out << "\nper segment: RMSE raw / estimate, MEAN raw / estimate, °C\n";
  for (const auto& [index, est] : r.estimate.per_segment) {
    const auto& raw = r.raw.per_segment.at(index);
    auto it = r.segment_names.find(index);
    const std::string name =
        std::to_string(index) + " " + (it == r.segment_names.end() ? "" : it->second);
    out << "  " << padRight(name, 20) << pad(fixedText(raw.rmse_c, 2), 8) << " / "
        << padRight(fixedText(est.rmse_c, 2), 8) << pad(fixedText(raw.mean_c, 2), 8) << " / "
        << padRight(fixedText(est.mean_c, 2), 8) << " (" << est.count << " samples)\n";
  }
}

void printCampaignTable(std::ostream& out, const std::vector<ReplayResult>& tests) {
  std::vector<std::string> groups;
  std::vector<std::pair<ErrorMetrics, ErrorMetrics>> cols;
  std::vector<ErrorMetrics> raws, ests;
  for (const auto& t : tests) {
    groups.push_back(t.test_name);
    cols.emplace_back(t.raw.whole, t.estimate.whole);
    raws.push_back(t.raw.whole);
    ests.push_back(t.estimate.whole);
  }
  if (tests.size() > 1) {
    groups.push_back("AVG");
    cols.emplace_back(estimator::averageOverTests(raws), estimator::averageOverTests(ests));
  }
  out << "errors e = T4_ref - value, °C, over each whole test (as the paper's Table 5)\n";
  printPairTable(out, groups, cols, "raw T3");
}

std::string toJson(const std::vector<ReplayResult>& tests,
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
      << ",\"missing_values\":" << t.missing_values << ",\"period_s\":";
    jsonNumber(o, t.period_s);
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

}  // namespace tvac::bench
