#pragma once
/// The Lab tab (docs/gui.md, docs/lab.md): every bench on the lab's broker with its status,
/// test, segment, T4 reference and estimate, RMSE so far, verdict and link health, refreshed
/// once a second; the selected bench's live charts from every sample it publishes (T4 reference,
/// estimate and raw T3; T0-T3 and pressure). Read-only:
/// control (start, pause, abort) stays on each bench's own machine.

#include <QWidget>
#include <memory>
#include <vector>

#include "lab/watcher.h"

class QLabel;
class QLineEdit;
class QPushButton;
class QTableWidget;
class QTimer;

namespace tvac::gui {

class TimeChart;

class LabPage : public QWidget {
  Q_OBJECT

 public:
  explicit LabPage(QWidget* parent = nullptr);
  ~LabPage() override;

  /// Watches the broker at `url` (the password from TVAC_LAB_MQTT_PASSWORD or the secrets file,
  /// docs/lab.md); a problem is shown on the page, and returned.
  QString watch(const QString& url, const QString& secrets_file = {});
  /// Shows `benches` (what a refresh does with the watcher's snapshot; public for the tests): a
  /// row each, but a bench offline for longer than kForgetOffline_s (one that went away, or
  /// never logged in) is no longer listed.
  void showBenches(const std::vector<lab::BenchView>& benches);
  static constexpr double kForgetOffline_s = 600.0;
  /// Adds the selected bench's new samples of run `run` to its charts (a new run clears them).
  void showSamples(const std::string& run, const std::vector<lab::SamplePoint>& samples);
  /// The watcher the page uses (null before watch()).
  lab::LabWatcher* watcher() const { return watcher_.get(); }

  QTableWidget* table() const { return table_; }
  TimeChart* chart() const { return chart_; }
  TimeChart* nodesChart() const { return nodes_; }
  QString selectedBench() const { return selected_; }
  void selectBench(const QString& bench);

 signals:
  void message(const QString& text);

 private:
  void refresh();
  /// The selected bench's run so far, from its progress (what the watcher kept from before it
  /// was selected): the T4 chart starts with it, the samples carry on after it.
  void showHistory();

  QLineEdit* broker_;
  QLineEdit* secrets_;
  QPushButton* connect_;
  QLabel* link_;
  QTableWidget* table_;
  TimeChart* chart_;
  TimeChart* nodes_;
  QTimer* timer_;
  std::vector<lab::BenchView> benches_;  ///< as last shown
  double history_end_s_ = -1e300;        ///< the last point of the history charted
  std::unique_ptr<lab::LabWatcher> watcher_;
  QString selected_;
  std::string shown_run_;
};

}  // namespace tvac::gui
