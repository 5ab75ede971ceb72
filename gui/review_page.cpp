#include "gui/review_page.h"

#include <QComboBox>
#include <QDesktopServices>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <QTableWidget>
#include <QTimer>
#include <QUrl>
#include <QVBoxLayout>
#include <cmath>
#include <thread>

#include "estimator/io/model_file.h"
#include "estimator/metrics.h"
#include "estimator/registry.h"
#include "gui/time_chart.h"
#include "record/reader.h"
#include "reports/document.h"
#include "reports/report_writer.h"

namespace tvac::gui {
namespace {

QString num(double v, int decimals) {
  return std::isfinite(v) ? QString::number(v, 'f', decimals) : QStringLiteral("-");
}

estimator::ErrorMetrics metricsOf(const analysis::RunSeries& s, const std::vector<double>& values) {
  estimator::ErrorAccumulator acc;
  for (std::size_t i = 0; i < s.t.size() && i < values.size(); ++i) {
    if (std::isfinite(s.reference[i]) && std::isfinite(values[i]))
      acc.add(s.reference[i], values[i]);
  }
  return acc.result();
}

}  // namespace

ReviewPage::ReviewPage(QWidget* parent)
    : QWidget(parent),
      runs_(new QComboBox),
      estimator_(new QComboBox),
      gain_(new QDoubleSpinBox),
      init_(new QComboBox),
      play_speed_(new QComboBox),
      open_(new QPushButton("Open record...")),
      rerun_button_(new QPushButton("Rerun estimator")),
      report_button_(new QPushButton("Generate report")),
      play_button_(new QPushButton("Play")),
      slider_(new QSlider(Qt::Horizontal)),
      readout_(new QLabel("-")),
      metrics_(new QTableWidget(0, 0)),
      chart_(
          new TimeChart("T4: reference, recorded estimate, rerun, raw T3", "°C", "pressure (kPa)")),
      nodes_(new TimeChart("Payload T0-T3 and heater", "°C", "heater (W)")),
      player_(new QTimer(this)) {
  setUpControls();
  setUpMetricsTable();
  setUpCharts();
  layOut();
  connectControls();
  rerun_button_->setEnabled(false);
  report_button_->setEnabled(false);
  play_button_->setEnabled(false);
}

void ReviewPage::setUpControls() {
  for (const auto& kind : estimator::estimatorKinds()) {
    if (kind.live) estimator_->addItem(QString::fromStdString(std::string(kind.name)));
  }
  gain_->setRange(0.0001, 10.0);
  gain_->setDecimals(4);
  gain_->setSingleStep(0.01);
  gain_->setValue(0.05);
  gain_->setPrefix("G = ");
  gain_->setSuffix(" W/(K s)");
  init_->addItems({"measured", "zero"});
  play_speed_->addItems({"1x", "10x", "60x", "600x"});
  play_speed_->setCurrentIndex(2);
}

void ReviewPage::setUpMetricsTable() {
  // The compact metrics of the table (estimator/metrics.h), then the sample count.
  QStringList header{"estimate"};
  for (const auto& def : estimator::metricTable()) {
    if (!def.compact) continue;
    const std::string unit = def.unit.empty() ? "" : " (" + std::string(def.unit) + ")";
    header << QString::fromStdString(std::string(def.label) + unit);
  }
  header << "n";
  metrics_->setColumnCount(static_cast<int>(header.size()));
  metrics_->setHorizontalHeaderLabels(header);
  metrics_->verticalHeader()->setVisible(false);
  metrics_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  metrics_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  metrics_->setMaximumHeight(110);
  readout_->setTextInteractionFlags(Qt::TextSelectableByMouse);
}

void ReviewPage::setUpCharts() {
  chart_->addSeries("T4 reference", QColor(20, 20, 20));
  chart_->addSeries("recorded estimate", QColor(214, 39, 40));
  chart_->addSeries("rerun estimate", QColor(44, 160, 44));
  chart_->addSeries("raw T3", QColor(31, 119, 180));
  chart_->addSeries("pressure", QColor(127, 127, 127), true, true);
  // The recorded estimate's 95 % band (+-1.96 sd), where its estimator gave one (series 5, 6).
  chart_->addSeries("estimate +1.96 sd", QColor(240, 150, 150), false, true);
  chart_->addSeries("estimate -1.96 sd", QColor(240, 150, 150), false, true);
  // What the chamber was told and did (series 7, 8).
  chart_->addSeries("chamber air set point", QColor(255, 127, 14), false, true);
  chart_->addSeries("chamber air", QColor(188, 189, 34));
  const QColor node_colours[] = {QColor(255, 127, 14), QColor(44, 160, 44), QColor(148, 103, 189),
                                 QColor(31, 119, 180)};
  for (int i = 0; i < 4; ++i) nodes_->addSeries(QString("T%1").arg(i), node_colours[i]);
  nodes_->addSeries("heater", QColor(23, 190, 207), true, true);
  // Both charts show the same window.
  connect(chart_, &TimeChart::windowChanged, this, [this](double t0, double t1) {
    nodes_->setWindow(t0, t1);
    nodes_->redraw();
  });
}

void ReviewPage::layOut() {
  auto* top = new QHBoxLayout;
  top->addWidget(open_);
  top->addWidget(new QLabel("Run:"));
  top->addWidget(runs_, 1);
  top->addWidget(report_button_);
  auto* rerun = new QHBoxLayout;
  rerun->addWidget(new QLabel("Rerun with:"));
  rerun->addWidget(estimator_);
  rerun->addWidget(gain_);
  rerun->addWidget(init_);
  rerun->addWidget(rerun_button_);
  rerun->addStretch(1);
  auto* timeline = new QHBoxLayout;
  timeline->addWidget(play_button_);
  timeline->addWidget(play_speed_);
  timeline->addWidget(slider_, 1);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(top);
  layout->addLayout(rerun);
  layout->addWidget(chart_, 3);
  layout->addWidget(nodes_, 2);
  layout->addLayout(timeline);
  layout->addWidget(readout_);
  layout->addWidget(metrics_);
}

void ReviewPage::connectControls() {
  connect(open_, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Open a campaign record", db_,
                                                      "Campaign records (*.db);;All files (*)");
    if (path.isEmpty()) return;
    try {
      openRecord(path);
    } catch (const std::exception& e) {
      emit message(QString::fromStdString(e.what()));
    }
  });
  connect(runs_, qOverload<int>(&QComboBox::activated), this, [this](int index) {
    try {
      showRun(runs_->itemData(index).toLongLong());
    } catch (const std::exception& e) {
      emit message(QString::fromStdString(e.what()));
    }
  });
  connect(rerun_button_, &QPushButton::clicked, this, &ReviewPage::rerun);
  connect(report_button_, &QPushButton::clicked, this, &ReviewPage::generateReport);
  connect(slider_, &QSlider::valueChanged, this, &ReviewPage::setCursorIndex);
  connect(play_button_, &QPushButton::clicked, this, [this] { play(!player_->isActive()); });
  player_->setInterval(50);
  connect(player_, &QTimer::timeout, this, [this] {
    if (series_.t.empty()) return play(false);
    static const double speeds[] = {1.0, 10.0, 60.0, 600.0};
    const double step_s = speeds[play_speed_->currentIndex()] * 0.05;
    const double now = series_.t[static_cast<std::size_t>(slider_->value())] + step_s;
    const auto it = std::lower_bound(series_.t.begin(), series_.t.end(), now);
    if (it == series_.t.end()) return play(false);
    slider_->setValue(static_cast<int>(it - series_.t.begin()));
  });
}

ReviewPage::~ReviewPage() {
  if (job_.joinable()) job_.join();
}

int ReviewPage::runCount() const { return runs_->count(); }

void ReviewPage::openRecord(const QString& path) {
  const record::RecordReader db(path.toStdString());  // InputError if it is not a record
  runs_->clear();
  for (const auto& r : db.runs()) {
    runs_->addItem(QString("run %1: test %2, %3 (%4, %5)")
                       .arg(r.id)
                       .arg(r.test_index + 1)
                       .arg(QString::fromStdString(r.profile), QString::fromStdString(r.state),
                            QString::fromStdString(r.started_utc)),
                   QVariant::fromValue<qlonglong>(r.id));
  }
  db_ = path;
  if (runs_->count() > 0) showRun(runs_->itemData(runs_->count() - 1).toLongLong());
  runs_->setCurrentIndex(runs_->count() - 1);
}

void ReviewPage::showRun(std::int64_t run_id) {
  play(false);
  report_ = reports::loadTestReport(db_.toStdString(), run_id);
  series_ = analysis::loadRunSeries(db_.toStdString(), static_cast<long>(run_id));
  run_ = run_id;
  rerun_estimate_.clear();
  rerun_shown_ = false;
  const auto& s = series_;
  chart_->clearData();
  nodes_->clearData();
  chart_->setData(0, s.t, s.reference);
  chart_->setData(1, s.t, s.estimate);
  chart_->setData(3, s.t, s.raw);
  chart_->setData(4, s.t, s.pressure);
  {
    std::vector<double> upper(s.t.size()), lower(s.t.size());
    for (std::size_t k = 0; k < s.t.size(); ++k) {
      const double half = 1.96 * s.estimate_sd[k];  // NaN without an sd: no band there
      upper[k] = s.estimate[k] + half;
      lower[k] = s.estimate[k] - half;
    }
    chart_->setData(5, s.t, std::move(upper));
    chart_->setData(6, s.t, std::move(lower));
  }
  chart_->setData(7, s.t, s.air_setpoint);
  chart_->setData(8, s.t, s.air);
  for (int i = 0; i < 4; ++i) nodes_->setData(i, s.t, s.nodes[static_cast<std::size_t>(i)]);
  nodes_->setData(4, s.t, s.heater);
  // The companions as recorded, one series each (made the first time a label is seen).
  for (const auto& [label, index] : companion_series_) chart_->setSeriesVisible(index, false);
  for (const auto& [label, values] : s.companions) {
    auto it = companion_series_.find(label);
    if (it == companion_series_.end()) {
      static const QColor kColours[] = {QColor(148, 103, 189), QColor(140, 86, 75),
                                        QColor(227, 119, 194), QColor(188, 189, 34)};
      const auto colour = kColours[companion_series_.size() % 4];
      it = companion_series_
               .emplace(label,
                        chart_->addSeries(QString::fromStdString(label + " (recorded)"), colour))
               .first;
    }
    chart_->setData(it->second, s.t, values);
    chart_->setSeriesVisible(it->second, true);
  }
  for (const auto& e : report_->events) {
    const auto style = reports::eventStyle(e.kind);
    if (style == reports::EventStyle::kNone) continue;
    const QColor c = style == reports::EventStyle::kSegment ? QColor(150, 150, 150)
                     : style == reports::EventStyle::kAlarm ? QColor(190, 30, 30)
                                                            : QColor(255, 127, 14);
    chart_->addMarker(e.t_s, c);
    nodes_->addMarker(e.t_s, c);
  }
  // Start the rerun controls at the run's own settings.
  const auto& est = report_->header.estimator;
  estimator_->setCurrentText(QString::fromStdString(est.name));
  if (est.gain_w_per_k_s.size() > 0) gain_->setValue(est.gain_w_per_k_s[0]);
  init_->setCurrentIndex(est.initial == estimator::InitialState::kZero ? 1 : 0);
  chart_->showAll();
  nodes_->showAll();
  slider_->setRange(0, std::max(0, static_cast<int>(s.t.size()) - 1));
  slider_->setValue(0);
  metrics_->setRowCount(0);
  setMetricsRow(0, "recorded (live)", metricsOf(s, s.estimate));
  int row = 1;
  for (const auto& [label, values] : s.companions)
    setMetricsRow(row++, QString::fromStdString(label + " (recorded, companion)"),
                  metricsOf(s, values));
  rerun_button_->setEnabled(!s.t.empty());
  report_button_->setEnabled(true);
  play_button_->setEnabled(!s.t.empty());
  updateReadout();
}

void ReviewPage::setMetricsRow(int row, const QString& name, const estimator::ErrorMetrics& m) {
  if (metrics_->rowCount() <= row) metrics_->setRowCount(row + 1);
  QStringList cells{name};
  for (const auto& def : estimator::metricTable())
    if (def.compact) cells << num(def.value(m), def.decimals);
  cells << QString::number(m.count);
  for (int col = 0; col < cells.size(); ++col)
    metrics_->setItem(row, col, new QTableWidgetItem(cells[col]));
}

void ReviewPage::rerun() {
  if (busy_ || db_.isEmpty() || !report_) return;
  estimator::EstimatorSettings settings;
  settings.name = estimator_->currentText().toStdString();
  settings.gain_w_per_k_s = Eigen::VectorXd::Constant(1, gain_->value());
  settings.initial = init_->currentIndex() == 1 ? estimator::InitialState::kZero
                                                : estimator::InitialState::kFirstMeasurement;
  // The model the run used, as recorded with it.
  std::string model_text;
  {
    const record::RecordReader db(db_.toStdString());
    if (db.hasRun(run_)) model_text = db.run(run_, record::RecordReader::header()).model_text;
  }
  busy_ = true;
  rerun_button_->setEnabled(false);
  const std::string db = db_.toStdString();
  const long run = static_cast<long>(run_);
  if (job_.joinable()) job_.join();
  job_ = std::thread([this, db, run, settings, model_text] {
    std::vector<double> values;
    QString error;
    try {
      const auto model = model_text.empty() ? estimator::defaultModelFile()
                                            : estimator::parseModelFile(model_text, db);
      values = analysis::replayRunEstimate(db, run, model.model, settings);
    } catch (const std::exception& e) {
      error = QString::fromStdString(e.what());
    }
    QMetaObject::invokeMethod(
        this,
        [this, values = std::move(values), error, settings, run]() mutable {
          busy_ = false;
          rerun_button_->setEnabled(true);
          if (!error.isEmpty() || run != run_) {
            if (!error.isEmpty()) emit message(error);
            return;
          }
          rerun_estimate_ = std::move(values);
          rerun_estimate_.resize(series_.t.size(), std::numeric_limits<double>::quiet_NaN());
          chart_->setData(2, series_.t, rerun_estimate_);
          chart_->redraw();
          rerun_shown_ = true;
          setMetricsRow(1 + static_cast<int>(series_.companions.size()),
                        QString("rerun: %1, G = %2")
                            .arg(QString::fromStdString(settings.name))
                            .arg(settings.gain_w_per_k_s[0]),
                        metricsOf(series_, rerun_estimate_));
          updateReadout();
          emit rerunDone();
        },
        Qt::QueuedConnection);
  });
}

void ReviewPage::generateReport() {
  if (busy_ || db_.isEmpty()) return;
  busy_ = true;
  report_button_->setEnabled(false);
  const std::string db = db_.toStdString();
  const auto run = run_;
  if (job_.joinable()) job_.join();
  job_ = std::thread([this, db, run] {
    QString path, error;
    try {
      const auto files = reports::writeTestReport(db, run, reports::defaultReportDir(db), {});
      for (const auto& f : files)
        if (f.ends_with(".pdf")) path = QString::fromStdString(f);
    } catch (const std::exception& e) {
      error = QString::fromStdString(e.what());
    }
    QMetaObject::invokeMethod(
        this,
        [this, path, error] {
          busy_ = false;
          report_button_->setEnabled(true);
          if (!error.isEmpty()) {
            emit message(error);
            return;
          }
          last_report_ = path;
          emit message("report written: " + path);
          QDesktopServices::openUrl(QUrl::fromLocalFile(path));
          emit reportDone(path);
        },
        Qt::QueuedConnection);
  });
}

void ReviewPage::setCursorIndex(int index) {
  if (series_.t.empty()) return;
  index = std::clamp(index, 0, static_cast<int>(series_.t.size()) - 1);
  const double t = series_.t[static_cast<std::size_t>(index)];
  chart_->setCursorTime(t);
  nodes_->setCursorTime(t);
  // Keep the cursor in view while playing a zoomed window.
  if (t < chart_->windowStart() || t > chart_->windowEnd()) {
    const double span = chart_->windowEnd() - chart_->windowStart();
    chart_->setWindow(t - 0.1 * span, t + 0.9 * span);
    chart_->redraw();
  }
  updateReadout();
}

void ReviewPage::play(bool on) {
  if (on) {
    if (slider_->value() >= slider_->maximum()) slider_->setValue(0);
    player_->start();
  } else {
    player_->stop();
  }
  play_button_->setText(on ? "Pause" : "Play");
}

QString ReviewPage::readout() const { return readout_->text(); }

void ReviewPage::updateReadout() {
  if (series_.t.empty()) {
    readout_->setText("-");
    return;
  }
  const auto i = static_cast<std::size_t>(slider_->value());
  QString text = QString(
                     "t = %1 s: T4 reference %2 °C, recorded estimate %3 °C, raw T3 %4 °C, "
                     "pressure %5 kPa")
                     .arg(series_.t[i], 0, 'f', 1)
                     .arg(num(series_.reference[i], 2), num(series_.estimate[i], 2),
                          num(series_.raw[i], 2), num(series_.pressure[i], 1));
  for (const auto& [label, values] : series_.companions)
    text += QString(", %1 %2 °C").arg(QString::fromStdString(label), num(values[i], 2));
  if (rerun_shown_ && i < rerun_estimate_.size())
    text += ", rerun estimate " + num(rerun_estimate_[i], 2) + " °C";
  readout_->setText(text);
}

}  // namespace tvac::gui
