#pragma once
/// What an acceptance report says, computed from the campaign record alone (docs/reports.md).
/// Every number is recomputed from the recorded samples with the same streaming accumulators the
/// live run used, so the same record gives the same numbers to the last digit; the plot series
/// are min/max-decimated copies for drawing (the record itself is never thinned).
///
/// No Qt here: the JSON writer and the Qt renderers (PDF, HTML) both read these structures.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "campaign/limits.h"
#include "estimator/estimator.h"
#include "estimator/metrics.h"
#include "reports/decimate.h"

namespace tvac::reports {

struct ReportEvent {
  double t_s = 0.0;
  std::string kind, message;
};

struct RunHeader {
  std::string record;  ///< the database path
  std::string campaign, operator_name, payload_serial, chamber, notes;
  std::int64_t run_id = 0;
  std::string run_uuid;  ///< the run's identity across benches (record schema 5 on; "" before)
  std::string bench;     ///< the bench that ran it, where the campaign names one ([lab] bench)
  int test_index = 0;    ///< 0-based
  int test_count = 0;    ///< tests in the campaign
  std::string test_name, profile_spec;
  std::string state, reason;  ///< as recorded
  std::string started_utc, ended_utc, software_version;
  std::string config_sha256, model_sha256, profile_sha256;  ///< of the exact recorded texts
  estimator::EstimatorSettings estimator;
  std::string model_name;
  double settle_s = 0.0;
  /// What the run counted as it closed (record schema 6; empty before): frames expected,
  /// received, missing, lost while the bench lagged, samples judged, lag.
  std::map<std::string, double> counts;
};

enum class Verdict { kPass, kFail, kIncomplete };
const char* verdictName(Verdict v);  ///< "pass", "fail", "incomplete"

struct SegmentMetrics {
  int index = 0;
  std::string name;
  estimator::ErrorMetrics raw, estimate;
};

/// Another estimator run over the same recorded samples, for comparison with the live one.
struct EstimatorComparison {
  std::string estimator;  ///< physical, paper, kalman, rts
  std::string mode;       ///< "live" (recorded), "replay" (streamed again), "offline" (smoother)
  estimator::ErrorMetrics whole, settled;
};

struct TestReport {
  RunHeader header;
  std::size_t samples = 0;         ///< payload frames recorded
  std::size_t with_reference = 0;  ///< of which with a reference reading (the metrics' samples)
  double first_t_s = 0.0, last_t_s = 0.0;

  /// Errors e = T4_ref - value of the raw surface sensor T3 and of the estimate.
  estimator::ErrorMetrics raw_whole, estimate_whole, raw_settled, estimate_settled;
  std::vector<SegmentMetrics> segments;  ///< in profile order, those with samples

  std::vector<campaign::LimitResult> limits;
  /// "recorded" (as the run judged them when it closed) or "judged again" (a record from before
  /// limits were recorded: from the recorded campaign and these metrics).
  std::string limits_source = "recorded";
  Verdict verdict = Verdict::kIncomplete;
  std::string verdict_reason;
  /// How the metrics the live run wrote compare with this recomputation: "equal", "differ" (the
  /// record was altered, or written by a bench that computed differently) or "absent" (the run
  /// ended without writing them: a crash).
  std::string recorded_metrics = "absent";

  std::vector<ReportEvent> events;

  /// The live estimate, the Kalman filter replayed and the smoother over the same samples (the
  /// smoother for a record of any length: its memory grows like the square root of it).
  std::vector<EstimatorComparison> comparison;
  std::string comparison_note;

  // Plot series, decimated to about `plot_columns` columns each.
  Trace reference, raw_t3, estimate, pressure, error_raw, error_estimate, heater;
  std::array<Trace, 4> nodes;
  /// (reference, estimate) pairs thinned on a grid: at most one point per cell, the first one.
  std::vector<std::array<double, 2>> scatter;
  double scatter_cell_c = 0.0;
};

struct ReportOptions {
  bool compare_estimators = true;
  int plot_columns = 1200;        ///< decimation target of the time plots
  double scatter_cell_c = 0.125;  ///< grid cell of the scatter thinning, °C
};

/// Reads one run. Throws InputError naming the database (or the run that is not there).
TestReport loadTestReport(const std::string& db_path, std::int64_t run_id,
                          const ReportOptions& options = {});

/// One column of the campaign summary (Table 5).
struct SummaryColumn {
  std::int64_t run_id = 0;
  int test_index = 0;
  std::string test_name, state;
  Verdict verdict = Verdict::kIncomplete;
  estimator::ErrorMetrics raw, estimate;  ///< whole test
};

struct CampaignSummary {
  RunHeader header;  ///< campaign fields, and the last run's software version and dates
  std::vector<SummaryColumn> tests;
  estimator::ErrorMetrics raw_average, estimate_average;  ///< Table 5's AVG
  Verdict verdict = Verdict::kIncomplete;  ///< pass only when every test of the campaign passed
  int tests_in_campaign = 0;
};

/// The latest run of each test of the campaign, in test order.
CampaignSummary loadCampaignSummary(const std::string& db_path);

/// The latest run of each test index, in test order.
std::vector<std::int64_t> latestRunPerTest(const std::string& db_path);

/// SHA-256 of a text as 64 lowercase hex digits.
std::string sha256Hex(const std::string& text);

}  // namespace tvac::reports
