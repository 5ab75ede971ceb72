#pragma once
/// Running a campaign: start, pause/resume, abort (confirmed); the current test and segment,
/// elapsed and remaining time; live plots of T4 reference vs estimate vs raw T3, T0-T3, pressure
/// and heater power; live RMSE, R² and MEAN and the acceptance limits so far; alarms and events.
/// The run itself is on RunWorker's thread: this page only draws what it reports.

#include <QElapsedTimer>
#include <QWidget>
#include <functional>

#include "bench/campaign_run.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPlainTextEdit;
class QPushButton;
class QTableWidget;
class QTimer;

namespace tvac::gui {

class RunWorker;
class TimeChart;

class RunPage : public QWidget {
  Q_OBJECT

 public:
  explicit RunPage(QWidget* parent = nullptr);

  /// The campaign file to run and whether to start the simulators.
  void setCampaign(const QString& path, bool valid);
  void setSimulate(bool on) { simulate_ = on; }
  /// How this program starts simulators (tvac-bench-gui: apps/start_simulators.h).
  void setSimulatorStarter(bench::StartSimulators start) { start_simulators_ = std::move(start); }
  /// How this program links a run to the lab (a campaign's [lab], docs/lab.md); empty: it does not.
  void setObserverMaker(decltype(bench::RunOptions::make_observer) make) {
    make_observer_ = std::move(make);
  }
  /// How simulated instruments keep time: lockstep (the default; `speed` caps it, 0 for as fast
  /// as it goes) or real time at `speed` (bench/simulators.h).
  bench::SimulatorTiming timing() const;
  void setTiming(const bench::SimulatorTiming& timing);
  /// Asks before an abort; tests answer for the operator.
  void setConfirm(std::function<bool(const QString&)> confirm) { confirm_ = std::move(confirm); }

  void start();
  void togglePause();
  void abort();

  bool running() const;
  QString stateText() const;
  /// "Verdict so far" while a campaign runs, "Verdict" once it has ended; and its text.
  QString verdictTitle() const;
  QString verdictText() const;
  /// The campaign as a whole: how much is done, what is left in bench time, and when it ends at
  /// the pace it runs at.
  QString campaignText() const;
  int lastExitCode() const { return last_code_; }
  std::size_t progressCount() const { return progress_count_; }
  const bench::Progress& lastProgress() const { return last_; }
  QString metricsText() const;
  /// The instruments line: "every reading fresh", or which are stale and for how long.
  QString instrumentsText() const;
  int eventCount() const;
  TimeChart* temperatureChart() const { return t4_; }
  TimeChart* nodesChart() const { return nodes_; }
  TimeChart* pressureChart() const { return pressure_; }
  TimeChart* heaterChart() const { return heater_; }
  RunWorker* worker() const { return worker_; }
  QString recordPath() const { return record_path_; }

 signals:
  void runActive(bool active);
  void progressed(const tvac::bench::Progress& p);
  void finished(int code);

 private:
  // The constructor's parts.
  void setUpControls();
  void setUpCharts();
  void setUpTables();
  void layOut();
  void connectWorker();
  void onProgress(const bench::Progress& p);
  void onEvent(const bench::RunEvent& e);
  void onFinished(int code, const QString& message);
  void updateButtons();

  QString campaign_path_, record_path_;
  bool campaign_valid_ = false;
  bool simulate_ = true;
  bench::StartSimulators start_simulators_;
  decltype(bench::RunOptions::make_observer) make_observer_;
  RunWorker* worker_;
  std::function<bool(const QString&)> confirm_;
  QPushButton *start_, *pause_, *abort_;
  QComboBox* pace_;
  QDoubleSpinBox* speed_;
  QLabel *test_, *segment_, *state_, *elapsed_, *metrics_, *verdict_, *links_, *campaign_;
  QLabel* verdict_title_;
  QTableWidget* limits_;
  QTableWidget* events_;
  QPlainTextEdit* log_;
  TimeChart *t4_, *nodes_, *pressure_, *heater_;
  QTimer* redraw_;
  bool dirty_ = false;
  int current_test_ = -1;
  /// Each test's profile length (bench seconds, its segments' durations), for the campaign's
  /// progress; the wall clock since the start and the campaign's bench time then.
  std::vector<double> test_seconds_;
  QElapsedTimer wall_;
  double done_at_start_ = -1.0, done_s_ = 0.0;
  void updateCampaign(const bench::Progress& p);
  int last_code_ = -1;
  std::size_t progress_count_ = 0;
  bench::Progress last_;
  /// The T4 chart's series of each companion estimator, by label (added as they first appear).
  std::vector<std::pair<std::string, int>> companion_series_;
};

}  // namespace tvac::gui
