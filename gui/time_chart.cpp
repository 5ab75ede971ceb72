#include "gui/time_chart.h"

#include <QLineSeries>
#include <QMouseEvent>
#include <QValueAxis>
#include <QWheelEvent>
#include <cmath>
#include <limits>

namespace tvac::gui {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double niceStep(double span, int ticks) {
  const double raw = span / ticks;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * magnitude >= raw) return m * magnitude;
  return 10.0 * magnitude;
}

/// A value axis around [lo, hi] with round ends; one setRange (each change relays the axis out).
void fitAxis(QValueAxis* axis, double lo, double hi) {
  if (!(lo <= hi)) {
    lo = 0.0;
    hi = 1.0;
  }
  if (hi - lo < 1e-9) {
    lo -= 0.5;
    hi += 0.5;
  }
  const double step = niceStep(hi - lo, 5);
  const double a = std::floor(lo / step) * step, b = std::ceil(hi / step) * step;
  if (a != axis->min() || b != axis->max()) axis->setRange(a, b);
  const int count = static_cast<int>(std::lround((b - a) / step)) + 1;
  if (count != axis->tickCount()) axis->setTickCount(count);
}

}  // namespace

TimeChart::TimeChart(const QString& title, const QString& left_label, const QString& right_label,
                     QWidget* parent)
    : QChartView(new QChart(), parent), cursor_t_(kNaN) {
  auto* c = chart();
  c->setTitle(title);
  c->legend()->setAlignment(Qt::AlignBottom);
  c->setMargins(QMargins(4, 4, 4, 4));
  x_ = new QValueAxis;
  x_->setTitleText("time (s)");
  x_->setLabelFormat("%.0f");
  x_->setTickType(QValueAxis::TicksDynamic);
  x_->setTickAnchor(0.0);
  left_ = new QValueAxis;
  left_->setTitleText(left_label);
  c->addAxis(x_, Qt::AlignBottom);
  c->addAxis(left_, Qt::AlignLeft);
  if (!right_label.isEmpty()) {
    right_ = new QValueAxis;
    right_->setTitleText(right_label);
    c->addAxis(right_, Qt::AlignRight);
  }
  setRenderHint(QPainter::Antialiasing, false);  // thousands of segments: crisp and fast
  setMinimumHeight(180);
}

int TimeChart::addSeries(const QString& name, const QColor& colour, bool right_axis, bool dashed) {
  auto* s = new QLineSeries;
  s->setName(name);
  QPen pen(colour);
  pen.setWidthF(1.3);
  if (dashed) pen.setStyle(Qt::DashLine);
  s->setPen(pen);
  chart()->addSeries(s);
  s->attachAxis(x_);
  s->attachAxis(right_axis && right_ ? right_ : left_);
  data_.push_back(Data{{}, {}, {}, s, right_axis && right_});
  return static_cast<int>(data_.size()) - 1;
}

void TimeChart::setData(int series, std::vector<double> t, std::vector<double> v) {
  auto& d = data_.at(static_cast<std::size_t>(series));
  d.t = std::move(t);
  d.v = std::move(v);
  d.index.rebuild(d.v);
}

void TimeChart::append(int series, double t, double v) {
  auto& d = data_.at(static_cast<std::size_t>(series));
  d.t.push_back(t);
  d.v.push_back(v);
  d.index.append(d.v, d.v.size() - 1);
}

void TimeChart::clearData() {
  for (auto& d : data_) {
    d.t.clear();
    d.v.clear();
    d.index.clear();
    d.series->clear();
  }
  markers_.clear();
  user_window_ = false;
  cursor_t_ = kNaN;
}

void TimeChart::setSeriesVisible(int series, bool visible) {
  data_.at(static_cast<std::size_t>(series)).series->setVisible(visible);
}

void TimeChart::addMarker(double t, const QColor& colour) {
  markers_.push_back({t, colour});
  viewport()->update();
}

void TimeChart::clearMarkers() { markers_.clear(); }

void TimeChart::setCursorTime(double t) {
  cursor_t_ = t;
  viewport()->update();
}

double TimeChart::dataStart() const {
  double lo = std::numeric_limits<double>::infinity();
  for (const auto& d : data_)
    if (!d.t.empty()) lo = std::min(lo, d.t.front());
  return std::isfinite(lo) ? lo : 0.0;
}

double TimeChart::dataEnd() const {
  double hi = -std::numeric_limits<double>::infinity();
  for (const auto& d : data_)
    if (!d.t.empty()) hi = std::max(hi, d.t.back());
  return std::isfinite(hi) ? hi : 1.0;
}

void TimeChart::setWindow(double t0, double t1) {
  if (!(t1 > t0)) t1 = t0 + 1.0;
  t0_ = t0;
  t1_ = t1;
  user_window_ = true;
  emit windowChanged(t0_, t1_);
}

void TimeChart::showAll() {
  user_window_ = false;
  redraw();
  emit windowChanged(t0_, t1_);
}

void TimeChart::redraw() {
  if (!user_window_ || follow_) {
    const double end = dataEnd();
    const double start = follow_ && user_window_ ? end - (t1_ - t0_) : dataStart();
    t0_ = start;
    t1_ = end > start ? end : start + 1.0;
  }
  const int columns = std::max(50, static_cast<int>(chart()->plotArea().width()));
  double llo = std::numeric_limits<double>::infinity(), lhi = -llo, rlo = llo, rhi = -llo;
  for (auto& d : data_) {
    const auto trace = d.index.query(d.t, d.v, t0_, t1_, columns);
    QList<QPointF> points;
    points.reserve(static_cast<qsizetype>(trace.t.size()));
    for (std::size_t i = 0; i < trace.t.size(); ++i) {
      if (!std::isfinite(trace.v[i])) continue;
      points.append(QPointF(trace.t[i], trace.v[i]));
      if (trace.t[i] < t0_ || trace.t[i] > t1_ || !d.series->isVisible()) continue;
      (d.right ? rlo : llo) = std::min(d.right ? rlo : llo, trace.v[i]);
      (d.right ? rhi : lhi) = std::max(d.right ? rhi : lhi, trace.v[i]);
    }
    d.series->replace(points);
  }
  // Ticks at round times: 1, 2 or 5 times a power of ten, about eight across. The interval is
  // set before the range: the old interval over a new, wider range could mean millions of ticks.
  const double step = niceStep(t1_ - t0_, 8);
  if (step != x_->tickInterval()) {
    x_->setTickInterval(step);
    x_->setLabelFormat(step < 1.0 ? "%.1f" : "%.0f");
  }
  if (t0_ != x_->min() || t1_ != x_->max()) x_->setRange(t0_, t1_);
  fitAxis(left_, llo, lhi);
  if (right_) fitAxis(right_, rlo, rhi);
}

QString TimeChart::seriesName(int series) const {
  return data_.at(static_cast<std::size_t>(series)).series->name();
}

std::size_t TimeChart::pointsShown() const {
  std::size_t n = 0;
  for (const auto& d : data_) n += static_cast<std::size_t>(d.series->count());
  return n;
}

void TimeChart::drawForeground(QPainter* painter, const QRectF& rect) {
  QChartView::drawForeground(painter, rect);
  const QRectF area = chart()->plotArea();
  auto x = [&](double t) { return chart()->mapToPosition(QPointF(t, left_->min())).x(); };
  painter->save();
  painter->setClipRect(area);
  for (const auto& [t, colour] : markers_) {
    if (t < t0_ || t > t1_) continue;
    QPen pen(colour);
    pen.setStyle(Qt::DashLine);
    painter->setPen(pen);
    painter->drawLine(QPointF(x(t), area.top()), QPointF(x(t), area.bottom()));
  }
  if (std::isfinite(cursor_t_)) {
    painter->setPen(QPen(QColor(0, 0, 0, 160), 1.5));
    painter->drawLine(QPointF(x(cursor_t_), area.top()), QPointF(x(cursor_t_), area.bottom()));
  }
  painter->restore();
}

void TimeChart::wheelEvent(QWheelEvent* event) {
  const QRectF area = chart()->plotArea();
  const double f = std::clamp((event->position().x() - area.left()) / area.width(), 0.0, 1.0);
  const double at = t0_ + f * (t1_ - t0_);
  const double scale = event->angleDelta().y() > 0 ? 0.8 : 1.25;
  const double span = std::max((t1_ - t0_) * scale, 1.0);
  setWindow(at - f * span, at + (1.0 - f) * span);
  redraw();
  event->accept();
}

void TimeChart::mousePressEvent(QMouseEvent* event) {
  dragging_ = event->button() == Qt::LeftButton;
  drag_from_x_ = event->position().x();
  event->accept();
}

void TimeChart::mouseMoveEvent(QMouseEvent* event) {
  if (!dragging_) return;
  const double dx = event->position().x() - drag_from_x_;
  drag_from_x_ = event->position().x();
  const double dt = -dx / chart()->plotArea().width() * (t1_ - t0_);
  setWindow(t0_ + dt, t1_ + dt);
  redraw();
}

void TimeChart::mouseReleaseEvent(QMouseEvent* event) {
  dragging_ = false;
  event->accept();
}

void TimeChart::mouseDoubleClickEvent(QMouseEvent* event) {
  showAll();
  event->accept();
}

void TimeChart::resizeEvent(QResizeEvent* event) {
  QChartView::resizeEvent(event);
  redraw();
}

}  // namespace tvac::gui
