#pragma once
/// The paper's Table 5 as text (MAX, MEAN, MIN, RMSE of e = T4_ref - value for the raw surface
/// reading and for the estimate, with R², slope and intercept added): the end of a live campaign
/// run and of the offline one print it alike.

#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "estimator/metrics.h"

namespace tvac::campaign {

/// One test's column pair: the raw reading's and the estimate's errors over the whole test.
struct Table5Column {
  std::string test_name;
  estimator::ErrorMetrics raw, estimate;
};

/// Several tests side by side plus the AVG column (the mean over the tests), as Table 5.
void printCampaignTable(std::ostream& out, const std::vector<Table5Column>& tests);

/// The metric table's rows (estimator/metrics.h) for column pairs (raw, estimate) under
/// `groups`, the raw columns headed `raw_label`.
void printMetricPairs(
    std::ostream& out, const std::vector<std::string>& groups,
    const std::vector<std::pair<estimator::ErrorMetrics, estimator::ErrorMetrics>>& cols,
    const std::string& raw_label);

}  // namespace tvac::campaign
