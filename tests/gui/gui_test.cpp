// The operator's window, driven as an operator would on the offscreen platform: a short
// simulated campaign started, paused, resumed and aborted from the keyboard; plots, metrics and
// events updating; review of the record with a rerun and a report; the campaign editor's
// validation; instruments connected and disconnected; a screenshot of each view saved to
// build/<preset>/test-artifacts/gui/.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileInfo>
#include <QLabel>
#include <QLineSeries>
#include <QPlainTextEdit>
#include <QSettings>
#include <QSlider>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTabWidget>
#include <QTableWidget>
#include <QTest>
#include <QTimer>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "apps/start_simulators.h"
#include "gui/bench_worker.h"
#include "gui/campaign_page.h"
#include "gui/instruments_page.h"
#include "gui/lab_page.h"
#include "gui/main_window.h"
#include "gui/review_page.h"
#include "gui/run_page.h"
#include "gui/time_chart.h"

namespace tvac::gui {
namespace {

namespace fs = std::filesystem;

std::string temp(const std::string& name) {
  return (fs::path(::testing::TempDir()) / name).string();
}

void removeDb(const std::string& db) {
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db + suffix);
}

// A one-test campaign: a 240 s profile (soak, ramp to -20 °C, soak) on whatever instruments
// --simulate provides.
std::string writeCampaign(const std::string& name, const std::string& extra = "") {
  const auto profile = temp(name + "-profile.toml");
  std::ofstream(profile) << "[profile]\nname = \"short\"\nstart_temperature_c = 20.0\n"
                            "start_pressure_kpa = 100.0\n"
                            "[[segment]]\nname = \"start\"\ntype = \"soak\"\nduration_s = 60\n"
                            "[[segment]]\nname = \"cool\"\ntype = \"ramp\"\ntemperature_c = -20.0\n"
                            "duration_s = 60\n"
                            "[[segment]]\nname = \"cold\"\ntype = \"soak\"\nduration_s = 120\n";
  const auto db = temp(name + ".db");
  removeDb(db);
  fs::remove_all(temp(name + "-reports"));
  std::string text = "[campaign]\nname = \"" + name + "\"\nresults = \"" + name + ".db\"\n";
  for (const char* role : {"chamber", "gauge", "reference", "payload"}) {
    const std::string r = role;
    const std::string driver = r == "chamber"     ? "watlow-f4t"
                               : r == "gauge"     ? "pfeiffer-tpg"
                               : r == "reference" ? "fluke-1529"
                                                  : "tvac-payload";
    text += "[instruments." + r + "]\ndriver = \"" + driver + "\"\nconnection = \"/tmp/unused/" +
            r + "\"\n";
  }
  text += "[[test]]\nprofile = \"" + profile + "\"\n";
  text += "[[limit]]\nmetric = \"rmse_c\"\nmax = 60\n" + extra;
  const auto path = temp(name + ".toml");
  std::ofstream(path) << text;
  return path;
}

std::string readCampaignText(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void screenshot(QWidget& w, const std::string& name) {
  const fs::path dir = fs::path(TVAC_ARTIFACT_DIR) / "gui";
  fs::create_directories(dir);
  ASSERT_TRUE(w.grab().save(QString::fromStdString((dir / (name + ".png")).string())));
}

class Gui : public ::testing::Test {
 protected:
  void SetUp() override {
    window = std::make_unique<MainWindow>(apps::startSimulators);
    window->resize(1400, 900);
    window->show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(window.get()));
  }
  void TearDown() override { window.reset(); }
  /// The campaign at `path` run on the simulators to its end, in lockstep as fast as the window
  /// draws (a busy machine cannot make it fall behind: at x200 in real time it did, exit 6 on a
  /// loaded CI machine); its Run page, or null if it did not end within a minute.
  RunPage* runToEnd(const std::string& path) {
    if (!window->openCampaign(QString::fromStdString(path))) return nullptr;
    window->instrumentsPage()->setSimulate(true);
    auto* run = window->runPage();
    run->setTiming({true, 0.0});
    run->start();
    return QTest::qWaitFor([&] { return run->lastExitCode() >= 0; }, 60000) ? run : nullptr;
  }
  std::unique_ptr<MainWindow> window;
};

TEST_F(Gui, ASimulatedCampaignStartsPausesResumesAndAbortsFromTheKeyboard) {
  const auto path = writeCampaign("gui-abort");
  ASSERT_TRUE(window->openCampaign(QString::fromStdString(path)));
  EXPECT_TRUE(window->campaignPage()->problems().isEmpty())
      << window->campaignPage()->problems().join("\n").toStdString();
  screenshot(*window, "campaign");
  window->instrumentsPage()->setSimulate(true);
  auto* run = window->runPage();
  // Lockstep at most x40: 240 s of profile in about 6 s, time to pause and resume (the record
  // does not depend on the pace; a busy machine only makes it slower).
  run->setTiming({true, 40.0});
  QString asked;
  run->setConfirm([&](const QString& q) {
    asked = q;
    return true;
  });

  QTest::keyClick(window.get(), Qt::Key_R, Qt::ControlModifier);
  ASSERT_TRUE(QTest::qWaitFor([&] { return run->progressCount() >= 8; }, 20000))
      << run->stateText().toStdString();
  EXPECT_EQ(window->tabs()->currentWidget(), run);
  EXPECT_TRUE(run->running());
  // Plots and metrics follow the run.
  ASSERT_TRUE(QTest::qWaitFor([&] { return run->temperatureChart()->pointsShown() > 0; }, 5000));
  EXPECT_GT(run->nodesChart()->pointsShown(), 0u);
  EXPECT_GT(run->pressureChart()->pointsShown(), 0u);
  EXPECT_GT(run->heaterChart()->pointsShown(), 0u);
  EXPECT_TRUE(run->metricsText().contains("RMSE")) << run->metricsText().toStdString();
  EXPECT_GT(run->eventCount(), 2);  // start, pre-check, the first segment
  // The campaign as a whole: how far, what is left of its 0:04:00 of bench time.
  EXPECT_TRUE(run->campaignText().contains("% done")) << run->campaignText().toStdString();
  EXPECT_TRUE(run->campaignText().contains("of 0:04:00 bench time left"))
      << run->campaignText().toStdString();
  // The instruments tab shows what the run reports.
  auto* table = window->instrumentsPage()->table();
  EXPECT_EQ(table->item(0, 3)->text(), "active");
  EXPECT_FALSE(table->item(0, 4)->text().isEmpty());
  screenshot(*window, "run");

  QTest::keyClick(window.get(), Qt::Key_P, Qt::ControlModifier);
  ASSERT_TRUE(QTest::qWaitFor([&] { return run->stateText() == "paused"; }, 10000))
      << run->stateText().toStdString();
  const double paused_at = run->lastProgress().elapsed_s;
  const auto remaining = run->lastProgress().remaining_s;
  const auto count = run->progressCount();
  ASSERT_TRUE(QTest::qWaitFor([&] { return run->progressCount() >= count + 5; }, 10000));
  // Paused: the profile timer holds (what is left does not shrink), time still runs.
  EXPECT_GE(run->lastProgress().remaining_s, remaining - 1e-9);
  EXPECT_GT(run->lastProgress().elapsed_s, paused_at);
  window->instrumentsPage()->grab();
  screenshot(*window, "paused");

  QTest::keyClick(window.get(), Qt::Key_P, Qt::ControlModifier);
  ASSERT_TRUE(QTest::qWaitFor([&] { return run->stateText() == "running"; }, 10000))
      << run->stateText().toStdString();

  QTest::keyClick(window.get(), Qt::Key_A, Qt::ControlModifier | Qt::ShiftModifier);
  EXPECT_TRUE(asked.contains("safe state"));
  ASSERT_TRUE(QTest::qWaitFor([&] { return !run->running() && run->lastExitCode() >= 0; }, 30000));
  EXPECT_EQ(run->lastExitCode(), 5);
  EXPECT_TRUE(run->stateText().startsWith("aborted")) << run->stateText().toStdString();
  EXPECT_TRUE(run->verdictText().contains("not judged")) << run->verdictText().toStdString();
  // The record opens for review once the run has ended.
  ASSERT_TRUE(QTest::qWaitFor([&] { return window->reviewPage()->runCount() == 1; }, 5000));
  window->tabs()->setCurrentWidget(window->instrumentsPage());
  screenshot(*window, "instruments");
}

// Issue #24 item 3 / #27: a lagged companion is its own trace on the live T4 chart, each
// estimate at the frame it is for, so the trace runs lag_s behind the others (its last lag_s
// come at the test's end, into the record, after the last progress).
TEST_F(Gui, ALaggedCompanionIsItsOwnTraceBehindTheLiveEstimateByItsLag) {
  const auto path = writeCampaign("gui-lagged",
                                  "[estimator]\nname = \"kalman\"\n"
                                  "[[companion]]\nname = \"kalman-lag\"\n"
                                  "label = \"lag30\"\nlag_s = 30\n");
  auto* run = runToEnd(path);
  ASSERT_NE(run, nullptr);
  EXPECT_EQ(run->lastExitCode(), 0) << run->stateText().toStdString();
  auto* t4 = run->temperatureChart();
  ASSERT_EQ(t4->seriesCount(), 8);
  EXPECT_EQ(t4->seriesName(7), "lag30 estimate (lagged)");
  // 1 s frames: all but about the last 30 estimates shown live, none more than the primary's.
  EXPECT_LE(t4->samples(7), t4->samples(1));
  EXPECT_GE(t4->samples(7) + 35, t4->samples(1));
  EXPECT_GT(t4->samples(7), 150u);
}

TEST_F(Gui, AFinishedRunIsReviewedRerunWithAnotherGainAndReported) {
  // The paper's observer as primary, the Kalman filter beside it: both plotted live.
  const auto path = writeCampaign("gui-review", "[[companion]]\nname = \"kalman\"\n");
  auto* run = runToEnd(path);
  ASSERT_NE(run, nullptr);
  EXPECT_EQ(run->lastExitCode(), 0) << run->stateText().toStdString();
  // Issue #27: the end state is the campaign's verdict, not "so far".
  EXPECT_TRUE(run->verdictTitle().contains("Verdict")) << run->verdictTitle().toStdString();
  EXPECT_FALSE(run->verdictTitle().contains("so far")) << run->verdictTitle().toStdString();
  EXPECT_TRUE(run->verdictText().contains("campaign passed")) << run->verdictText().toStdString();
  EXPECT_TRUE(run->campaignText().startsWith("finished: 1 test(s), 0:0"))
      << run->campaignText().toStdString();
  auto* t4 = run->temperatureChart();
  // Reference, estimate, raw T3, the estimate's band (two lines), the chamber's air set point
  // and its air, the companion.
  ASSERT_EQ(t4->seriesCount(), 8);
  EXPECT_EQ(t4->seriesName(3), "estimate +1.96 sd");
  EXPECT_EQ(t4->seriesName(4), "estimate -1.96 sd");
  EXPECT_EQ(t4->seriesName(5), "chamber air set point");
  EXPECT_EQ(t4->seriesName(6), "chamber air");
  EXPECT_EQ(t4->samples(6), t4->samples(1));
  EXPECT_EQ(t4->seriesName(7), "kalman estimate");
  EXPECT_GT(t4->samples(7), 100u);
  EXPECT_EQ(t4->samples(7), t4->samples(1));  // one companion estimate per primary estimate
  // Reports were written as the test ended.
  {
    bool found = false;  // report-run-1-short-<the run's UUID, 8 digits>.pdf
    for (const auto& f : fs::directory_iterator(temp("gui-review-reports"))) {
      const auto name = f.path().filename().string();
      found |= name.starts_with("report-run-1-short-") && name.ends_with(".pdf") &&
               name.size() == std::string("report-run-1-short-12345678.pdf").size();
    }
    EXPECT_TRUE(found);
  }

  auto* review = window->reviewPage();
  ASSERT_TRUE(QTest::qWaitFor([&] { return review->runCount() == 1; }, 5000));
  // The record a run wrote opens for review behind the tab in view (the Run tab keeps its end).
  EXPECT_NE(window->tabs()->currentWidget(), review);
  // Opened by the operator (the menu, --record), it comes to the front, and is kept whole
  // (issue #27: the window opened on the Campaign tab and kept 'record=out/c.db').
  window->tabs()->setCurrentWidget(window->campaignPage());
  ASSERT_TRUE(window->openRecord(review->recordPath()));
  EXPECT_EQ(window->tabs()->currentWidget(), review);
  EXPECT_TRUE(QFileInfo(QSettings().value("record").toString()).isAbsolute());
  ASSERT_TRUE(QTest::qWaitFor([&] { return review->runCount() == 1; }, 5000));
  EXPECT_GT(review->chart()->pointsShown(), 100u);
  // The companion is on the review chart too, as recorded, one value per sample.
  ASSERT_EQ(review->chart()->seriesCount(), 10);
  EXPECT_EQ(review->chart()->seriesName(9), "kalman (recorded)");
  EXPECT_EQ(review->chart()->samples(9), review->chart()->samples(1));
  // Scrubbing moves the cursor and the readout.
  review->slider()->setValue(review->slider()->maximum() / 2);
  EXPECT_TRUE(review->readout().startsWith("t = ")) << review->readout().toStdString();
  const QString before = review->readout();
  review->slider()->setValue(review->slider()->maximum());
  EXPECT_NE(review->readout(), before);
  // Play back: the cursor advances by itself.
  review->slider()->setValue(0);
  review->play(true);
  ASSERT_TRUE(QTest::qWaitFor([&] { return review->slider()->value() > 3; }, 5000));
  review->play(false);

  review->gainBox()->setValue(0.2);
  review->rerun();
  bool done = false;
  QObject::connect(review, &ReviewPage::rerunDone, [&] { done = true; });
  ASSERT_TRUE(QTest::qWaitFor([&] { return done; }, 20000));
  EXPECT_TRUE(review->rerunShown());
  // The primary as recorded, the companion as recorded, the rerun.
  ASSERT_EQ(review->metricsTable()->rowCount(), 3);
  EXPECT_TRUE(review->metricsTable()->item(1, 0)->text().startsWith("kalman (recorded"));
  EXPECT_TRUE(review->metricsTable()->item(2, 0)->text().contains("G = 0.2"));
  // Another gain, other numbers.
  EXPECT_NE(review->metricsTable()->item(0, 1)->text(), review->metricsTable()->item(1, 1)->text());
  EXPECT_TRUE(review->readout().contains("rerun estimate"));
  screenshot(*window, "review");

  QString report;
  QObject::connect(review, &ReviewPage::reportDone, [&](const QString& p) { report = p; });
  review->generateReport();
  ASSERT_TRUE(QTest::qWaitFor([&] { return !report.isEmpty(); }, 20000));
  EXPECT_TRUE(fs::exists(report.toStdString()));
}

TEST_F(Gui, TheCampaignEditorMarksTheLineOfAProblem) {
  const auto path = writeCampaign("gui-editor");
  ASSERT_TRUE(window->openCampaign(QString::fromStdString(path)));
  auto* page = window->campaignPage();
  ASSERT_TRUE(page->problems().isEmpty());
  EXPECT_GT(page->preview()->pointsShown(), 0u);  // the profile preview
  // Line 3 gets a key the campaign table does not have.
  QString text = page->text();
  QStringList lines = text.split('\n');
  lines.insert(2, "colour = \"blue\"");
  page->editor()->setPlainText(lines.join('\n'));
  page->validate();
  ASSERT_EQ(page->problems().size(), 1);
  EXPECT_TRUE(page->problems()[0].contains(":3:")) << page->problems()[0].toStdString();
  EXPECT_TRUE(page->problems()[0].contains("colour")) << page->problems()[0].toStdString();
  ASSERT_EQ(page->editor()->extraSelections().size(), 1);
  EXPECT_EQ(page->editor()->extraSelections()[0].cursor.blockNumber(), 2);
  EXPECT_FALSE(page->campaign().has_value());
  screenshot(*window, "campaign-error");
  // An edited, unsaved campaign cannot be started: the run reads the file.
  window->runPage()->start();
  EXPECT_FALSE(window->runPage()->running());
}

/// The column of the instruments table with this header (the table grows columns).
int col(const QTableWidget* table, const QString& header) {
  for (int c = 0; c < table->columnCount(); ++c) {
    if (table->horizontalHeaderItem(c)->text() == header) return c;
  }
  ADD_FAILURE() << "no column " << header.toStdString();
  return 0;
}

TEST_F(Gui, AStaleInstrumentIsShownOnTheRunAndInstrumentsPages) {
  // What the sequencer reports while the reference has had no fresh reading for 12 s.
  bench::Progress p;
  p.test_count = 1;
  p.test_name = "Test I";
  p.segment_name = "ground";
  for (const char* role : {"chamber", "gauge", "reference", "payload"}) {
    bench::InstrumentStatus st;
    st.role = role;
    st.state = "active";
    st.age_s = std::string(role) == "reference" ? 12.0 : 0.4;
    st.stale = std::string(role) == "reference";
    p.instruments.push_back(st);
  }
  p.stale = {"reference"};
  emit window->runPage()->worker()->progress(p);
  QCoreApplication::processEvents();
  EXPECT_NE(
      window->runPage()->instrumentsText().indexOf("STALE: reference (no fresh reading for 12 s)"),
      -1)
      << window->runPage()->instrumentsText().toStdString();
  auto* table = window->instrumentsPage()->table();
  EXPECT_EQ(table->item(2, col(table, "fresh"))->text(), "STALE 12 s");
  EXPECT_EQ(table->item(0, col(table, "fresh"))->text(), "0.4 s ago");
  p.instruments[2].stale = false;
  p.instruments[2].age_s = 0.2;
  emit window->runPage()->worker()->progress(p);
  QCoreApplication::processEvents();
  EXPECT_EQ(window->runPage()->instrumentsText(), "every reading fresh");
}

TEST_F(Gui, SimulatedInstrumentsConnectIdentifyReadAndDisconnect) {
  const auto path = writeCampaign("gui-instruments");
  ASSERT_TRUE(window->openCampaign(QString::fromStdString(path)));
  auto* page = window->instrumentsPage();
  page->setSimulate(true);
  page->connectInstruments();
  auto* table = page->table();
  auto all = [&](auto pred) {
    for (int r = 0; r < 4; ++r)
      if (!pred(r)) return false;
    return true;
  };
  ASSERT_TRUE(QTest::qWaitFor(
      [&] {
        return all([&](int r) {
          return table->item(r, col(table, "state"))->text() == "inactive" &&
                 !table->item(r, col(table, "identity"))->text().isEmpty() &&
                 table->item(r, col(table, "reading"))->text() != "-";
        });
      },
      20000))
      << table->item(0, col(table, "state"))->text().toStdString() << " "
      << table->item(3, col(table, "reading"))->text().toStdString();
  EXPECT_GT(table->item(0, col(table, "requests"))->text().toInt(), 0);  // requests counted
  window->tabs()->setCurrentWidget(page);
  screenshot(*window, "instruments-connected");
  page->disconnectInstruments();
  ASSERT_TRUE(QTest::qWaitFor(
      [&] {
        return all(
            [&](int r) { return table->item(r, col(table, "state"))->text() == "disconnected"; });
      },
      10000));
}

TEST_F(Gui, InstrumentsThatNeverAnswerDoNotFreezeTheWindow) {
  // One pseudo-terminal whose far end is held open and never written: every instrument on it
  // is silent, and each request waits for its timeout on the session's thread.
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  const std::string slave = ptsname(master);
  std::string text = readCampaignText(writeCampaign("gui-silent"));
  for (const char* role : {"chamber", "gauge", "reference", "payload"}) {
    const std::string from = std::string("/tmp/unused/") + role;
    text.replace(text.find(from), from.size(), slave);
  }
  const auto path = temp("gui-silent-real.toml");
  std::ofstream(path) << text;
  ASSERT_TRUE(window->openCampaign(QString::fromStdString(path)));
  ASSERT_TRUE(window->campaignPage()->problems().isEmpty());
  auto* page = window->instrumentsPage();
  page->setSimulate(false);
  int ticks = 0;
  QTimer timer;
  QObject::connect(&timer, &QTimer::timeout, [&] { ++ticks; });
  timer.start(20);
  page->connectInstruments();
  auto* table = page->table();
  // Connecting ends with the instruments that must answer failed, their errors shown (the
  // payload only listens: a quiet link is no error); meanwhile the event loop ran.
  auto dump = [&] {
    std::string s;
    for (int r = 0; r < 4; ++r)
      for (int c : {col(table, "role"), col(table, "state"), col(table, "last error")})
        s += (table->item(r, c) ? table->item(r, c)->text().toStdString() : "") + " | ";
    return s;
  };
  ASSERT_TRUE(QTest::qWaitFor(
      [&] {
        const int error = col(table, "last error");
        for (int r = 0; r < 3; ++r)
          if (table->item(r, error) == nullptr || table->item(r, error)->text().isEmpty())
            return false;
        return true;
      },
      60000))
      << dump();
  EXPECT_GE(ticks, 10) << "the window did not process events while the instruments timed out";
  EXPECT_NE(table->item(0, col(table, "state"))->text(), "inactive");
  page->disconnectInstruments();
  close(master);
}

TEST(TimeChartTest, A24HourRecordIsDrawnAsAtMostFourPointsPerPixelColumn) {
  TimeChart chart("test", "°C");
  chart.resize(1200, 400);
  chart.show();
  const int s = chart.addSeries("a", Qt::red);
  const std::size_t n = 864000;  // 24 h at 10 Hz
  std::vector<double> t(n), v(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i) / 10.0;
    v[i] = std::sin(static_cast<double>(i) / 3000.0) + (i == 500000 ? 50.0 : 0.0);  // one spike
  }
  chart.setData(s, t, v);
  chart.redraw();
  const auto width = static_cast<std::size_t>(chart.chart()->plotArea().width());
  EXPECT_LE(chart.pointsShown(), 4 * (width + 2));
  EXPECT_GE(chart.pointsShown(), width);
  EXPECT_EQ(chart.samples(s), n);  // the data itself is never thinned
  // The one-sample spike survives decimation.
  auto* series = static_cast<QLineSeries*>(chart.chart()->series().at(0));
  double hi = -1e9;
  for (const auto& p : series->points()) hi = std::max(hi, p.y());
  EXPECT_DOUBLE_EQ(hi, v[500000]);
  // Zoomed to an hour, the points are the hour's.
  chart.setWindow(36000, 39600);
  chart.redraw();
  for (const auto& p : series->points()) {
    EXPECT_GE(p.x(), 36000 - 0.1);
    EXPECT_LE(p.x(), 39600 + 0.1);
  }
}

// A run of the lab database takes its password from the secrets file the dialog (or the Lab
// tab) names: a missing one is refused, named, before any connection; the message is whole in
// the status bar's tooltip.
TEST_F(Gui, ALabRunIsOpenedWithTheSecretsFileItIsGiven) {
  const QString missing = QString::fromStdString(::testing::TempDir()) + "no-such-secrets";
  EXPECT_FALSE(window->openRecord(
      "postgresql://bench@127.0.0.1:9/tvac/run/11111111-1111-4111-8111-111111111111", true,
      missing));
  EXPECT_TRUE(window->statusText().contains(missing)) << window->statusText().toStdString();
  EXPECT_EQ(window->statusBar()->findChild<QLabel*>()->toolTip(), window->statusText());
}

TEST_F(Gui, TheLabTabShowsEveryBenchOnTheBrokerAndTheSelectedOnesT4) {
  auto* page = window->labPage();
  window->tabs()->setCurrentWidget(page);
  // What the broker delivers, as docs/lab.md writes it, through the watcher's own parser (no
  // broker: nothing listens on port 9, so it only tries).
  lab::LabWatcher w({"mqtt://127.0.0.1:9", "", ""});
  const std::string a = "11111111-1111-4111-8111-111111111111";
  const std::string b = "22222222-2222-4222-8222-222222222222";
  w.handle(
      "tvac/v1/chamber-1/status",
      R"({"bench":"chamber-1","state":"running","campaign":"Acceptance","payload_serial":"SN-7",)"
      R"("test_index":1,"test_count":3,"test":"Test II","segment":"ascent","run":")" +
          a + "\"}");
  for (int i = 0; i < 30; ++i) {
    w.handle(
        "tvac/v1/chamber-1/run/" + a + "/progress",
        R"({"test_index":1,"test":"Test II","segment":"ascent","state":"running","elapsed_s":)" +
            std::to_string(i) + R"(,"remaining_s":100,"reference_c":)" + std::to_string(20 - i) +
            R"(,"estimate_c":)" + std::to_string(21 - i) + R"(,"rmse_c":1.25,"samples":)" +
            std::to_string(i) + "}");
  }
  w.handle("tvac/v1/chamber-2/status",
           R"({"bench":"chamber-2","state":"idle","campaign":"Other","test_index":0,)"
           R"("test_count":1,"test":"Test I","run":")" +
               b + "\"}");
  w.handle("tvac/v1/chamber-2/run/" + b + "/verdict",
           R"({"test_index":0,"test":"Test I","state":"failed","reason":"x","samples":9,)"
           R"("rmse_c":7.5,"settled_rmse_c":null,"limits":[]})");
  w.handle("tvac/v1/chamber-2/run/00000000-0000-4000-8000-000000000000/verdict",
           R"({"state":"passed"})");  // an older run's retained verdict: not shown
  // A bench gone offline ten minutes ago (or one that never logged in) is no longer listed.
  auto benches = w.snapshot();
  lab::BenchView gone;
  gone.bench = "chamber-3";
  gone.state = "offline";
  gone.silent_s = LabPage::kForgetOffline_s + 1.0;
  benches.push_back(gone);
  page->showBenches(benches);
  auto* t = page->table();
  ASSERT_EQ(t->rowCount(), 2);
  EXPECT_EQ(t->item(0, 0)->text(), "chamber-1");
  EXPECT_EQ(t->item(0, 1)->text(), "running");
  EXPECT_EQ(t->item(0, 3)->text(), "2/3 Test II");
  EXPECT_EQ(t->item(0, 5)->text(), "0:01:40");  // what is left of the test
  EXPECT_EQ(t->item(0, 6)->text(), "-9.0");     // the latest reference
  EXPECT_EQ(t->item(0, 8)->text(), "1.25");
  EXPECT_EQ(t->item(1, 0)->text(), "chamber-2");
  EXPECT_EQ(t->item(1, 5)->text(), "-");
  EXPECT_EQ(t->item(1, 9)->text(), "failed");
  EXPECT_EQ(t->item(1, 8)->text(), "7.50");
  // Selected, the bench's run so far is charted at once, from its progress (from before it was
  // selected): 30 points of reference and estimate.
  EXPECT_EQ(page->chart()->samples(0), 30u);
  EXPECT_EQ(page->chart()->samples(1), 30u);
  // The first bench is selected; its samples are charted: T4 reference, estimate and raw T3,
  // T0-T3 and pressure, every one.
  EXPECT_EQ(page->selectedBench(), "chamber-1");
  w.follow("chamber-1");
  for (int i = 0; i < 50; ++i) {
    w.handle("tvac/v1/chamber-1/run/" + a + "/sample",
             R"({"t_s":)" + std::to_string(i) + R"(,"segment":1,"payload_seq":)" +
                 std::to_string(i) + R"(,"node_c":[30,25,)" + std::to_string(20 - 0.2 * i) +
                 R"(,null],"heater_w":1.5,"status":0,"reference_c":)" +
                 std::to_string(20 - 0.5 * i) + R"(,"pressure_kpa":)" + std::to_string(100 - i) +
                 R"(,"air_c":null,"air_setpoint_c":-40,"pressure_setpoint_kpa":20,)"
                 R"("estimate_c":)" +
                 std::to_string(21 - 0.5 * i) + R"(,"estimates":{}})");
  }
  w.handle("tvac/v1/chamber-2/run/" + b + "/sample", R"({"t_s":1})");  // not followed
  std::string run;
  const auto samples = w.takeSamples(&run);
  EXPECT_EQ(run, a);
  ASSERT_EQ(samples.size(), 50u);
  EXPECT_TRUE(std::isnan(samples[0].node_c[3]));  // null: no value
  page->showSamples(run, samples);
  // The samples carry on after the history (t 30 ... 49), T0-T3 and pressure from all of them.
  EXPECT_EQ(page->chart()->samples(0), 50u);
  EXPECT_EQ(page->chart()->samples(1), 50u);
  EXPECT_EQ(page->nodesChart()->samples(2), 50u);
  EXPECT_EQ(page->nodesChart()->samples(4), 50u);
  EXPECT_TRUE(w.takeSamples().empty());   // taken once
  EXPECT_EQ(t->item(1, 6)->text(), "-");  // no progress yet: no value, not 0
  screenshot(*window, "lab");
  page->selectBench("chamber-2");
  EXPECT_EQ(page->selectedBench(), "chamber-2");
  EXPECT_EQ(page->chart()->samples(0), 0u);
}

}  // namespace
}  // namespace tvac::gui

int main(int argc, char** argv) {
  qputenv("QT_QPA_PLATFORM", "offscreen");
  QStandardPaths::setTestModeEnabled(true);  // QSettings go to a test location
  QApplication app(argc, argv);
  QApplication::setOrganizationName("tvac-bench-test");
  QApplication::setApplicationName("gui-test");
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
