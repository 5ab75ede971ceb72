#pragma once
/// Writes acceptance reports to files: per test (report-run-N-NAME.{pdf,html,json}) and the
/// campaign summary (campaign-summary.{pdf,html,json}). Each file is written beside its final
/// name and renamed into place, so a crash never leaves half a report under the real name.

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "reports/calibration_report.h"
#include "reports/report_data.h"

namespace tvac::reports {

struct Formats {
  bool pdf = true, html = true, json = true;
};

/// "pdf,html,json" or any subset; throws std::invalid_argument naming an unknown format.
Formats parseFormats(const std::string& list);

/// Where reports go by default: next to the record, `out/campaign.db` -> `out/campaign-reports`.
std::string defaultReportDir(const std::string& db_path);

/// Writes one run's report; returns the files written. Throws InputError.
std::vector<std::string> writeTestReport(const std::string& db_path, std::int64_t run_id,
                                         const std::string& dir, const Formats& formats,
                                         const ReportOptions& options = {});

/// Writes the campaign summary (the latest run of each test); returns the files written.
std::vector<std::string> writeCampaignReport(const std::string& db_path, const std::string& dir,
                                             const Formats& formats);

/// Writes the calibration report as DIR/calibration.{json,html,pdf}; returns the files written.
std::vector<std::string> writeCalibrationReport(const CalibrationReport& report,
                                                const std::string& dir, const Formats& formats);

/// What a run calls to write its reports as it goes (bench::RunOptions::after_test and
/// after_campaign take them): each test's report when its run closes, the summary at the end,
/// into `dir` (empty: defaultReportDir of the record); the files written are listed on the run's
/// output. Used by `tvac-bench run` and the GUI's Run tab.
struct RunReportHooks {
  std::function<void(const std::string& db, std::int64_t run_id, std::ostream& out)> after_test;
  std::function<void(const std::string& db, std::ostream& out)> after_campaign;
};
RunReportHooks reportAsTestsEnd(const Formats& formats, const std::string& dir = "");

}  // namespace tvac::reports
