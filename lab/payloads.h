#pragma once
/// The JSON payloads of the lab's topics (docs/lab.md, "Payloads"), version 1. Numbers are
/// written in the shortest form that reads back to the same double; NaN ("no value") is null.

#include <string>
#include <utility>
#include <vector>

#include "record/types.h"

namespace tvac::lab {

/// tvac/v1/<bench>/status (retained).
struct StatusInfo {
  std::string state;  ///< idle, running, paused, aborted, finished, offline
  std::string campaign, payload_serial, test, segment, run_uuid;
  int test_index = -1, test_count = 0;  ///< test_index 0-based, -1: none
  int tests_done = -1;                  ///< tests with a verdict so far (-1: not said)
  std::string campaign_verdict;         ///< finished: the campaign's verdict
  int tests_passed = -1;                ///< finished: how many passed
};
std::string statusJson(const std::string& bench, const StatusInfo& s);

/// .../run/<uuid>/sample: the aligned sample and every estimate, by label (the primary first).
std::string sampleJson(const record::Sample& s, const std::string& segment_name,
                       const std::string& primary_label,
                       const std::vector<std::pair<std::string, double>>& companions);

/// .../run/<uuid>/event
std::string eventJson(int test_index, double t_s, const std::string& kind,
                      const std::string& message);

/// .../run/<uuid>/progress (1 Hz)
struct ProgressInfo {
  int test_index = 0;
  std::string test, segment, state;
  double elapsed_s = 0, remaining_s = 0, reference_c = 0, estimate_c = 0, rmse_c = 0;
  std::size_t samples = 0;
};
std::string progressJson(const ProgressInfo& p);

/// .../run/<uuid>/verdict (retained)
struct VerdictInfo {
  int test_index = 0;
  std::string run_uuid, test, state, reason;
  std::size_t samples = 0;
  double rmse_c = 0, settled_rmse_c = 0;
  struct Limit {
    std::string description;
    double value = 0;
    bool passed = false;
  };
  std::vector<Limit> limits;
};
std::string verdictJson(const VerdictInfo& v);

/// A JSON string literal of `s` (quotes included).
std::string jsonString(const std::string& s);
/// A JSON number (shortest round-trip form), or null for NaN and infinities.
std::string jsonNumber(double v);

}  // namespace tvac::lab
