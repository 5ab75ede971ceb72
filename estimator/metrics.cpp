#include "estimator/metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/check.h"

namespace tvac::estimator {

void ErrorAccumulator::add(double reference_c, double estimate_c) {
  const double e = reference_c - estimate_c;
  ++n_;
  max_ = std::max(max_, e);
  min_ = std::min(min_, e);
  sum_e_ += e;
  sum_e2_ += e * e;
  const double n = static_cast<double>(n_);
  const double d_ref = reference_c - mean_ref_;
  const double d_est = estimate_c - mean_est_;
  mean_ref_ += d_ref / n;
  mean_est_ += d_est / n;
  m2_ref_ += d_ref * (reference_c - mean_ref_);
  m2_est_ += d_est * (estimate_c - mean_est_);
  c_ref_est_ += d_ref * (estimate_c - mean_est_);
}

ErrorMetrics ErrorAccumulator::result() const {
  ErrorMetrics m;
  m.count = n_;
  if (n_ == 0) return m;
  const double n = static_cast<double>(n_);
  m.max_c = max_;
  m.min_c = min_;
  m.mean_c = sum_e_ / n;
  m.rmse_c = std::sqrt(sum_e2_ / n);
  if (m2_ref_ > 0.0) {
    m.slope = c_ref_est_ / m2_ref_;
    m.intercept_c = mean_est_ - m.slope * mean_ref_;
    if (m2_est_ > 0.0) m.r2 = c_ref_est_ * c_ref_est_ / (m2_ref_ * m2_est_);
  }
  return m;
}

void TestMetricsAccumulator::add(double t_s, int segment, double reference_c, double estimate_c) {
  if (!started_) {
    t0_s_ = t_s;
    started_ = true;
  }
  whole_.add(reference_c, estimate_c);
  per_segment_[segment].add(reference_c, estimate_c);
  if (t_s >= t0_s_ + settle_s_) settled_.add(reference_c, estimate_c);
}

TestMetrics TestMetricsAccumulator::result() const {
  TestMetrics m;
  m.whole = whole_.result();
  m.settled = settled_.result();
  for (const auto& [segment, acc] : per_segment_) m.per_segment[segment] = acc.result();
  return m;
}

ErrorMetrics averageOverTests(const std::vector<ErrorMetrics>& tests) {
  ErrorMetrics avg;
  if (tests.empty()) return avg;
  double max = 0, mean = 0, min = 0, rmse = 0, r2 = 0, slope = 0, intercept = 0;
  for (const auto& t : tests) {
    avg.count += t.count;
    max += t.max_c;
    mean += t.mean_c;
    min += t.min_c;
    rmse += t.rmse_c;
    r2 += t.r2;
    slope += t.slope;
    intercept += t.intercept_c;
  }
  const double k = static_cast<double>(tests.size());
  avg.max_c = max / k;
  avg.mean_c = mean / k;
  avg.min_c = min / k;
  avg.rmse_c = rmse / k;
  avg.r2 = r2 / k;
  avg.slope = slope / k;
  avg.intercept_c = intercept / k;
  return avg;
}

namespace {

std::vector<MetricDef>& table() {
  static std::vector<MetricDef> kTable = {
      {"max_c", "MAX", "°C", 2, [](const ErrorMetrics& m) { return m.max_c; }},
      {"mean_c", "MEAN", "°C", 2, [](const ErrorMetrics& m) { return m.mean_c; }, true, false,
       true},
      {"min_c", "MIN", "°C", 2, [](const ErrorMetrics& m) { return m.min_c; }},
      {"rmse_c", "RMSE", "°C", 2, [](const ErrorMetrics& m) { return m.rmse_c; }, true, true, true},
      {"r2", "R²", "", 3, [](const ErrorMetrics& m) { return m.r2; }, true, true, true},
      {"slope", "slope", "", 3, [](const ErrorMetrics& m) { return m.slope; }, true, true, true},
      {"intercept_c", "intercept", "°C", 2, [](const ErrorMetrics& m) { return m.intercept_c; }},
      {"count", "samples", "", 0,
       [](const ErrorMetrics& m) { return static_cast<double>(m.count); }},
      // For limits only: magnitudes of the signed ones.
      {"mean_abs_c", "|MEAN|", "°C", 2, [](const ErrorMetrics& m) { return std::abs(m.mean_c); },
       false, true},
      {"max_abs_c", "max |e|", "°C", 2,
       [](const ErrorMetrics& m) { return std::max(std::abs(m.max_c), std::abs(m.min_c)); }, false,
       true},
      {"intercept_abs_c", "|intercept|", "°C", 2,
       [](const ErrorMetrics& m) { return std::abs(m.intercept_c); }, false, true},
  };
  return kTable;
}

}  // namespace

const std::vector<MetricDef>& metricTable() { return table(); }

const MetricDef* findMetric(std::string_view name) {
  for (const auto& d : table()) {
    if (d.name == name) return &d;
  }
  return nullptr;
}

void registerMetric(const MetricDef& def) {
  TVAC_CHECK(
      !findMetric(def.name) && def.value,
      "metric '" + std::string(def.name) + "' is already in the table, or has no value function");
  table().push_back(def);
}

}  // namespace tvac::estimator
