#pragma once
/// Reviewing a record: open a campaign database, pick a run, scrub the timeline or play it back
/// at a chosen speed, rerun the estimator with other settings and see both estimates overlaid
/// with both sets of metrics, generate the run's report and open it.

#include <QWidget>
#include <map>
#include <optional>
#include <thread>

#include "analysis/record_io.h"
#include "reports/report_data.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPushButton;
class QSlider;
class QTableWidget;
class QTimer;

namespace tvac::gui {

class TimeChart;

class ReviewPage : public QWidget {
  Q_OBJECT

 public:
  explicit ReviewPage(QWidget* parent = nullptr);
  ~ReviewPage() override;

  /// Opens a record and shows its runs; throws InputError naming the file.
  void openRecord(const QString& path);
  void showRun(std::int64_t run_id);
  /// Reruns the estimator with the settings in the controls (on a worker thread).
  void rerun();
  void generateReport();
  void setCursorIndex(int index);
  void play(bool on);

  QString recordPath() const { return db_; }
  int runCount() const;
  std::int64_t currentRun() const { return run_; }
  QString readout() const;
  TimeChart* chart() const { return chart_; }
  QTableWidget* metricsTable() const { return metrics_; }
  bool rerunShown() const { return rerun_shown_; }
  QString lastReport() const { return last_report_; }
  QSlider* slider() const { return slider_; }
  QComboBox* estimatorBox() const { return estimator_; }
  QDoubleSpinBox* gainBox() const { return gain_; }
  /// Waits (processing events) until a rerun or report job has ended.
  bool busy() const { return busy_; }

 signals:
  void rerunDone();
  void reportDone(const QString& path);
  void message(const QString& text);

 private:
  // The constructor's parts.
  void setUpControls();
  void setUpMetricsTable();
  void setUpCharts();
  void layOut();
  void connectControls();
  void updateReadout();
  void setMetricsRow(int row, const QString& name, const estimator::ErrorMetrics& m);

  QString db_;
  std::int64_t run_ = 0;
  analysis::RunSeries series_;
  std::vector<double> rerun_estimate_;
  /// The chart's series of each companion label seen so far (hidden when a run has none).
  std::map<std::string, int> companion_series_;
  std::optional<reports::TestReport> report_;
  bool rerun_shown_ = false, busy_ = false;
  QString last_report_;
  QComboBox* runs_;
  QComboBox* estimator_;
  QDoubleSpinBox* gain_;
  QComboBox* init_;
  QComboBox* play_speed_;
  QPushButton *open_, *rerun_button_, *report_button_, *play_button_;
  QSlider* slider_;
  QLabel* readout_;
  QTableWidget* metrics_;
  TimeChart* chart_;
  TimeChart* nodes_;
  QTimer* player_;
  std::thread job_;  // the rerun or report job; joined before the next and on destruction
};

}  // namespace tvac::gui
