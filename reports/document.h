#pragma once
/// A report as a sequence of format-neutral blocks (headings, key/value lists, tables, plots).
/// The PDF and the HTML writers both render the same Document, so they say the same thing; the
/// JSON writer reads the report data directly. No Qt here.

#include <array>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "common/event_kinds.h"
#include "reports/report_data.h"

namespace tvac::reports {

enum class Mark { kNone, kPass, kFail, kIncomplete };

struct Cell {
  std::string text;
  Mark mark = Mark::kNone;
};

struct Heading {
  std::string text;
  int level = 1;  ///< 1 section, 2 subsection
};

struct Paragraph {
  std::string text;
};

struct KeyValues {
  std::vector<std::pair<std::string, std::string>> items;
};

/// The verdict, large.
struct Banner {
  std::string text, detail;
  Mark mark = Mark::kNone;
};

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<Cell>> rows;
  std::vector<bool> numeric;  ///< per column: right-aligned
  std::string caption;
};

enum class Colour { kBlack, kBlue, kRed, kGreen, kOrange, kPurple, kGrey, kTeal };

struct Series {
  std::string name;
  const Trace* trace = nullptr;  ///< owned by the TestReport the document was built from
  Colour colour = Colour::kBlack;
  bool right_axis = false;
  bool dashed = false;
};

struct TimePlot {
  std::string title, left_label, right_label;
  double t0_s = 0.0, t1_s = 1.0;
  std::vector<Series> series;
  std::vector<ReportEvent> events;  ///< marked on the time axis
  bool zero_line = false;           ///< a line at 0 on the left axis (error plots)
};

struct ScatterPlot {
  std::string title, x_label, y_label;
  const std::vector<std::array<double, 2>>* points = nullptr;
  double slope = 0.0, intercept = 0.0, r2 = 0.0;
  double cell_c = 0.0;  ///< the thinning grid of the points
};

struct PageBreak {};

using Block =
    std::variant<Heading, Paragraph, KeyValues, Banner, Table, TimePlot, ScatterPlot, PageBreak>;

struct Document {
  std::string title;   ///< the document's title (PDF metadata, HTML <title>)
  std::string footer;  ///< on every PDF page, beside the page number
  std::string creator;
  std::vector<Block> blocks;
};

/// The test report: header, verdict, Table-5-style metrics, plots, events.
Document testDocument(const TestReport& report);

/// The campaign summary: one column per test and the AVG column, as Table 5.
Document campaignDocument(const CampaignSummary& summary);

/// Numbers as the documents show them: fixed decimals, "-" for no value.
std::string formatNumber(double v, int decimals);

/// Which event kinds are marked on the time axis, and how: the one table of event kinds.
using tvac::EventStyle;
using tvac::eventStyle;

}  // namespace tvac::reports
