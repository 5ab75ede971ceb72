// Plot redraw in the operator's window (issue #6). Run from a release build:
//   build/release/benchmarks/bench_gui
// A TimeChart of 1200 x 400 pixels holding three series of a 24-hour record at 10 Hz (864,000
// samples each). One iteration is one frame of panning (the window moves by 1 %) or zooming:
// decimate the visible window to the plot's width, hand the points to Qt Charts, and paint the
// whole chart into a pixmap (the offscreen platform: the raster engine, as on a display without
// OpenGL). Target: under 16 ms a frame (60 frames per second).

#include <benchmark/benchmark.h>

#include <QApplication>
#include <QPixmap>
#include <cmath>
#include <memory>

#include "gui/time_chart.h"

namespace {

using tvac::gui::TimeChart;

struct Fixture {
  TimeChart chart{"benchmark", "°C", "kPa"};
  QPixmap frame{1200, 400};
  Fixture() {
    chart.resize(1200, 400);
    chart.show();
    const std::size_t n = 864000;
    std::vector<double> t(n), a(n), b(n), c(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = static_cast<double>(i);
      t[i] = x / 10.0;
      a[i] = 20.0 - 60.0 * x / n + 3.0 * std::sin(x / 5000.0);
      b[i] = a[i] + std::sin(x / 370.0) + 0.1 * std::sin(x * 1.7);
      c[i] = 100.0 - 80.0 * x / n;
    }
    chart.setData(chart.addSeries("reference", Qt::black), t, a);
    chart.setData(chart.addSeries("estimate", Qt::red), t, b);
    chart.setData(chart.addSeries("pressure", Qt::gray, true, true), std::move(t), c);
    chart.redraw();
  }
  void frameAt(double t0, double t1) {
    chart.setWindow(t0, t1);
    chart.redraw();
    chart.QWidget::render(&frame);  // the whole widget, as a screen update paints it
  }
};

// Made on first use, destroyed before the QApplication (a widget must not outlive it).
std::unique_ptr<Fixture> g_fixture;
Fixture& fixture() {
  if (!g_fixture) g_fixture = std::make_unique<Fixture>();
  return *g_fixture;
}

void BM_PanWholeDay(benchmark::State& state) {
  auto& f = fixture();
  double t0 = 0.0;
  for (auto _ : state) {
    t0 = std::fmod(t0 + 864.0, 8640.0);
    f.frameAt(t0, t0 + 86400.0);
  }
  state.counters["points_drawn"] = static_cast<double>(f.chart.pointsShown());
}
BENCHMARK(BM_PanWholeDay)->Unit(benchmark::kMillisecond);

void BM_PanOneHour(benchmark::State& state) {
  auto& f = fixture();
  double t0 = 0.0;
  for (auto _ : state) {
    t0 = std::fmod(t0 + 36.0, 82800.0);
    f.frameAt(t0, t0 + 3600.0);
  }
  state.counters["points_drawn"] = static_cast<double>(f.chart.pointsShown());
}
BENCHMARK(BM_PanOneHour)->Unit(benchmark::kMillisecond);

void BM_ZoomInAndOut(benchmark::State& state) {
  auto& f = fixture();
  int k = 0;
  for (auto _ : state) {
    const double span = 86400.0 * std::pow(0.8, k++ % 20);
    f.frameAt(43200.0 - span / 2, 43200.0 + span / 2);
  }
}
BENCHMARK(BM_ZoomInAndOut)->Unit(benchmark::kMillisecond);

// The parts of a frame: decimation alone, and painting alone (no new points).
void BM_RedrawOnly(benchmark::State& state) {
  auto& f = fixture();
  double t0 = 0.0;
  for (auto _ : state) {
    t0 = std::fmod(t0 + 864.0, 8640.0);
    f.chart.setWindow(t0, t0 + 86400.0);
    f.chart.redraw();
  }
}
BENCHMARK(BM_RedrawOnly)->Unit(benchmark::kMillisecond);

void BM_PaintOnly(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) f.chart.QWidget::render(&f.frame);
}
BENCHMARK(BM_PaintOnly)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  g_fixture.reset();
  return 0;
}
