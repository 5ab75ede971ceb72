#pragma once
/// The offline campaign: each profile simulated on the payload twin into a log, and each log
/// replayed through the estimator. Until the live bench exists this is the main job.

#include <functional>
#include <string>
#include <vector>

#include "analysis/replay.h"
#include "estimator/io/model_file.h"
#include "profiles/chamber_profile.h"
#include "twin/twin.h"

namespace tvac::analysis {

/// Simulates one profile on the twin and writes its log to `log_path` (metadata: profile,
/// source, model, seed, mismatch, sample period, segment names). Returns the sample count.
std::size_t simulateToLog(const profiles::Profile& profile, const std::string& profile_source,
                          const estimator::ModelFile& model, const twin::TwinConfig& config,
                          const std::string& log_path);

struct OfflineOptions {
  std::vector<std::string> profiles = {"builtin:test1", "builtin:test2", "builtin:test3"};
  std::string out_dir = "out/offline";
  twin::TwinConfig twin;
  ReplayOptions replay;
};

/// Runs the campaign; `progress` hears one line per step. Logs go to out_dir/<stem>.csv and
/// estimate series to out_dir/<stem>-estimate.csv.
std::vector<ReplayResult> runOffline(const OfflineOptions& options,
                                     const estimator::ModelFile& model,
                                     const std::function<void(const std::string&)>& progress);

}  // namespace tvac::analysis
