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
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "apps/start_simulators.h"
#include "gui/lab_page.h"
#include "gui/run_page.h"
#include "gui/time_chart.h"
#include "lab/watcher.h"
#include "record/reader.h"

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

// The Lab tab watching 20 benches at 1 Hz (issue #16: under 5 % of a core). One iteration is one
// second's work: each bench's progress message parsed by the watcher (status every 10 s), the
// shown bench's 50 samples, then the page's refresh (the table and its two charts) painted. Its
// time per iteration over 1 s is the share of a core.
void BM_LabTab20Benches(benchmark::State& state) {
  tvac::gui::LabPage page;
  page.resize(1400, 900);
  page.show();
  QPixmap frame(1400, 900);
  tvac::lab::LabWatcher watcher({"mqtt://127.0.0.1:9", "", ""});  // fed by hand below
  watcher.follow("chamber-0");
  const int benches = 20;
  auto uuid = [](int b) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%08d-0000-4000-8000-000000000000", b);
    return std::string(buf);
  };
  long second = 0;
  double busy_s = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int b = 0; b < benches; ++b) {
      const std::string bench = "chamber-" + std::to_string(b);
      if (second % 10 == 0) {
        watcher.handle("tvac/v1/" + bench + "/status",
                       R"({"bench":")" + bench +
                           R"(","state":"running","campaign":"Acceptance","test_index":0,)"
                           R"("test_count":3,"test":"Test I","segment":"ascent","run":")" +
                           uuid(b) + "\"}");
      }
      const double x = static_cast<double>(second);
      watcher.handle("tvac/v1/" + bench + "/run/" + uuid(b) + "/progress",
                     R"({"test_index":0,"test":"Test I","segment":"ascent","state":"running",)"
                     R"("elapsed_s":)" +
                         std::to_string(x) + R"(,"remaining_s":100,"reference_c":)" +
                         std::to_string(20 - 0.01 * x) + R"(,"estimate_c":)" +
                         std::to_string(21 - 0.01 * x) + R"(,"rmse_c":1.5,"samples":)" +
                         std::to_string(second) + "}");
    }
    // The bench the page shows publishes every sample: 50 Hz.
    for (int k = 0; k < 50; ++k) {
      watcher.handle("tvac/v1/chamber-0/run/" + uuid(0) + "/sample",
                     R"({"t_s":)" + std::to_string(static_cast<double>(second) + 0.02 * k) +
                         R"(,"segment":1,"payload_seq":1,"node_c":[30,25,20,15],"heater_w":1.5,)"
                         R"("status":0,"reference_c":)" +
                         std::to_string(20 - 0.01 * static_cast<double>(second)) +
                         R"(,"pressure_kpa":80,"air_c":null,"air_setpoint_c":-40,)"
                         R"("pressure_setpoint_kpa":20,"estimate_c":)" +
                         std::to_string(21 - 0.01 * static_cast<double>(second)) +
                         R"(,"estimates":{}})");
    }
    page.showBenches(watcher.snapshot());
    std::string run;
    const auto samples = watcher.takeSamples(&run);
    page.showSamples(run, samples);
    page.render(&frame);
    busy_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++second;
  }
  // One iteration a second: its time over a second is the share of a core.
  state.counters["core_percent_at_1Hz"] = 100.0 * busy_s / static_cast<double>(state.iterations());
}
BENCHMARK(BM_LabTab20Benches)->Unit(benchmark::kMillisecond);

// The shipped Test I-III campaign run from the Run tab on simulators in lockstep, as fast as it
// goes: the run never gets ahead of what the window has drawn (gui/bench_worker.h), so this is
// the lockstep pace with the window in the loop (with each test's reports written as it ends).
// Simulated seconds per real second; bench_live's BM_LockstepCampaign is the same without it.
void BM_LockstepCampaignInTheWindow(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() / "tvac-bench-gui-lockstep";
  std::filesystem::create_directories(dir);
  std::ifstream in(std::string(TVAC_SOURCE_DIR) + "/campaigns/simulated.toml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const auto at = text.find("results = ");
  text.replace(at, text.find('\n', at) - at, "results = \"campaign.db\"");
  const auto campaign = (dir / "campaign.toml").string();
  std::ofstream(campaign) << text;
  for (auto _ : state) {
    for (const char* suffix : {"", "-wal", "-shm"})
      std::filesystem::remove((dir / "campaign.db").string() + suffix);
    tvac::gui::RunPage page;
    page.resize(1400, 900);
    page.show();
    page.setSimulatorStarter(tvac::apps::startSimulators);
    page.setCampaign(QString::fromStdString(campaign), true);
    page.setSimulate(true);
    page.setTiming({true, 0.0});
    int code = -1;
    QObject::connect(&page, &tvac::gui::RunPage::finished, [&](int c) { code = c; });
    const auto t0 = std::chrono::steady_clock::now();
    page.start();
    while (code < 0) QApplication::processEvents(QEventLoop::WaitForMoreEvents, 50);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    double simulated_s = 0.0;
    const tvac::record::RecordReader r((dir / "campaign.db").string());
    for (const auto& run : r.runs()) simulated_s += run.last_t_s;
    state.counters["sim_s_per_real_s"] = simulated_s / wall;
    state.counters["progress_drawn"] = static_cast<double>(page.progressCount());
    if (code != 0) state.SkipWithError("the campaign did not pass");
  }
}
BENCHMARK(BM_LockstepCampaignInTheWindow)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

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
