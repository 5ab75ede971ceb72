#pragma once
/// Error metrics of an estimate against a reference (paper eq. 23-24 and section 5).
///
///     e_z = T4_ref,z - estimate_z                                    (eq. 23)
///     MAX = max e,  MEAN = (1/l) sum e,  MIN = min e,  RMSE = sqrt((1/l) sum e^2)   (eq. 24)
///
/// plus the least-squares line estimate = slope * reference + intercept and its R² (the squared
/// correlation of estimate and reference). R² alone says little: a biased, lagging estimate can
/// score R² near 1; report it with the slope, the intercept and the RMSE.
/// Accumulation is streaming (Welford-style co-moments), so memory does not grow with the samples.

#include <cstddef>
#include <limits>
#include <map>
#include <string_view>
#include <vector>

namespace tvac::estimator {

struct ErrorMetrics {
  std::size_t count = 0;
  double max_c = std::numeric_limits<double>::quiet_NaN();
  double mean_c = std::numeric_limits<double>::quiet_NaN();
  double min_c = std::numeric_limits<double>::quiet_NaN();
  double rmse_c = std::numeric_limits<double>::quiet_NaN();
  double r2 = std::numeric_limits<double>::quiet_NaN();     ///< NaN if either side is constant
  double slope = std::numeric_limits<double>::quiet_NaN();  ///< estimate per reference kelvin
  double intercept_c = std::numeric_limits<double>::quiet_NaN();
};

/// Streaming accumulator for one (reference, estimate) series.
class ErrorAccumulator {
 public:
  void add(double reference_c, double estimate_c);
  ErrorMetrics result() const;
  std::size_t count() const { return n_; }

 private:
  std::size_t n_ = 0;
  double max_ = -std::numeric_limits<double>::infinity();
  double min_ = std::numeric_limits<double>::infinity();
  double sum_e_ = 0.0;
  double sum_e2_ = 0.0;
  double mean_ref_ = 0.0;
  double mean_est_ = 0.0;
  double m2_ref_ = 0.0;  // sum of squared deviations of the reference
  double m2_est_ = 0.0;
  double c_ref_est_ = 0.0;  // co-moment
};

/// Metrics of a whole test, per profile segment, and after a settling time.
struct TestMetrics {
  ErrorMetrics whole;
  std::map<int, ErrorMetrics> per_segment;  ///< by segment index
  ErrorMetrics settled;                     ///< samples with t >= t_first + settle_s
};

class TestMetricsAccumulator {
 public:
  explicit TestMetricsAccumulator(double settle_s = 0.0) : settle_s_(settle_s) {}
  void add(double t_s, int segment, double reference_c, double estimate_c);
  TestMetrics result() const;

 private:
  double settle_s_;
  bool started_ = false;
  double t0_s_ = 0.0;
  ErrorAccumulator whole_;
  ErrorAccumulator settled_;
  std::map<int, ErrorAccumulator> per_segment_;
};

/// Table 5's AVG column: the arithmetic mean of each metric over tests (count is summed).
ErrorMetrics averageOverTests(const std::vector<ErrorMetrics>& tests);

/// One metric as every place that lists metrics knows it: the campaign's limits, the record, the
/// JSON, PDF and HTML reports, the command line's tables. A new metric that follows from the
/// accumulated statistics is one row of metricTable() (docs/reports.md).
struct MetricDef {
  std::string_view name;   ///< "rmse_c": in limits, the record and JSON
  std::string_view label;  ///< "RMSE": a table row
  std::string_view unit;   ///< "°C", "" for a pure number
  int decimals = 2;        ///< in tables
  double (*value)(const ErrorMetrics&) = nullptr;
  bool shown = true;   ///< a row of the metrics tables and a key of the JSON metrics objects
  bool limit = false;  ///< acceptance limits may name it
  /// A column of the compact tables (the reports' estimator comparison, the review page).
  bool compact = false;
};

/// Every metric, in the order tables show them.
const std::vector<MetricDef>& metricTable();
/// The row of that name, or nullptr.
const MetricDef* findMetric(std::string_view name);
/// Adds a row (an extension, or a test's own metric); a name already there is refused
/// (std::invalid_argument). Call it before anything reads the table.
void registerMetric(const MetricDef& def);

}  // namespace tvac::estimator
