#include <QBuffer>
#include <QPainter>
#include <QSvgGenerator>
#include <sstream>

#include "reports/plot_painter.h"
#include "reports/render.h"

namespace tvac::reports {
namespace {

std::string escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

const char* markClass(Mark m) {
  switch (m) {
    case Mark::kPass:
      return "pass";
    case Mark::kFail:
      return "fail";
    case Mark::kIncomplete:
      return "incomplete";
    case Mark::kNone:
      break;
  }
  return "";
}

/// One plot as an inline <svg> element, drawn by the same painter code as the PDF's.
template <typename Plot, typename Paint>
std::string svg(const Plot& plot, int width, int height, Paint paint) {
  QBuffer buffer;
  buffer.open(QIODevice::WriteOnly);
  QSvgGenerator gen;
  gen.setOutputDevice(&buffer);
  gen.setSize(QSize(width, height));
  gen.setViewBox(QRect(0, 0, width, height));
  gen.setResolution(96);
  gen.setTitle(QString::fromStdString(plot.title));
  {
    QPainter p(&gen);
    paint(p, QRectF(0, 0, width, height), plot, 1.0);
  }
  std::string text = buffer.data().toStdString();
  // Inline SVG in HTML takes the element alone: drop the XML declaration.
  if (auto at = text.find("<svg"); at != std::string::npos) text.erase(0, at);
  return text;
}

class HtmlWriter {
 public:
  explicit HtmlWriter(std::ostringstream& out) : o_(out) {}
  void operator()(const Heading& h) {
    const char* tag = h.level == 1 ? "h1" : "h2";
    o_ << "<" << tag << ">" << escape(h.text) << "</" << tag << ">\n";
  }
  void operator()(const Paragraph& p) { o_ << "<p>" << escape(p.text) << "</p>\n"; }
  void operator()(const KeyValues& kv) {
    o_ << "<table class=\"kv\">\n";
    for (const auto& [k, v] : kv.items) {
      o_ << "<tr><th>" << escape(k) << "</th><td>" << escape(v) << "</td></tr>\n";
    }
    o_ << "</table>\n";
  }
  void operator()(const Banner& b) {
    o_ << "<div class=\"banner " << markClass(b.mark) << "\"><span class=\"verdict\">"
       << escape(b.text) << "</span> " << escape(b.detail) << "</div>\n";
  }
  void operator()(const Table& t) {
    o_ << "<table class=\"data\">\n<thead><tr>";
    for (std::size_t c = 0; c < t.header.size(); ++c) {
      const bool num = c < t.numeric.size() && t.numeric[c];
      o_ << (num ? "<th class=\"num\">" : "<th>") << escape(t.header[c]) << "</th>";
    }
    o_ << "</tr></thead>\n<tbody>\n";
    for (const auto& row : t.rows) {
      o_ << "<tr>";
      for (std::size_t c = 0; c < row.size(); ++c) {
        std::string cls = markClass(row[c].mark);
        if (c < t.numeric.size() && t.numeric[c]) cls += cls.empty() ? "num" : " num";
        o_ << "<td" << (cls.empty() ? "" : " class=\"" + cls + "\"") << ">" << escape(row[c].text)
           << "</td>";
      }
      o_ << "</tr>\n";
    }
    o_ << "</tbody></table>\n";
    if (!t.caption.empty()) o_ << "<p class=\"caption\">" << escape(t.caption) << "</p>\n";
  }
  void operator()(const TimePlot& p) {
    o_ << "<figure>" << svg(p, 960, 420, paintTimePlot) << "</figure>\n";
  }
  void operator()(const ScatterPlot& p) {
    o_ << "<figure>" << svg(p, 960, 500, paintScatter) << "</figure>\n";
  }
  void operator()(const PageBreak&) {}

 private:
  std::ostringstream& o_;
};

constexpr const char* kStyle = R"css(
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 14px; max-width: 1000px;
       margin: 24px auto; padding: 0 16px; color: #111; }
h1 { font-size: 22px; } h2 { font-size: 17px; margin-top: 28px; }
table { border-collapse: collapse; margin: 8px 0; }
table.data { width: 100%; }
table.data th { background: #e8ecf2; text-align: left; }
table.data th, table.data td { padding: 4px 8px; border-bottom: 1px solid #ccc; vertical-align: top; }
table.data tbody tr:nth-child(even) { background: #f7f7f7; }
table.kv th { text-align: left; padding: 2px 16px 2px 0; vertical-align: top; white-space: nowrap; }
table.kv td { padding: 2px 0; word-break: break-all; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: #1b7837; font-weight: bold; } .fail { color: #be1e1e; font-weight: bold; }
.incomplete { color: #c86e00; font-weight: bold; }
.banner { border: 2px solid; padding: 12px 16px; margin: 16px 0; font-weight: normal; }
.banner.pass { background: #e9f3ec; } .banner.fail { background: #f8e7e7; }
.banner.incomplete { background: #faf0e2; }
.banner .verdict { font-size: 24px; font-weight: bold; margin-right: 16px; }
.caption { font-size: 12px; color: #444; }
figure { margin: 16px 0; } figure svg { width: 100%; height: auto; }
@media print { figure { break-inside: avoid; } }
)css";

}  // namespace

std::string toHtml(const Document& doc) {
  ensureGuiApplication();
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"generator\" content=\"" << escape(doc.creator) << "\">\n"
    << "<title>" << escape(doc.title) << "</title>\n<style>" << kStyle << "</style>\n"
    << "</head>\n<body>\n";
  HtmlWriter w(o);
  for (const auto& b : doc.blocks) std::visit(w, b);
  o << "<footer class=\"caption\">" << escape(doc.footer) << "</footer>\n</body>\n</html>\n";
  return o.str();
}

}  // namespace tvac::reports
