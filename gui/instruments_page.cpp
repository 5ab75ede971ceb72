#include "gui/instruments_page.h"

#include <QCheckBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>
#include <cmath>

#include "gui/bench_worker.h"

namespace tvac::gui {
namespace {

const QStringList kColumns = {"role",          "driver",          "connection",    "state",
                              "fresh",         "identity",        "reading",       "requests",
                              "timeouts",      "bad replies",     "device errors", "late replies",
                              "skipped lines", "settings re-set", "hang-ups",      "reconnects",
                              "last error"};
constexpr int kFreshColumn = 4;

}  // namespace

InstrumentsPage::InstrumentsPage(QWidget* parent)
    : QWidget(parent),
      simulate_(new QCheckBox("Simulate all instruments (tvac-sim on pseudo-terminals)")),
      connect_(new QPushButton("Connect")),
      disconnect_(new QPushButton("Disconnect")),
      note_(new QLabel),
      table_(new QTableWidget(4, static_cast<int>(kColumns.size()))),
      poll_(new QTimer(this)),
      session_(new SessionWorker(this)) {
  table_->setHorizontalHeaderLabels(kColumns);
  table_->verticalHeader()->setVisible(false);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setStretchLastSection(true);
  const char* roles[] = {"chamber", "gauge", "reference", "payload"};
  for (int r = 0; r < 4; ++r) table_->setItem(r, 0, new QTableWidgetItem(roles[r]));
  simulate_->setChecked(true);
  disconnect_->setEnabled(false);
  note_->setWordWrap(true);

  auto* buttons = new QHBoxLayout;
  buttons->addWidget(simulate_);
  buttons->addStretch(1);
  buttons->addWidget(connect_);
  buttons->addWidget(disconnect_);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(buttons);
  layout->addWidget(note_);
  layout->addWidget(table_, 1);

  poll_->setInterval(1000);
  connect(poll_, &QTimer::timeout, session_, &SessionWorker::poll);
  connect(simulate_, &QCheckBox::toggled, this, &InstrumentsPage::simulateChanged);
  connect(connect_, &QPushButton::clicked, this, &InstrumentsPage::connectInstruments);
  connect(disconnect_, &QPushButton::clicked, this, &InstrumentsPage::disconnectInstruments);
  connect(session_, &SessionWorker::statuses, this, [this](const auto& st) {
    if (!run_active_) showStatuses(st);
  });
  connect(session_, &SessionWorker::failed, this, [this](const QString& why) {
    note_->setText("<span style='color:#be1e1e'>" + why.toHtmlEscaped() + "</span>");
    poll_->stop();
    connect_->setEnabled(campaign_.has_value() && !run_active_);
    disconnect_->setEnabled(false);
  });
  setCampaign(std::nullopt);
}

bool InstrumentsPage::simulate() const { return simulate_->isChecked(); }
void InstrumentsPage::setSimulate(bool on) { simulate_->setChecked(on); }

void InstrumentsPage::setCampaign(const std::optional<campaign::Campaign>& campaign) {
  campaign_ = campaign;
  connect_->setEnabled(campaign_.has_value() && !run_active_ && !poll_->isActive());
  if (!campaign_) {
    note_->setText("Open a valid campaign to see its instruments.");
    return;
  }
  note_->setText("Connect identifies each instrument and reads it once a second.");
  std::vector<bench::InstrumentStatus> st;
  for (const auto& role : {"chamber", "gauge", "reference", "payload"}) {
    bench::InstrumentStatus s;
    s.role = role;
    s.driver = campaign_->instruments.at(role).driver;
    s.connection = campaign_->instruments.at(role).connection;
    s.state = "not connected";
    st.push_back(s);
  }
  showStatuses(st);
}

void InstrumentsPage::connectInstruments() {
  if (!campaign_ || run_active_) return;
  note_->setText(simulate() ? "Starting the simulators and connecting..." : "Connecting...");
  if (simulate() && !start_simulators_) {
    note_->setText("This program cannot simulate instruments: clear the simulate switch.");
    return;
  }
  session_->connectInstruments(*campaign_,
                               simulate() ? start_simulators_ : bench::StartSimulators{});
  poll_->start();
  connect_->setEnabled(false);
  disconnect_->setEnabled(true);
}

void InstrumentsPage::disconnectInstruments() {
  poll_->stop();
  session_->disconnectInstruments();
  connect_->setEnabled(campaign_.has_value() && !run_active_);
  disconnect_->setEnabled(false);
  note_->setText("Disconnected.");
}

void InstrumentsPage::setRunActive(bool active) {
  run_active_ = active;
  if (active && session_->connected()) disconnectInstruments();
  connect_->setEnabled(!active && campaign_.has_value());
  disconnect_->setEnabled(false);
  simulate_->setEnabled(!active);
  if (active) note_->setText("A run holds the instruments: this table shows what it reports.");
}

void InstrumentsPage::showStatuses(const std::vector<bench::InstrumentStatus>& statuses) {
  for (const auto& s : statuses) {
    int row = -1;
    for (int r = 0; r < 4; ++r)
      if (table_->item(r, 0)->text().toStdString() == s.role) row = r;
    if (row < 0) continue;
    const auto& c = s.counters;
    // During a run: the age of the last fresh reading, and whether it is past its bound.
    const QString fresh = !std::isfinite(s.age_s) ? QString("-")
                          : s.stale               ? QString("STALE %1 s").arg(s.age_s, 0, 'f', 0)
                                                  : QString("%1 s ago").arg(s.age_s, 0, 'f', 1);
    const QStringList cells = {QString::fromStdString(s.role),
                               QString::fromStdString(s.driver),
                               QString::fromStdString(s.connection),
                               QString::fromStdString(s.state),
                               fresh,
                               QString::fromStdString(s.identity),
                               QString::fromStdString(s.reading.empty() ? "-" : s.reading),
                               QString::number(c.requests),
                               QString::number(c.timeouts),
                               QString::number(c.bad_replies),
                               QString::number(c.device_errors),
                               QString::number(c.late_replies),
                               QString::number(c.foreign_lines),
                               QString::number(c.reasserted),
                               QString::number(c.hangups),
                               QString::number(c.reconnects),
                               QString::fromStdString(s.error)};
    const int last_error_column = static_cast<int>(cells.size()) - 1;
    for (int col = 0; col < cells.size(); ++col) {
      auto* item = table_->item(row, col);
      if (!item) table_->setItem(row, col, item = new QTableWidgetItem);
      item->setText(cells[col]);
      const bool bad = s.state == "error" || (col == last_error_column && !s.error.empty()) ||
                       (col == kFreshColumn && s.stale);
      item->setForeground(bad ? QColor(190, 30, 30) : palette().color(QPalette::Text));
    }
  }
}

}  // namespace tvac::gui
