#pragma once
/// A Qt Charts view of time series that keeps every sample and draws a min/max decimation of
/// the visible window, one to four points per pixel column (reports/decimate.h): a 24-hour record
/// at 10 Hz pans and zooms as fast as a short one. Wheel zooms the time axis, dragging pans,
/// a double click shows everything; with follow() the window tracks the newest data (live).
/// Event markers and a cursor are drawn over the plot.

#include <QChartView>
#include <QColor>
#include <QString>
#include <vector>

#include "reports/decimate.h"

class QLineSeries;
class QValueAxis;

namespace tvac::gui {

class TimeChart : public QChartView {
  Q_OBJECT

 public:
  explicit TimeChart(const QString& title, const QString& left_label,
                     const QString& right_label = {}, QWidget* parent = nullptr);

  /// Returns the series' index.
  int addSeries(const QString& name, const QColor& colour, bool right_axis = false,
                bool dashed = false);
  void setData(int series, std::vector<double> t, std::vector<double> v);
  void append(int series, double t, double v);
  void clearData();
  void setSeriesVisible(int series, bool visible);

  void addMarker(double t, const QColor& colour);
  void clearMarkers();
  /// A vertical cursor at t (NaN hides it).
  void setCursorTime(double t);

  /// Shows [t0, t1]; follow: keep the newest `span` seconds in view as data arrives.
  void setWindow(double t0, double t1);
  void follow(bool on) { follow_ = on; }
  void showAll();

  /// Decimates the visible window to the plot's width and hands the points to the chart.
  void redraw();

  std::size_t pointsShown() const;
  std::size_t samples(int series) const {
    return data_.at(static_cast<std::size_t>(series)).t.size();
  }
  int seriesCount() const { return static_cast<int>(data_.size()); }
  /// The series' name as its legend shows it.
  QString seriesName(int series) const;
  double windowStart() const { return t0_; }
  double windowEnd() const { return t1_; }

 signals:
  void windowChanged(double t0, double t1);

 protected:
  void drawForeground(QPainter* painter, const QRectF& rect) override;
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;

 private:
  struct Data {
    std::vector<double> t, v;
    reports::DecimationIndex index;  // kept up to date with v
    QLineSeries* series = nullptr;
    bool right = false;
  };
  double dataStart() const;
  double dataEnd() const;

  std::vector<Data> data_;
  std::vector<std::pair<double, QColor>> markers_;
  QValueAxis* x_ = nullptr;
  QValueAxis* left_ = nullptr;
  QValueAxis* right_ = nullptr;
  double t0_ = 0.0, t1_ = 1.0;
  double cursor_t_;
  bool follow_ = false;
  bool user_window_ = false;
  bool dragging_ = false;
  double drag_from_x_ = 0.0;
};

}  // namespace tvac::gui
