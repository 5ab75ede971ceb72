#include <QFontMetricsF>
#include <QGuiApplication>
#include <QPageLayout>
#include <QPainter>
#include <QPdfWriter>
#include <cstdlib>

#include "common/input_error.h"
#include "reports/plot_painter.h"
#include "reports/render.h"

namespace tvac::reports {
namespace {

constexpr int kDpi = 300;
constexpr double kUnit = kDpi / 96.0;  // device pixels per 1/96 inch

QFont font(double size, bool bold = false) {
  QFont f("DejaVu Sans");
  f.setPixelSize(static_cast<int>(std::lround(size * kUnit)));
  f.setBold(bold);
  // No ligatures: text copied from the PDF (a hash, "Configuration") stays plain ASCII.
  f.setStyleStrategy(QFont::PreferNoShaping);
  return f;
}

QString q(const std::string& s) { return QString::fromStdString(s); }

/// Lays the blocks out on A4 pages. Run twice: once to count the pages (draw = false), once to
/// draw them with "page i of N".
class Layout {
 public:
  Layout(QPdfWriter& writer, const Document& doc, int total_pages, bool draw)
      : writer_(writer), doc_(doc), total_(total_pages), draw_(draw) {
    const QRect r = writer.pageLayout().paintRectPixels(kDpi);
    page_ = QRectF(0, 0, r.width(), r.height());
    body_bottom_ = page_.bottom() - 22 * kUnit;
    if (draw_ && !painter_.begin(&writer_)) {
      throw std::runtime_error("cannot start painting the PDF");
    }
  }
  ~Layout() {
    if (draw_ && painter_.isActive()) painter_.end();
  }

  int run() {
    for (const auto& block : doc_.blocks) std::visit([this](const auto& b) { place(b); }, block);
    footer();
    return page_no_;
  }

 private:
  double width() const { return page_.width(); }
  double room() const { return body_bottom_ - y_; }

  void ensure(double height) {
    if (y_ > page_.top() && height > room()) newPage();
  }
  void newPage() {
    footer();
    if (draw_) writer_.newPage();
    ++page_no_;
    y_ = page_.top();
  }
  void footer() {
    if (!draw_) return;
    painter_.setFont(font(7.5));
    painter_.setPen(QColor(90, 90, 90));
    const QRectF r(page_.left(), page_.bottom() - 14 * kUnit, width(), 14 * kUnit);
    painter_.drawLine(QPointF(r.left(), r.top()), QPointF(r.right(), r.top()));
    painter_.drawText(r, Qt::AlignLeft | Qt::AlignBottom, q(doc_.footer));
    painter_.drawText(r, Qt::AlignRight | Qt::AlignBottom,
                      QString("page %1 of %2").arg(page_no_).arg(total_));
  }

  double textHeight(const QFont& f, const QString& text, double w) const {
    const QFontMetricsF fm(f, &writer_);
    return fm.boundingRect(QRectF(0, 0, w, 1e6), Qt::TextWordWrap, text).height();
  }
  double textWidth(const QFont& f, const QString& text) const {
    return QFontMetricsF(f, &writer_).horizontalAdvance(text);
  }

  void place(const Heading& h) {
    const QFont f = font(h.level == 1 ? 15 : 11.5, true);
    const double gap = (h.level == 1 ? 0 : 10) * kUnit;
    const double height = textHeight(f, q(h.text), width()) + 4 * kUnit;
    ensure(gap + height + 40 * kUnit);  // keep a heading with what follows
    if (y_ > page_.top()) y_ += gap;
    if (draw_) {
      painter_.setFont(f);
      painter_.setPen(Qt::black);
      painter_.drawText(QRectF(0, y_, width(), height), Qt::TextWordWrap, q(h.text));
    }
    y_ += height + 2 * kUnit;
  }

  void place(const Paragraph& para) {
    const QFont f = font(9);
    const double height = textHeight(f, q(para.text), width());
    ensure(height);
    if (draw_) {
      painter_.setFont(f);
      painter_.setPen(Qt::black);
      painter_.drawText(QRectF(0, y_, width(), height), Qt::TextWordWrap, q(para.text));
    }
    y_ += height + 4 * kUnit;
  }

  void place(const KeyValues& kv) {
    const QFont key = font(8.5, true), value = font(8.5);
    double key_w = 0;
    for (const auto& [k, v] : kv.items) key_w = std::max(key_w, textWidth(key, q(k)));
    key_w += 10 * kUnit;
    for (const auto& [k, v] : kv.items) {
      const double h = textHeight(value, q(v), width() - key_w) + 2.5 * kUnit;
      ensure(h);
      if (draw_) {
        painter_.setPen(Qt::black);
        painter_.setFont(key);
        painter_.drawText(QRectF(0, y_, key_w, h), Qt::AlignLeft | Qt::AlignTop, q(k));
        painter_.setFont(value);
        painter_.drawText(QRectF(key_w, y_, width() - key_w, h), Qt::TextWordWrap, q(v));
      }
      y_ += h;
    }
    y_ += 6 * kUnit;
  }

  void place(const Banner& b) {
    const double h = 40 * kUnit;
    ensure(h);
    if (draw_) {
      const QColor c = markColour(b.mark);
      QColor fill = c;
      fill.setAlpha(30);
      painter_.setPen(QPen(c, 1.5 * kUnit));
      painter_.setBrush(fill);
      painter_.drawRect(QRectF(0, y_, width(), h - 6 * kUnit));
      painter_.setBrush(Qt::NoBrush);
      painter_.setFont(font(16, true));
      painter_.drawText(QRectF(10 * kUnit, y_, 120 * kUnit, h - 6 * kUnit),
                        Qt::AlignLeft | Qt::AlignVCenter, q(b.text));
      painter_.setPen(Qt::black);
      painter_.setFont(font(9.5));
      painter_.drawText(QRectF(130 * kUnit, y_, width() - 140 * kUnit, h - 6 * kUnit),
                        Qt::AlignLeft | Qt::AlignVCenter | Qt::TextWordWrap, q(b.detail));
    }
    y_ += h + 4 * kUnit;
  }

  void place(const Table& t) {
    const QFont head = font(8, true), cell = font(8);
    const double pad = 4 * kUnit;
    const std::size_t cols = t.header.size();
    std::vector<double> w(cols, 0.0);
    for (std::size_t c = 0; c < cols; ++c) w[c] = textWidth(head, q(t.header[c]));
    for (const auto& row : t.rows) {
      for (std::size_t c = 0; c < cols && c < row.size(); ++c)
        w[c] = std::max(w[c], textWidth(cell, q(row[c].text)));
    }
    for (auto& x : w) x += 2 * pad;
    double total = 0;
    for (double x : w) total += x;
    if (total > width()) {
      // The widest text column takes what is left and wraps.
      std::size_t widest = 0;
      for (std::size_t c = 0; c < cols; ++c) {
        if (!t.numeric.empty() && t.numeric[c]) continue;
        if (w[c] > w[widest] || (!t.numeric.empty() && t.numeric[widest])) widest = c;
      }
      w[widest] = std::max(40 * kUnit, width() - (total - w[widest]));
    } else {
      // A table spans the page: a lone label column leaves the spare width to be shared; else
      // the widest text column (the message, the limit) takes it.
      std::vector<std::size_t> text_cols;
      for (std::size_t c = 0; c < cols; ++c)
        if (t.numeric.empty() || !t.numeric[c]) text_cols.push_back(c);
      if (text_cols.size() <= 1) {
        for (auto& x : w) x += (width() - total) / static_cast<double>(cols);
      } else {
        std::size_t widest = text_cols[0];
        for (auto c : text_cols)
          if (w[c] > w[widest]) widest = c;
        w[widest] += width() - total;
      }
    }
    double table_w = 0;
    for (double x : w) table_w += x;
    auto rowHeight = [&](const std::vector<Cell>& row, const QFont& f) {
      double h = 0;
      for (std::size_t c = 0; c < cols && c < row.size(); ++c)
        h = std::max(h, textHeight(f, q(row[c].text), w[c] - 2 * pad));
      return h + 2 * pad;
    };
    std::vector<Cell> header_cells;
    for (const auto& hd : t.header) header_cells.push_back({hd});
    const double header_h = rowHeight(header_cells, head);
    auto drawRow = [&](const std::vector<Cell>& row, const QFont& f, double h, bool is_header,
                       bool shade) {
      if (!draw_) return;
      if (is_header || shade) {
        painter_.setPen(Qt::NoPen);
        painter_.setBrush(is_header ? QColor(232, 236, 242) : QColor(247, 247, 247));
        painter_.drawRect(QRectF(0, y_, table_w, h));
        painter_.setBrush(Qt::NoBrush);
      }
      double x = 0;
      painter_.setFont(f);
      for (std::size_t c = 0; c < cols && c < row.size(); ++c) {
        const bool right = !t.numeric.empty() && t.numeric[c];
        painter_.setPen(row[c].mark == Mark::kNone ? QColor(Qt::black) : markColour(row[c].mark));
        if (row[c].mark != Mark::kNone) painter_.setFont(font(8, true));
        painter_.drawText(
            QRectF(x + pad, y_ + pad, w[c] - 2 * pad, h - 2 * pad),
            (right ? Qt::AlignRight : Qt::AlignLeft) | Qt::AlignTop | Qt::TextWordWrap,
            q(row[c].text));
        painter_.setFont(f);
        x += w[c];
      }
      painter_.setPen(QPen(QColor(200, 200, 200), 0.5 * kUnit));
      painter_.drawLine(QPointF(0, y_ + h), QPointF(x, y_ + h));
    };
    ensure(header_h + (t.rows.empty() ? 0 : rowHeight(t.rows[0], cell)));
    drawRow(header_cells, head, header_h, true, false);
    y_ += header_h;
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      const double h = rowHeight(t.rows[i], cell);
      if (h > room()) {
        newPage();
        drawRow(header_cells, head, header_h, true, false);  // the header again on a new page
        y_ += header_h;
      }
      drawRow(t.rows[i], cell, h, false, i % 2 == 1);
      y_ += h;
    }
    if (!t.caption.empty()) {
      const QFont f = font(7.5);
      const double h = textHeight(f, q(t.caption), width());
      ensure(h);
      if (draw_) {
        painter_.setFont(f);
        painter_.setPen(QColor(70, 70, 70));
        painter_.drawText(QRectF(0, y_ + 2 * kUnit, width(), h), Qt::TextWordWrap, q(t.caption));
      }
      y_ += h + 2 * kUnit;
    }
    y_ += 8 * kUnit;
  }

  void place(const TimePlot& plot) {
    const double h = width() * 0.44;
    ensure(h);
    if (draw_) paintTimePlot(painter_, QRectF(0, y_, width(), h), plot, kUnit);
    y_ += h + 8 * kUnit;
  }

  void place(const ScatterPlot& plot) {
    const double h = width() * 0.52;
    ensure(h);
    if (draw_) paintScatter(painter_, QRectF(0, y_, width(), h), plot, kUnit);
    y_ += h + 8 * kUnit;
  }

  void place(const PageBreak&) {
    if (y_ > page_.top()) newPage();
  }

  QPdfWriter& writer_;
  const Document& doc_;
  int total_;
  bool draw_;
  QPainter painter_;
  QRectF page_;
  double body_bottom_ = 0.0;
  double y_ = 0.0;
  int page_no_ = 1;
};

QtMessageHandler g_previous_handler = nullptr;

/// Drops Qt's note that XDG_RUNTIME_DIR is unset (normal for a headless report job; Qt then uses
/// a private folder of its own); every other message goes where it went before.
void quietHandler(QtMsgType type, const QMessageLogContext& context, const QString& message) {
  if (message.startsWith("QStandardPaths: XDG_RUNTIME_DIR not set")) return;
  if (g_previous_handler) g_previous_handler(type, context, message);
}

}  // namespace

void ensureGuiApplication() {
  if (QCoreApplication::instance()) {
    if (!qobject_cast<QGuiApplication*>(QCoreApplication::instance())) {
      throw std::runtime_error("reports need a QGuiApplication, and a QCoreApplication runs");
    }
    return;
  }
  // Reports are files: no display is needed or used, whatever DISPLAY says.
  qputenv("QT_QPA_PLATFORM", "offscreen");
  g_previous_handler = qInstallMessageHandler(quietHandler);
  static int argc = 1;
  static char name[] = "tvac-bench";
  static char* argv[] = {name, nullptr};
  static auto* app = new QGuiApplication(argc, argv);  // lives until the process ends
  (void)app;
}

int writePdf(const Document& doc, const std::string& path) {
  ensureGuiApplication();
  QPdfWriter writer(QString::fromStdString(path));
  writer.setResolution(kDpi);
  writer.setPageLayout(QPageLayout(QPageSize(QPageSize::A4), QPageLayout::Portrait,
                                   QMarginsF(16, 14, 16, 12), QPageLayout::Millimeter));
  writer.setTitle(q(doc.title));
  writer.setCreator(q(doc.creator));
  const int pages = Layout(writer, doc, 0, false).run();
  int drawn = 0;
  {
    Layout layout(writer, doc, pages, true);
    drawn = layout.run();
  }
  if (drawn != pages) {
    throw std::logic_error("PDF layout drew " + std::to_string(drawn) + " pages, counted " +
                           std::to_string(pages));
  }
  return pages;
}

}  // namespace tvac::reports
