#pragma once
/// Text and JSON views of replay results: the paper's Table 5 layout (MAX, MEAN, MIN, RMSE of
/// e = T4_ref - value for raw T3 and for the estimate), with R², slope and intercept added.

#include <ostream>
#include <string>
#include <vector>

#include "analysis/replay.h"

namespace tvac::analysis {

/// One test: whole test, after settling, and per segment.
void printTestTable(std::ostream& out, const ReplayResult& r, double settle_s);

/// Several tests side by side plus the AVG column, as Table 5 (campaign/table5.h).
void printCampaignTable(std::ostream& out, const std::vector<ReplayResult>& tests);

/// JSON with every number of the results (schema in docs/formats.md). NaN becomes null.
std::string replayJson(const std::vector<ReplayResult>& tests,
                       const estimator::EstimatorSettings& estimator, double settle_s);

}  // namespace tvac::analysis
