#include "reports/report_writer.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/input_error.h"
#include "reports/document.h"
#include "reports/render.h"
#include "reports/report_json.h"

namespace tvac::reports {
namespace {

namespace fs = std::filesystem;

std::string slug(const std::string& name) {
  std::string out;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u)) {
      out += static_cast<char>(std::tolower(u));
    } else if (!out.empty() && out.back() != '-') {
      out += '-';
    }
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out.empty() ? "test" : out;
}

void makeDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, 0, "", "cannot create the report folder: " + ec.message());
}

/// Writes through a temporary file renamed into place.
template <typename Write>
void atomically(const std::string& path, Write write) {
  const std::string tmp = path + ".part";
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw InputError(path, 0, "", "cannot move the report into place: " + ec.message());
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw InputError(path, 0, "", "writing the report failed");
}

std::vector<std::string> writeAll(const std::string& base, const Document& doc,
                                  const std::string& json, const Formats& formats) {
  std::vector<std::string> files;
  if (formats.json) {
    atomically(base + ".json", [&](const std::string& p) { writeText(p, json); });
    files.push_back(base + ".json");
  }
  if (formats.html) {
    atomically(base + ".html", [&](const std::string& p) { writeText(p, toHtml(doc)); });
    files.push_back(base + ".html");
  }
  if (formats.pdf) {
    atomically(base + ".pdf", [&](const std::string& p) {
      writePdf(doc, p);
      if (!fs::exists(p) || fs::file_size(p) == 0)
        throw InputError(base + ".pdf", 0, "", "the PDF could not be written");
    });
    files.push_back(base + ".pdf");
  }
  return files;
}

}  // namespace

std::vector<std::string> writeCalibrationReport(const CalibrationReport& report,
                                                const std::string& dir, const Formats& formats) {
  makeDir(dir);
  return writeAll((fs::path(dir) / "calibration").string(), calibrationDocument(report),
                  toJson(report), formats);
}

Formats parseFormats(const std::string& list) {
  Formats f{false, false, false};
  std::size_t start = 0;
  while (start <= list.size()) {
    const auto end = std::min(list.find(',', start), list.size());
    const std::string item = list.substr(start, end - start);
    if (item == "pdf") {
      f.pdf = true;
    } else if (item == "html") {
      f.html = true;
    } else if (item == "json") {
      f.json = true;
    } else {
      throw std::invalid_argument("unknown report format '" + item +
                                  "'; use pdf, html, json or a comma-separated list of them");
    }
    start = end + 1;
  }
  return f;
}

std::string defaultReportDir(const std::string& db_path) {
  const fs::path p(db_path);
  return (p.parent_path() / (p.stem().string() + "-reports")).string();
}

std::vector<std::string> writeTestReport(const std::string& db_path, std::int64_t run_id,
                                         const std::string& dir, const Formats& formats,
                                         const ReportOptions& options) {
  const TestReport report = loadTestReport(db_path, run_id, options);
  makeDir(dir);
  // report-[BENCH-]run-N-TEST[-UUID8]: the bench (where the campaign names one) and the first
  // eight digits of the run's UUID tell apart reports of several chambers in one folder.
  const auto& h = report.header;
  const std::string name = "report-" + (h.bench.empty() ? "" : slug(h.bench) + "-") + "run-" +
                           std::to_string(run_id) + "-" + slug(h.test_name) +
                           (h.run_uuid.size() >= 8 ? "-" + h.run_uuid.substr(0, 8) : "");
  const std::string base = (fs::path(dir) / name).string();
  return writeAll(base, testDocument(report), toJson(report), formats);
}

std::vector<std::string> writeCampaignReport(const std::string& db_path, const std::string& dir,
                                             const Formats& formats) {
  const CampaignSummary summary = loadCampaignSummary(db_path);
  makeDir(dir);
  return writeAll((fs::path(dir) / "campaign-summary").string(), campaignDocument(summary),
                  toJson(summary), formats);
}

RunReportHooks reportAsTestsEnd(const Formats& formats, const std::string& dir) {
  auto where = [dir](const std::string& db) { return dir.empty() ? defaultReportDir(db) : dir; };
  auto list = [](const std::vector<std::string>& files) {
    std::string s;
    for (const auto& f : files) s += (s.empty() ? "" : " ") + f;
    return s;
  };
  RunReportHooks hooks;
  hooks.after_test = [formats, where, list](const std::string& db, std::int64_t run,
                                            std::ostream& out) {
    out << "  report: " << list(writeTestReport(db, run, where(db), formats)) << "\n";
  };
  hooks.after_campaign = [formats, where, list](const std::string& db, std::ostream& out) {
    out << "summary: " << list(writeCampaignReport(db, where(db), formats)) << "\n";
  };
  return hooks;
}

}  // namespace tvac::reports
