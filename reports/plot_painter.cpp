#include "reports/plot_painter.h"

#include <QFontMetricsF>
#include <QPainterPath>
#include <algorithm>
#include <cmath>
#include <limits>

namespace tvac::reports {
namespace {

QFont font(double unit, double size, bool bold = false) {
  QFont f("DejaVu Sans");
  f.setPixelSize(std::max(1, static_cast<int>(std::lround(size * unit))));
  f.setBold(bold);
  // No ligatures: text copied from the PDF (a hash, "Configuration") stays plain ASCII.
  f.setStyleStrategy(QFont::PreferNoShaping);
  return f;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
  /// A little air around the data, and a non-zero span.
  Range padded() const {
    if (empty()) return {0.0, 1.0};
    const double span = hi - lo;
    const double pad = span > 0 ? 0.05 * span : std::max(1.0, std::abs(lo) * 0.05);
    return {lo - pad, hi + pad};
  }
};

std::string tickLabel(double v, double step) {
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return formatNumber(v, std::min(decimals, 6));
}

/// Time axis unit: seconds for short tests, minutes, hours for long records.
std::pair<double, const char*> timeUnit(double span_s) {
  if (span_s <= 2400.0) return {1.0, "time (s)"};
  if (span_s <= 4 * 3600.0) return {60.0, "time (min)"};
  return {3600.0, "time (h)"};
}

void drawPolyline(QPainter& p, const Trace& trace,
                  const std::function<QPointF(double, double)>& at) {
  QPainterPath path;
  bool open = false;
  for (std::size_t i = 0; i < trace.t.size(); ++i) {
    if (!std::isfinite(trace.v[i])) {
      open = false;
      continue;
    }
    const QPointF pt = at(trace.t[i], trace.v[i]);
    if (open) {
      path.lineTo(pt);
    } else {
      path.moveTo(pt);
      open = true;
    }
  }
  p.drawPath(path);
}

struct Frame {
  QRectF plot;  // the data area
  double unit;
};

void drawTitle(QPainter& p, const QRectF& area, const std::string& title, double unit) {
  p.setFont(font(unit, 11, true));
  p.setPen(Qt::black);
  p.drawText(QRectF(area.left(), area.top(), area.width(), 18 * unit),
             Qt::AlignLeft | Qt::AlignVCenter, QString::fromStdString(title));
}

void drawYAxis(QPainter& p, const Frame& f, const Range& r, const std::vector<double>& ticks,
               const std::string& label, bool right, const std::function<double(double)>& y) {
  const double u = f.unit;
  p.setFont(font(u, 8.5));
  const QFontMetricsF fm(p.font());
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0;
  for (double v : ticks) {
    if (v < r.lo || v > r.hi) continue;
    const double yy = y(v);
    if (!right) {
      p.setPen(QPen(QColor(225, 225, 225), 0.6 * u));
      p.drawLine(QPointF(f.plot.left(), yy), QPointF(f.plot.right(), yy));
    }
    p.setPen(QPen(Qt::black, 0.8 * u));
    const QString text = QString::fromStdString(tickLabel(v, step));
    if (right) {
      p.drawLine(QPointF(f.plot.right(), yy), QPointF(f.plot.right() + 3 * u, yy));
      p.drawText(QPointF(f.plot.right() + 5 * u, yy + fm.ascent() / 2.5), text);
    } else {
      p.drawLine(QPointF(f.plot.left() - 3 * u, yy), QPointF(f.plot.left(), yy));
      p.drawText(
          QPointF(f.plot.left() - 5 * u - fm.horizontalAdvance(text), yy + fm.ascent() / 2.5),
          text);
    }
  }
  if (label.empty()) return;
  p.save();
  p.setFont(font(u, 9));
  const double x = right ? f.plot.right() + 44 * u : f.plot.left() - 44 * u;
  p.translate(x, f.plot.center().y());
  p.rotate(right ? 90 : -90);
  p.drawText(QRectF(-f.plot.height() / 2, -8 * u, f.plot.height(), 16 * u), Qt::AlignCenter,
             QString::fromStdString(label));
  p.restore();
}

/// The legend as one or more rows of items under the plot's time axis.
void drawLegend(QPainter& p, const QRectF& area, double top,
                const std::vector<std::pair<QString, QPen>>& items, double unit) {
  p.setFont(font(unit, 8));
  const QFontMetricsF fm(p.font());
  const double row = fm.height() + 2 * unit;
  double x = area.left(), y = top + row / 2;
  for (const auto& [name, pen] : items) {
    const double w = 24 * unit + fm.horizontalAdvance(name) + 14 * unit;
    if (x + w > area.right() && x > area.left()) {
      x = area.left();
      y += row;
    }
    p.setPen(pen);
    p.drawLine(QPointF(x, y), QPointF(x + 18 * unit, y));
    p.setPen(Qt::black);
    p.drawText(QPointF(x + 22 * unit, y + fm.ascent() / 2.5), name);
    x += w;
  }
}

/// Vertical grid lines, ticks and labels at `ticks` (x(v) maps a tick to the device), and the
/// axis title under them.
void drawXAxis(QPainter& p, const Frame& f, const std::vector<double>& ticks, const QString& label,
               const std::function<double(double)>& x) {
  const double u = f.unit;
  p.setFont(font(u, 8.5));
  const QFontMetricsF fm(p.font());
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0;
  for (double v : ticks) {
    const double xx = x(v);
    p.setPen(QPen(QColor(225, 225, 225), 0.6 * u));
    p.drawLine(QPointF(xx, f.plot.top()), QPointF(xx, f.plot.bottom()));
    p.setPen(QPen(Qt::black, 0.8 * u));
    p.drawLine(QPointF(xx, f.plot.bottom()), QPointF(xx, f.plot.bottom() + 3 * u));
    const QString text = QString::fromStdString(tickLabel(v, step));
    p.drawText(QPointF(xx - fm.horizontalAdvance(text) / 2, f.plot.bottom() + 5 * u + fm.ascent()),
               text);
  }
  p.setFont(font(u, 9));
  p.drawText(QRectF(f.plot.left(), f.plot.bottom() + 20 * u, f.plot.width(), 16 * u),
             Qt::AlignCenter, label);
}

QPen seriesPen(const Series& s, double unit) {
  QPen pen(colourOf(s.colour), 1.3 * unit);
  pen.setJoinStyle(Qt::RoundJoin);
  if (s.dashed) pen.setDashPattern({4, 2.5});
  return pen;
}

}  // namespace

QColor colourOf(Colour c) {
  switch (c) {
    case Colour::kBlack:
      return QColor(20, 20, 20);
    case Colour::kBlue:
      return QColor(31, 119, 180);
    case Colour::kRed:
      return QColor(214, 39, 40);
    case Colour::kGreen:
      return QColor(44, 160, 44);
    case Colour::kOrange:
      return QColor(255, 127, 14);
    case Colour::kPurple:
      return QColor(148, 103, 189);
    case Colour::kGrey:
      return QColor(127, 127, 127);
    case Colour::kTeal:
      return QColor(23, 190, 207);
  }
  return Qt::black;
}

QColor markColour(Mark m) {
  switch (m) {
    case Mark::kPass:
      return QColor(27, 120, 55);
    case Mark::kFail:
      return QColor(190, 30, 30);
    case Mark::kIncomplete:
      return QColor(200, 110, 0);
    case Mark::kNone:
      break;
  }
  return Qt::black;
}

std::vector<double> niceTicks(double lo, double hi, int target) {
  std::vector<double> out;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return out;
  const double raw = (hi - lo) / std::max(target, 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) {
    out.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  }
  return out;
}

void paintTimePlot(QPainter& p, const QRectF& area, const TimePlot& plot, double unit) {
  const double u = unit;
  p.save();
  p.setRenderHint(QPainter::Antialiasing, true);
  drawTitle(p, area, plot.title, u);
  const bool has_right = std::any_of(plot.series.begin(), plot.series.end(),
                                     [](const Series& s) { return s.right_axis; });
  Frame f{QRectF(area.left() + 58 * u, area.top() + 24 * u,
                 area.width() - (58 + (has_right ? 58 : 12)) * u, area.height() - (24 + 62) * u),
          u};
  Range left, right;
  for (const auto& s : plot.series) {
    for (double v : s.trace->v) (s.right_axis ? right : left).add(v);
  }
  if (plot.zero_line) left.add(0.0);
  left = left.padded();
  right = right.padded();
  // Not a structured binding: clang 14 cannot capture one in the lambdas below.
  const auto time_unit = timeUnit(plot.t1_s - plot.t0_s);
  const auto scale = time_unit.first;
  const auto time_label = time_unit.second;
  const double t0 = plot.t0_s, t1 = plot.t1_s > plot.t0_s ? plot.t1_s : plot.t0_s + 1.0;
  auto x = [&](double t) { return f.plot.left() + (t - t0) / (t1 - t0) * f.plot.width(); };
  auto yl = [&](double v) {
    return f.plot.bottom() - (v - left.lo) / (left.hi - left.lo) * f.plot.height();
  };
  auto yr = [&](double v) {
    return f.plot.bottom() - (v - right.lo) / (right.hi - right.lo) * f.plot.height();
  };

  // Axes and grid.
  drawYAxis(p, f, left, niceTicks(left.lo, left.hi, 6), plot.left_label, false, yl);
  if (has_right)
    drawYAxis(p, f, right, niceTicks(right.lo, right.hi, 6), plot.right_label, true, yr);
  drawXAxis(p, f, niceTicks(t0 / scale, t1 / scale, 8), time_label,
            [&](double v) { return x(v * scale); });

  // Events on the time axis, behind the data.
  std::vector<std::pair<QString, QPen>> legend;
  bool seen[4] = {false, false, false, false};
  for (const auto& e : plot.events) {
    const auto style = eventStyle(e.kind);
    if (style == EventStyle::kNone || e.t_s < t0 || e.t_s > t1) continue;
    QPen pen(
        style == EventStyle::kSegment
            ? QColor(150, 150, 150)
            : (style == EventStyle::kAlarm ? markColour(Mark::kFail) : colourOf(Colour::kOrange)),
        (style == EventStyle::kSegment ? 0.7 : 1.1) * u);
    pen.setDashPattern({3, 3});
    p.setPen(pen);
    p.drawLine(QPointF(x(e.t_s), f.plot.top()), QPointF(x(e.t_s), f.plot.bottom()));
    auto& was = seen[static_cast<int>(style)];
    if (!was) {
      was = true;
      legend.push_back({style == EventStyle::kSegment
                            ? "segment change"
                            : (style == EventStyle::kAlarm ? "alarm / fault" : "operator"),
                        pen});
    }
  }
  if (plot.zero_line) {
    p.setPen(QPen(QColor(90, 90, 90), 0.8 * u));
    p.drawLine(QPointF(f.plot.left(), yl(0.0)), QPointF(f.plot.right(), yl(0.0)));
  }

  // Data, clipped to the plot area.
  p.save();
  p.setClipRect(f.plot);
  for (const auto& s : plot.series) {
    p.setPen(seriesPen(s, u));
    drawPolyline(p, *s.trace,
                 [&](double t, double v) { return QPointF(x(t), s.right_axis ? yr(v) : yl(v)); });
  }
  p.restore();
  p.setPen(QPen(Qt::black, 0.9 * u));
  p.setBrush(Qt::NoBrush);
  p.drawRect(f.plot);

  std::vector<std::pair<QString, QPen>> items;
  for (const auto& s : plot.series) {
    items.push_back(
        {QString::fromStdString(s.name + (s.right_axis ? " (right axis)" : "")), seriesPen(s, u)});
  }
  items.insert(items.end(), legend.begin(), legend.end());
  drawLegend(p, QRectF(f.plot.left(), 0, f.plot.width(), 0), f.plot.bottom() + 40 * u, items, u);
  p.restore();
}

void paintScatter(QPainter& p, const QRectF& area, const ScatterPlot& plot, double unit) {
  const double u = unit;
  p.save();
  p.setRenderHint(QPainter::Antialiasing, true);
  drawTitle(p, area, plot.title, u);
  // A square data area: the 1:1 line at 45 degrees.
  const double side = std::min(area.width() - 70 * u, area.height() - 66 * u);
  Frame f{QRectF(area.left() + 58 * u, area.top() + 24 * u, side, side), u};
  Range r;
  for (const auto& pt : *plot.points) {
    r.add(pt[0]);
    r.add(pt[1]);
  }
  r = r.padded();
  auto x = [&](double v) { return f.plot.left() + (v - r.lo) / (r.hi - r.lo) * f.plot.width(); };
  auto y = [&](double v) { return f.plot.bottom() - (v - r.lo) / (r.hi - r.lo) * f.plot.height(); };
  const auto ticks = niceTicks(r.lo, r.hi, 6);
  drawYAxis(p, f, r, ticks, plot.y_label, false, y);
  drawXAxis(p, f, ticks, QString::fromStdString(plot.x_label), x);

  p.save();
  p.setClipRect(f.plot);
  QPen one(QColor(120, 120, 120), 0.9 * u);
  one.setDashPattern({4, 3});
  p.setPen(one);
  p.drawLine(QPointF(x(r.lo), y(r.lo)), QPointF(x(r.hi), y(r.hi)));
  p.setPen(Qt::NoPen);
  p.setBrush(QColor(214, 39, 40, 110));
  const double dot = 1.6 * u;
  for (const auto& pt : *plot.points) p.drawEllipse(QPointF(x(pt[0]), y(pt[1])), dot, dot);
  p.setBrush(Qt::NoBrush);
  if (std::isfinite(plot.slope) && std::isfinite(plot.intercept)) {
    p.setPen(QPen(Qt::black, 1.3 * u));
    p.drawLine(QPointF(x(r.lo), y(plot.slope * r.lo + plot.intercept)),
               QPointF(x(r.hi), y(plot.slope * r.hi + plot.intercept)));
  }
  p.restore();
  p.setPen(QPen(Qt::black, 0.9 * u));
  p.drawRect(f.plot);

  // The fit, beside the square.
  p.setFont(font(u, 9));
  const QRectF note(f.plot.right() + 12 * u, f.plot.top(), area.right() - f.plot.right() - 12 * u,
                    f.plot.height());
  const QString text = QString::fromStdString(
      "least-squares line (solid):\nestimate = " + formatNumber(plot.slope, 3) + " × reference " +
      (plot.intercept < 0 ? "- " : "+ ") + formatNumber(std::abs(plot.intercept), 2) +
      " °C\nR² = " + formatNumber(plot.r2, 3) + "\n\ndashed: estimate = reference\n" +
      std::to_string(plot.points->size()) + " points drawn (one per " +
      formatNumber(plot.cell_c, 3) + " °C cell)");
  p.setPen(Qt::black);
  p.drawText(note, Qt::AlignLeft | Qt::AlignTop | Qt::TextWordWrap, text);
  p.restore();
}

}  // namespace tvac::reports
