#pragma once
/// Identification and tuning data (estimator/identify) from what the bench writes: a sample log
/// (tvac-log CSV) or recorded runs of a campaign record. Its own small target, so the bench's
/// core does not link the solvers.

#include <stdexcept>
#include <string>
#include <vector>

#include "identify/identify.h"

namespace tvac::analysis {

/// A data spec whose run part is not a run id ("RECORD.db:x"): the user's typing, not the file.
class RunSpecError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A log (run_id 0) or run `run_id` of a record: evenly spaced from the first sample with a
/// reference reading; the period is the median spacing of the payload's frames.
estimator::IdentificationRun identificationRun(const std::string& source, long run_id, int nodes);

/// "LOG", "CAMPAIGN.db" (every run) or "CAMPAIGN.db:3" (run 3). Throws RunSpecError for a bad run
/// number, InputError for a missing file.
std::vector<estimator::IdentificationRun> identificationRuns(const std::string& spec, int nodes);

}  // namespace tvac::analysis
