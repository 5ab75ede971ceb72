#include "gui/lab_page.h"

#include <QFormLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>
#include <cmath>

#include "common/url.h"
#include "gui/time_chart.h"
#include "lab/secrets.h"

namespace tvac::gui {
namespace {

QString number(double v, int decimals) {
  return std::isfinite(v) ? QString::number(v, 'f', decimals) : QString("-");
}

enum Column {
  kBench,
  kState,
  kCampaign,
  kTest,
  kSegment,
  kLeft,
  kRef,
  kEst,
  kRmse,
  kVerdict,
  kLink,
  kColumns
};

QString clock(double s) {
  if (!std::isfinite(s)) return "-";
  const long t = std::lround(std::max(0.0, s));
  return QString("%1:%2:%3")
      .arg(t / 3600)
      .arg((t / 60) % 60, 2, 10, QChar('0'))
      .arg(t % 60, 2, 10, QChar('0'));
}

}  // namespace

LabPage::LabPage(QWidget* parent)
    : QWidget(parent),
      broker_(new QLineEdit),
      secrets_(new QLineEdit),
      connect_(new QPushButton("&Watch")),
      link_(new QLabel("not watching")),
      table_(new QTableWidget(0, kColumns)),
      chart_(new TimeChart("T4 of the selected bench: reference, estimate, raw T3", "°C")),
      nodes_(new TimeChart("Payload T0-T3 and pressure", "°C", "kPa")),
      timer_(new QTimer(this)) {
  const QSettings settings;
  broker_->setPlaceholderText("mqtt://user@broker.lab:1883");
  broker_->setText(
      settings.value("lab/broker", qEnvironmentVariable("TVAC_LAB_BROKER")).toString());
  secrets_->setPlaceholderText("secrets file (or TVAC_LAB_MQTT_PASSWORD)");
  secrets_->setText(settings.value("lab/secrets").toString());
  auto* form = new QHBoxLayout;
  form->addWidget(new QLabel("Broker"));
  form->addWidget(broker_, 2);
  form->addWidget(new QLabel("Secrets"));
  form->addWidget(secrets_, 1);
  form->addWidget(connect_);
  table_->setHorizontalHeaderLabels({"Bench", "State", "Campaign", "Test", "Segment", "Left",
                                     "T4 ref °C", "Estimate °C", "RMSE °C", "Verdict", "Link"});
  // Each column as wide as what it shows; the campaign (and its payload serial) takes the rest.
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setSectionResizeMode(kCampaign, QHeaderView::Stretch);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->verticalHeader()->hide();
  chart_->addSeries("reference", QColor(30, 30, 30));
  chart_->addSeries("estimate", QColor(200, 40, 40));
  chart_->addSeries("raw T3", QColor(120, 120, 220), false, true);
  const QColor node_colours[] = {QColor(220, 120, 0), QColor(0, 140, 70), QColor(0, 110, 200),
                                 QColor(150, 60, 170)};
  for (int i = 0; i < 4; ++i) nodes_->addSeries(QString("T%1").arg(i), node_colours[i]);
  nodes_->addSeries("pressure", QColor(110, 110, 110), true, true);
  chart_->follow(true);
  nodes_->follow(true);
  auto* charts = new QHBoxLayout;
  charts->addWidget(chart_);
  charts->addWidget(nodes_);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(form);
  layout->addWidget(link_);
  layout->addWidget(table_, 1);
  layout->addLayout(charts, 2);
  connect(connect_, &QPushButton::clicked, this, [this] {
    const QString problem = watch(broker_->text(), secrets_->text());
    if (!problem.isEmpty()) emit message(problem);
  });
  connect(table_, &QTableWidget::itemSelectionChanged, this, [this] {
    const auto rows = table_->selectionModel()->selectedRows();
    if (rows.isEmpty()) return;
    const auto* item = table_->item(rows.front().row(), kBench);
    if (item && item->text() != selected_) {
      selected_ = item->text();
      showHistory();
      if (watcher_) watcher_->follow(selected_.toStdString());
    }
  });
  connect(timer_, &QTimer::timeout, this, &LabPage::refresh);
}

LabPage::~LabPage() = default;

QString LabPage::watch(const QString& url, const QString& secrets_file) {
  timer_->stop();
  watcher_.reset();
  try {
    const auto secrets = lab::loadSecrets(secrets_file.toStdString());
    lab::WatcherOptions o;
    o.broker = url.toStdString();
    o.password = secrets.mqtt_password;
    watcher_ = std::make_unique<lab::LabWatcher>(o);
  } catch (const std::exception& e) {
    link_->setText(QString::fromStdString(e.what()));
    return link_->text();
  }
  QSettings settings;
  settings.setValue("lab/broker", url);
  settings.setValue("lab/secrets", secrets_file);
  if (!selected_.isEmpty()) watcher_->follow(selected_.toStdString());
  timer_->start(1000);
  link_->setText("watching " + QString::fromStdString(tvac::redactedUrl(url.toStdString())));
  return {};
}

void LabPage::selectBench(const QString& bench) {
  for (int r = 0; r < table_->rowCount(); ++r) {
    if (table_->item(r, kBench) && table_->item(r, kBench)->text() == bench) {
      table_->selectRow(r);
      return;
    }
  }
}

void LabPage::refresh() {
  if (!watcher_) return;
  const std::string problem = watcher_->problem();
  link_->setText(problem.empty()
                     ? "watching " +
                           QString::fromStdString(tvac::redactedUrl(broker_->text().toStdString()))
                     : QString::fromStdString(problem));
  showBenches(watcher_->snapshot());
  std::string run;
  const auto samples = watcher_->takeSamples(&run);
  showSamples(run, samples);
}

void LabPage::showHistory() {
  chart_->clearData();
  nodes_->clearData();
  shown_run_.clear();
  history_end_s_ = -1e300;
  for (const auto& b : benches_) {
    if (QString::fromStdString(b.bench) != selected_) continue;
    shown_run_ = b.run;
    for (const auto& p : b.points) {
      chart_->append(0, p.t_s, p.reference_c);
      chart_->append(1, p.t_s, p.estimate_c);
      history_end_s_ = p.t_s;
    }
    chart_->redraw();
  }
}

void LabPage::showSamples(const std::string& run, const std::vector<lab::SamplePoint>& samples) {
  if (run != shown_run_) {
    chart_->clearData();
    nodes_->clearData();
    shown_run_ = run;
    history_end_s_ = -1e300;
  }
  for (const auto& p : samples) {
    if (p.t_s > history_end_s_) {  // the history (from the progress) already has the earlier
      chart_->append(0, p.t_s, p.reference_c);
      chart_->append(1, p.t_s, p.estimate_c);
    }
    chart_->append(2, p.t_s, p.node_c[3]);
    for (int i = 0; i < 4; ++i) nodes_->append(i, p.t_s, p.node_c[i]);
    nodes_->append(4, p.t_s, p.pressure_kpa);
  }
  if (!samples.empty()) {
    chart_->redraw();
    nodes_->redraw();
  }
}

void LabPage::showBenches(const std::vector<lab::BenchView>& all) {
  benches_.clear();
  for (const auto& b : all) {
    if (!(b.state == "offline" && b.silent_s > kForgetOffline_s)) benches_.push_back(b);
  }
  const auto& benches = benches_;
  const bool first = selected_.isEmpty() && !benches.empty();
  if (first) {
    selected_ = QString::fromStdString(benches[0].bench);
    showHistory();
    if (watcher_) watcher_->follow(selected_.toStdString());
  }
  if (table_->rowCount() != static_cast<int>(benches.size()))
    table_->setRowCount(static_cast<int>(benches.size()));
  auto set = [this](int row, int col, const QString& text) {
    auto* item = table_->item(row, col);
    if (!item) {
      table_->setItem(row, col, new QTableWidgetItem(text));
    } else if (item->text() != text) {
      item->setText(text);
    }
  };
  for (int r = 0; r < static_cast<int>(benches.size()); ++r) {
    const auto& b = benches[static_cast<std::size_t>(r)];
    set(r, kBench, QString::fromStdString(b.bench));
    // A finished campaign says how it ended, also once the bench has gone offline.
    set(r, kState,
        b.campaign_verdict.empty()
            ? QString::fromStdString(b.state)
            : QString("%1, campaign %2 (%3/%4 passed)")
                  .arg(QString::fromStdString(b.state), QString::fromStdString(b.campaign_verdict))
                  .arg(b.tests_passed)
                  .arg(b.test_count));
    set(r, kCampaign,
        QString::fromStdString(b.campaign +
                               (b.payload_serial.empty() ? "" : " [" + b.payload_serial + "]")));
    set(r, kTest,
        b.test_index >= 0 ? QString("%1/%2 %3")
                                .arg(b.test_index + 1)
                                .arg(b.test_count)
                                .arg(QString::fromStdString(b.test))
                          : QString("-"));
    set(r, kSegment, QString::fromStdString(b.segment));
    set(r, kLeft, b.state == "running" || b.state == "paused" ? clock(b.remaining_s) : "-");
    set(r, kRef, number(b.reference_c, 1));
    set(r, kEst, number(b.estimate_c, 1));
    set(r, kRmse, number(b.rmse_c, 2));
    set(r, kVerdict, b.verdict.empty() ? QString("-") : QString::fromStdString(b.verdict));
    // Link health: a running bench says something every second.
    const bool quiet = b.state == "running" && b.silent_s > 5.0;
    set(r, kLink,
        b.state == "offline" ? "offline"
        : quiet              ? QString("silent %1 s").arg(b.silent_s, 0, 'f', 0)
                             : QString("ok"));
  }
  if (first) selectBench(selected_);
}

}  // namespace tvac::gui
