#include "campaign/table5.h"

#include "common/number_text.h"

namespace tvac::campaign {

using estimator::ErrorMetrics;

void printMetricPairs(std::ostream& out, const std::vector<std::string>& groups,
                      const std::vector<std::pair<ErrorMetrics, ErrorMetrics>>& cols,
                      const std::string& raw_label) {
  constexpr std::size_t kLabel = 10, kCell = 10;
  out << padRight("", kLabel);
  for (const auto& g : groups) out << padLeft(g, 2 * kCell);
  out << "\n" << padRight("metric", kLabel);
  for (std::size_t i = 0; i < groups.size(); ++i)
    out << padLeft(raw_label, kCell) << padLeft("estimate", kCell);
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
      out << padLeft(fixedText(row->value(raw), row->decimals), kCell)
          << padLeft(fixedText(row->value(est), row->decimals), kCell);
    }
    out << "\n";
  }
}

void printCampaignTable(std::ostream& out, const std::vector<Table5Column>& tests) {
  std::vector<std::string> groups;
  std::vector<std::pair<ErrorMetrics, ErrorMetrics>> cols;
  std::vector<ErrorMetrics> raws, ests;
  for (const auto& t : tests) {
    groups.push_back(t.test_name);
    cols.emplace_back(t.raw, t.estimate);
    raws.push_back(t.raw);
    ests.push_back(t.estimate);
  }
  if (tests.size() > 1) {
    groups.push_back("AVG");
    cols.emplace_back(estimator::averageOverTests(raws), estimator::averageOverTests(ests));
  }
  out << "errors e = T4_ref - value, °C, over each whole test (as the paper's Table 5)\n";
  printMetricPairs(out, groups, cols, "raw T3");
}

}  // namespace tvac::campaign
