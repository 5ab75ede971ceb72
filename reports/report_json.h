#pragma once
/// The machine-readable report: every number of the PDF and HTML reports, as JSON (schemas
/// tvac-report/1 and tvac-campaign-report/1 in docs/reports.md). Numbers are written in the
/// shortest form that reads back to the same double; NaN (no value) is null. The text has no
/// time of generation in it, so the same record gives the same bytes.

#include <string>

#include "reports/report_data.h"

namespace tvac::reports {

std::string toJson(const TestReport& report);
std::string toJson(const CampaignSummary& summary);

}  // namespace tvac::reports
