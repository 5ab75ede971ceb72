#pragma once
/// Each instrument's driver, connection, identity, state, last reading and error counters;
/// connect and disconnect outside a run (the bench's InstrumentSession on a worker thread); the
/// "simulate" switch starts the simulators for every instrument, here and for runs. During a run
/// the table shows what the run's sequencer reports.

#include <QWidget>
#include <vector>

#include "bench/sequencer.h"
#include "bench/simulators.h"

class QCheckBox;
class QPushButton;
class QTableWidget;
class QTimer;
class QLabel;

namespace tvac::gui {

class SessionWorker;

class InstrumentsPage : public QWidget {
  Q_OBJECT

 public:
  explicit InstrumentsPage(QWidget* parent = nullptr);

  bool simulate() const;
  void setSimulate(bool on);
  void setCampaign(const std::optional<campaign::Campaign>& campaign);
  /// Shows statuses (from the session, or from a running run's progress).
  void showStatuses(const std::vector<bench::InstrumentStatus>& statuses);
  /// A run takes the instruments: the session disconnects and the buttons wait.
  void setRunActive(bool active);
  void connectInstruments();
  void disconnectInstruments();
  QTableWidget* table() const { return table_; }
  /// How this program starts simulators (tvac-bench-gui: apps/start_simulators.h).
  void setSimulatorStarter(bench::StartSimulators start) { start_simulators_ = std::move(start); }

 signals:
  void simulateChanged(bool on);

 private:
  bench::StartSimulators start_simulators_;
  std::optional<campaign::Campaign> campaign_;
  QCheckBox* simulate_;
  QPushButton* connect_;
  QPushButton* disconnect_;
  QLabel* note_;
  QTableWidget* table_;
  QTimer* poll_;
  SessionWorker* session_;
  bool run_active_ = false;
};

}  // namespace tvac::gui
