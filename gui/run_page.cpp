#include "gui/run_page.h"

#include <QComboBox>
#include <QDateTime>
#include <QDoubleSpinBox>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMessageBox>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QSplitter>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "campaign/campaign.h"
#include "common/event_kinds.h"
#include "gui/bench_worker.h"
#include "gui/time_chart.h"
#include "reports/report_writer.h"

namespace tvac::gui {
namespace {

QString num(double v, int decimals) {
  return std::isfinite(v) ? QString::number(v, 'f', decimals) : QStringLiteral("-");
}

QString clock(double s) {
  const long t = std::lround(std::max(0.0, s));
  return QString("%1:%2:%3")
      .arg(t / 3600)
      .arg((t / 60) % 60, 2, 10, QChar('0'))
      .arg(t % 60, 2, 10, QChar('0'));
}

QColor eventColour(const std::string& kind) {
  switch (eventStyle(kind)) {
    case EventStyle::kAlarm:
      return QColor(190, 30, 30);
    case EventStyle::kOperator:
      return QColor(255, 127, 14);
    default:
      return QColor(150, 150, 150);
  }
}

}  // namespace

RunPage::RunPage(QWidget* parent)
    : QWidget(parent),
      worker_(new RunWorker(this)),
      start_(new QPushButton("Start")),
      pause_(new QPushButton("Pause")),
      abort_(new QPushButton("Abort")),
      pace_(new QComboBox),
      speed_(new QDoubleSpinBox),
      test_(new QLabel("-")),
      segment_(new QLabel("-")),
      state_(new QLabel("idle")),
      elapsed_(new QLabel("-")),
      metrics_(new QLabel("-")),
      verdict_(new QLabel("-")),
      links_(new QLabel("-")),
      campaign_(new QLabel("-")),
      verdict_title_(new QLabel("<b>Verdict so far</b>")),
      limits_(new QTableWidget(0, 3)),
      events_(new QTableWidget(0, 4)),
      log_(new QPlainTextEdit),
      t4_(new TimeChart("T4: reference, estimate, raw T3", "°C")),
      nodes_(new TimeChart("Payload T0-T3", "°C")),
      pressure_(new TimeChart("Pressure", "kPa")),
      heater_(new TimeChart("Heater power", "W")),
      redraw_(new QTimer(this)) {
  confirm_ = [this](const QString& question) {
    return QMessageBox::question(this, "Abort the run?", question) == QMessageBox::Yes;
  };
  setUpControls();
  setUpCharts();
  setUpTables();
  layOut();
  connectWorker();
  updateButtons();
}

void RunPage::setUpControls() {
  start_->setToolTip("Start the campaign (Ctrl+R)");
  pause_->setToolTip("Pause or resume: set points and the profile timer hold (Ctrl+P)");
  abort_->setToolTip("Abort to the safe state (Ctrl+Shift+A)");
  pace_->addItems({"lockstep", "real time"});
  pace_->setToolTip(
      "With simulated instruments: lockstep (simulated time moves with the bench's ticks: never "
      "behind, the same record however busy the machine) or the real clock at a speed");
  speed_->setRange(0.0, bench::kSpeedRange.max);
  speed_->setDecimals(0);
  speed_->setValue(0.0);
  speed_->setPrefix("x");
  speed_->setSpecialValueText("as fast as it goes");
  speed_->setToolTip(
      "Lockstep: at most this many simulated seconds per real second. Real time: exactly this "
      "many (a machine that cannot keep up makes the run invalid)");
  connect(pace_, &QComboBox::currentIndexChanged, this, [this](int index) {
    // Real time needs a speed.
    speed_->setMinimum(index == 1 ? std::max(1.0, bench::kSpeedRange.min) : 0.0);
    if (index == 1 && speed_->value() < 1.0) speed_->setValue(100.0);
  });
}

void RunPage::setUpCharts() {
  t4_->addSeries("T4 reference", QColor(20, 20, 20));
  t4_->addSeries("T4 estimate", QColor(214, 39, 40));
  t4_->addSeries("raw T3", QColor(31, 119, 180));
  // The estimate's 95 % band (+-1.96 sd) where its estimator gives one: the estimate's colour,
  // light and dashed.
  t4_->addSeries("estimate +1.96 sd", QColor(240, 150, 150), false, true);
  t4_->addSeries("estimate -1.96 sd", QColor(240, 150, 150), false, true);
  // What the chamber is told and does (issue #27): its air set point and its own air reading.
  t4_->addSeries("chamber air set point", QColor(255, 127, 14), false, true);
  t4_->addSeries("chamber air", QColor(188, 189, 34));
  const QColor node_colours[] = {QColor(255, 127, 14), QColor(44, 160, 44), QColor(148, 103, 189),
                                 QColor(31, 119, 180)};
  const char* node_names[] = {"T0 heater", "T1 mainboard", "T2 air", "T3 surface"};
  for (int i = 0; i < 4; ++i) nodes_->addSeries(node_names[i], node_colours[i]);
  pressure_->addSeries("gauge", QColor(127, 127, 127));
  pressure_->addSeries("set point", QColor(255, 127, 14), false, true);
  heater_->addSeries("heater", QColor(23, 190, 207));
}

void RunPage::setUpTables() {
  limits_->setHorizontalHeaderLabels({"acceptance limit", "so far", "result"});
  limits_->horizontalHeader()->setStretchLastSection(true);
  limits_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
  limits_->verticalHeader()->setVisible(false);
  limits_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  events_->setHorizontalHeaderLabels({"test", "t (s)", "kind", "message"});
  events_->horizontalHeader()->setStretchLastSection(true);
  events_->verticalHeader()->setVisible(false);
  events_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  log_->setReadOnly(true);
  log_->setMaximumBlockCount(2000);
}

void RunPage::layOut() {
  auto* controls = new QHBoxLayout;
  controls->addWidget(start_);
  controls->addWidget(pause_);
  controls->addWidget(abort_);
  controls->addWidget(pace_);
  controls->addWidget(speed_);
  controls->addStretch(1);
  auto* status = new QGridLayout;
  status->addWidget(new QLabel("<b>Test</b>"), 0, 0);
  status->addWidget(test_, 0, 1);
  status->addWidget(new QLabel("<b>Segment</b>"), 0, 2);
  status->addWidget(segment_, 0, 3);
  status->addWidget(new QLabel("<b>State</b>"), 0, 4);
  status->addWidget(state_, 0, 5);
  status->addWidget(new QLabel("<b>Time</b>"), 1, 0);
  status->addWidget(elapsed_, 1, 1);
  status->addWidget(new QLabel("<b>Estimate</b>"), 1, 2);
  status->addWidget(metrics_, 1, 3, 1, 3);
  status->addWidget(verdict_title_, 2, 0);
  status->addWidget(verdict_, 2, 1, 1, 5);
  status->addWidget(new QLabel("<b>Instruments</b>"), 3, 0);
  status->addWidget(links_, 3, 1, 1, 5);
  status->addWidget(new QLabel("<b>Campaign</b>"), 4, 0);
  status->addWidget(campaign_, 4, 1, 1, 5);
  status->setColumnStretch(5, 1);

  auto* charts = new QWidget;
  auto* grid = new QGridLayout(charts);
  grid->setContentsMargins(0, 0, 0, 0);
  grid->addWidget(t4_, 0, 0);
  grid->addWidget(nodes_, 0, 1);
  grid->addWidget(pressure_, 1, 0);
  grid->addWidget(heater_, 1, 1);
  auto* side = new QSplitter(Qt::Vertical);
  side->addWidget(limits_);
  side->addWidget(events_);
  side->addWidget(log_);
  auto* split = new QSplitter;
  split->addWidget(charts);
  split->addWidget(side);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 1);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(controls);
  layout->addLayout(status);
  layout->addWidget(split, 1);
}

void RunPage::connectWorker() {
  connect(start_, &QPushButton::clicked, this, &RunPage::start);
  connect(pause_, &QPushButton::clicked, this, &RunPage::togglePause);
  connect(abort_, &QPushButton::clicked, this, &RunPage::abort);
  connect(worker_, &RunWorker::progress, this, &RunPage::onProgress);
  connect(worker_, &RunWorker::event, this, &RunPage::onEvent);
  connect(worker_, &RunWorker::logLine, this,
          [this](const QString& line) { log_->appendPlainText(line); });
  connect(worker_, &RunWorker::finished, this, &RunPage::onFinished);
  // Redraw at most ten times a second, whatever the run's rate.
  redraw_->setInterval(100);
  connect(redraw_, &QTimer::timeout, this, [this] {
    if (!dirty_) return;
    dirty_ = false;
    for (auto* c : {t4_, nodes_, pressure_, heater_}) c->redraw();
  });
  redraw_->start();
}

void RunPage::setCampaign(const QString& path, bool valid) {
  campaign_path_ = path;
  campaign_valid_ = valid;
  updateButtons();
}

bench::SimulatorTiming RunPage::timing() const {
  return {pace_->currentIndex() == 0, speed_->value()};
}

void RunPage::setTiming(const bench::SimulatorTiming& timing) {
  pace_->setCurrentIndex(timing.lockstep ? 0 : 1);
  speed_->setValue(timing.speed);
}
bool RunPage::running() const { return worker_->running(); }
QString RunPage::stateText() const { return state_->text(); }
QString RunPage::metricsText() const { return metrics_->text(); }
int RunPage::eventCount() const { return events_->rowCount(); }

void RunPage::updateButtons() {
  const bool running = worker_->running();
  start_->setEnabled(!running && campaign_valid_ && !campaign_path_.isEmpty());
  pause_->setEnabled(running);
  abort_->setEnabled(running);
  pace_->setEnabled(!running && simulate_);
  speed_->setEnabled(!running && simulate_);
  pause_->setText(worker_->paused() ? "Resume" : "Pause");
}

void RunPage::start() {
  if (worker_->running() || !campaign_valid_ || campaign_path_.isEmpty()) return;
  bench::RunOptions o;
  o.campaign_path = campaign_path_.toStdString();
  o.simulate = simulate_;
  o.start_simulators = start_simulators_;
  o.make_observer = make_observer_;
  o.timing = timing();
  // Reports as the tests end, next to the record, as the command line does.
  auto hooks = reports::reportAsTestsEnd(reports::Formats{});
  o.after_test = std::move(hooks.after_test);
  o.after_campaign = std::move(hooks.after_campaign);
  try {
    const auto c = campaign::loadCampaign(o.campaign_path);
    record_path_ = QString::fromStdString(c.results_path);
    test_seconds_.clear();
    for (const auto& t : c.tests) {
      double s = 0.0;
      for (const auto& seg : t.profile.segments) s += seg.duration_s;
      test_seconds_.push_back(s);
    }
  } catch (const std::exception& e) {
    log_->appendPlainText(QString::fromStdString(e.what()));
    return;
  }
  for (auto* c : {t4_, nodes_, pressure_, heater_}) c->clearData();
  events_->setRowCount(0);
  limits_->setRowCount(0);
  log_->clear();
  current_test_ = -1;
  progress_count_ = 0;
  last_code_ = -1;
  done_at_start_ = -1.0;
  wall_.start();
  campaign_->setText("-");
  state_->setText("starting");
  verdict_title_->setText("<b>Verdict so far</b>");
  verdict_->setText("-");
  worker_->start(o);
  emit runActive(true);
  updateButtons();
}

void RunPage::togglePause() {
  if (!worker_->running()) return;
  worker_->pause(!worker_->paused());
  updateButtons();
}

void RunPage::abort() {
  if (!worker_->running()) return;
  if (!confirm_("Abort the campaign? The chamber goes to its safe state and the test is "
                "recorded as aborted.")) {
    return;
  }
  worker_->abort();
  state_->setText("aborting");
}

void RunPage::onProgress(const bench::Progress& p) {
  ++progress_count_;
  last_ = p;
  if (p.test_index != current_test_) {
    current_test_ = p.test_index;
    for (auto* c : {t4_, nodes_, pressure_, heater_}) c->clearData();
  }
  const double t = p.elapsed_s;
  t4_->append(0, t, p.reference_c);
  t4_->append(1, t, p.estimate_c);
  t4_->append(2, t, p.raw_c);
  const double half = std::isfinite(p.estimate_sd_c) ? 1.96 * p.estimate_sd_c
                                                     : std::numeric_limits<double>::quiet_NaN();
  t4_->append(3, t, p.estimate_c + half);
  t4_->append(4, t, p.estimate_c - half);
  t4_->append(5, t, p.air_setpoint_c);
  t4_->append(6, t, p.air_c);
  // The companions beside the primary, one series each, in the campaign's order.
  static const QColor kCompanionColours[] = {QColor(44, 160, 44), QColor(148, 103, 189),
                                             QColor(140, 86, 75), QColor(227, 119, 194)};
  auto series = [&](const std::string& label, const QString& name) {
    auto it = std::find_if(companion_series_.begin(), companion_series_.end(),
                           [&](const auto& e) { return e.first == label; });
    if (it == companion_series_.end()) {
      const auto colour = kCompanionColours[companion_series_.size() % 4];
      companion_series_.emplace_back(label, t4_->addSeries(name, colour));
      it = companion_series_.end() - 1;
    }
    return it->second;
  };
  for (const auto& [label, value] : p.companions)
    t4_->append(series(label, QString::fromStdString(label) + " estimate"), t, value);
  // A lagged companion's estimates, each at the frame it is for (behind the others by its lag).
  for (const auto& l : p.late)
    t4_->append(series(l.label, QString::fromStdString(l.label) + " estimate (lagged)"), l.t_s,
                l.estimate_c);
  for (int i = 0; i < 4; ++i) nodes_->append(i, t, p.node_c[i]);
  pressure_->append(0, t, p.pressure_kpa);
  pressure_->append(1, t, p.pressure_setpoint_kpa);
  heater_->append(0, t, p.heater_w);
  dirty_ = true;

  test_->setText(QString("%1 of %2: %3")
                     .arg(p.test_index + 1)
                     .arg(p.test_count)
                     .arg(QString::fromStdString(p.test_name)));
  segment_->setText(QString::fromStdString(p.segment_name));
  state_->setText(QString::fromStdString(p.state));
  elapsed_->setText(clock(p.elapsed_s) + " elapsed, " + clock(p.remaining_s) + " left");
  metrics_->setText(QString("RMSE %1 °C, R² %2, MEAN %3 °C over %4 samples (T4 ref %5, est %6)")
                        .arg(num(p.rmse_c, 2), num(p.r2, 3), num(p.mean_c, 2))
                        .arg(p.samples)
                        .arg(num(p.reference_c, 2), num(p.estimate_c, 2)));
  int failed = 0;
  limits_->setRowCount(static_cast<int>(p.limits.size()));
  for (int i = 0; i < static_cast<int>(p.limits.size()); ++i) {
    const auto& l = p.limits[static_cast<std::size_t>(i)];
    failed += l.passed ? 0 : 1;
    const QString cells[] = {QString::fromStdString(l.limit.describe()), num(l.value, 3),
                             l.passed ? "pass" : "FAIL"};
    for (int col = 0; col < 3; ++col) {
      auto* item = limits_->item(i, col);
      if (!item) limits_->setItem(i, col, item = new QTableWidgetItem);
      item->setText(cells[col]);
      item->setForeground(col == 2 ? (l.passed ? QColor(27, 120, 55) : QColor(190, 30, 30))
                                   : palette().color(QPalette::Text));
    }
  }
  verdict_->setText(p.limits.empty() ? "no acceptance limits"
                    : failed == 0    ? "<span style='color:#1b7837'><b>passing</b></span>"
                                     : QString("<span style='color:#be1e1e'><b>%1 of %2 limits "
                                                  "failing</b></span>")
                                        .arg(failed)
                                        .arg(p.limits.size()));
  // Freshness: a stale instrument is lost, whatever the reason (docs/campaign.md).
  QStringList stale;
  for (const auto& st : p.instruments) {
    if (st.stale)
      stale << QString("%1 (no fresh reading for %2 s)")
                   .arg(QString::fromStdString(st.role))
                   .arg(num(st.age_s, 0));
  }
  links_->setText(stale.isEmpty() ? "every reading fresh"
                                  : "<span style='color:#be1e1e'><b>STALE: " + stale.join(", ") +
                                        "</b></span>");
  updateCampaign(p);
  emit progressed(p);
}

void RunPage::updateCampaign(const bench::Progress& p) {
  // Bench time: the tests before this one by their profiles, this one as far as it is, and what
  // is left of it (a soak that waits for the air makes it longer) and of the tests after it.
  const auto n = static_cast<int>(test_seconds_.size());
  double done = p.elapsed_s, left = p.remaining_s;
  for (int j = 0; j < n; ++j) {
    if (j < p.test_index) done += test_seconds_[static_cast<std::size_t>(j)];
    if (j > p.test_index) left += test_seconds_[static_cast<std::size_t>(j)];
  }
  const double total = done + left;
  done_s_ = done;
  QString text = QString("%1 % done, %2 of %3 bench time left")
                     .arg(total > 0.0 ? std::floor(100.0 * done / total) : 0.0, 0, 'f', 0)
                     .arg(clock(left), clock(total));
  // The wall clock: at the pace the campaign has run since it started (a simulated campaign
  // runs faster than the chamber's clock, a real one at its pace).
  if (done_at_start_ < 0.0) done_at_start_ = done;
  const double wall_s = static_cast<double>(wall_.elapsed()) / 1000.0;
  const double pace = wall_s > 2.0 ? (done - done_at_start_) / wall_s : 0.0;
  if (pace > 0.0 && left > 0.0) {
    const auto eta = QDateTime::currentDateTime().addSecs(static_cast<qint64>(left / pace));
    text += QString("; at this pace (x%1) about %2 of wall time, done by %3")
                .arg(pace, 0, 'f', pace < 10.0 ? 1 : 0)
                .arg(clock(left / pace), eta.toString("HH:mm"));
  }
  campaign_->setText(text);
}

QString RunPage::campaignText() const { return campaign_->text(); }

QString RunPage::instrumentsText() const { return links_->text(); }

void RunPage::onEvent(const bench::RunEvent& e) {
  const int row = events_->rowCount();
  events_->insertRow(row);
  const QString cells[] = {QString::number(e.test_index + 1), QString::number(e.t_s, 'f', 1),
                           QString::fromStdString(e.kind), QString::fromStdString(e.message)};
  const QColor colour = eventColour(e.kind);
  for (int col = 0; col < 4; ++col) {
    auto* item = new QTableWidgetItem(cells[col]);
    if (colour != QColor(150, 150, 150)) item->setForeground(colour);
    events_->setItem(row, col, item);
  }
  events_->scrollToBottom();
  if (eventStyle(e.kind) != EventStyle::kNone) {
    if (e.test_index == current_test_ || current_test_ < 0) {
      for (auto* c : {t4_, nodes_, pressure_, heater_}) c->addMarker(e.t_s, eventColour(e.kind));
    }
  }
}

QString RunPage::verdictTitle() const { return verdict_title_->text(); }
QString RunPage::verdictText() const { return verdict_->text(); }

void RunPage::onFinished(int code, const QString& message) {
  last_code_ = code;
  if (!message.isEmpty()) log_->appendPlainText(message);
  const char* what = code == 0   ? "finished: every test passed"
                     : code == 4 ? "finished: a test failed its acceptance limits"
                     : code == 5 ? "aborted"
                     : code == 6 ? "stopped: instrument error"
                     : code == 7 ? "invalid (overload): the machine could not keep up"
                     : code == 8 ? "SAFE STATE NOT CONFIRMED: check the chamber"
                     : code == 3 ? "not started: the campaign file has a problem"
                                 : "stopped";
  state_->setText(QString("%1 (exit code %2)").arg(what).arg(code));
  // The campaign's end: its verdict, no longer "so far".
  verdict_title_->setText("<b>Verdict</b>");
  verdict_->setText(code == 0   ? "<span style='color:#1b7837'><b>campaign passed</b></span>"
                    : code == 4 ? "<span style='color:#be1e1e'><b>campaign failed its acceptance "
                                  "limits</b></span>"
                                : QString("<b>not judged</b>: %1").arg(what));
  if (progress_count_ > 0) {
    const double bench = done_s_;
    campaign_->setText(
        QString("%1: %2 test(s), %3 of bench time in %4 of wall time")
            .arg(code == 0 || code == 4 ? "finished" : "ended")
            .arg(last_.test_index + 1)
            .arg(clock(bench), clock(static_cast<double>(wall_.elapsed()) / 1000.0)));
  }
  for (auto* c : {t4_, nodes_, pressure_, heater_}) c->redraw();
  updateButtons();
  emit runActive(false);
  emit finished(code);
}

}  // namespace tvac::gui
