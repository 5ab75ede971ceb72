#pragma once
/// The bench off the GUI thread: a campaign run (runCampaign) on a thread of its own, and the
/// instruments' connect/poll/disconnect on another. Everything they report comes back to the
/// GUI thread as queued calls, so the window never waits for an instrument.

#include <QObject>
#include <QString>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "bench/campaign_run.h"
#include "bench/instrument_session.h"

namespace tvac::gui {

class RunWorker : public QObject {
  Q_OBJECT

 public:
  explicit RunWorker(QObject* parent = nullptr);
  ~RunWorker() override;

  /// Starts a run; false if one is running.
  bool start(const bench::RunOptions& options);
  bool running() const { return running_; }
  void pause(bool on) { control_.pause = on; }
  bool paused() const { return control_.pause; }
  void abort();

 signals:
  void progress(const tvac::bench::Progress& p);
  void event(const tvac::bench::RunEvent& e);
  void logLine(const QString& line);
  /// The run's exit code (docs/cli.md) and, for a bad file or a crash of the run, why.
  void finished(int code, const QString& message);

 private:
  void join();
  /// Lockstep has no pace of its own: the run waits while the window has more than a couple of
  /// its progress reports still to draw (it goes as fast as the window, never ahead of it). In
  /// real time the run never waits for the window: reports it has no time for are skipped.
  void deliverProgress(const bench::Progress& p, bool lockstep);
  bench::Control control_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::mutex pending_mutex_;
  std::condition_variable pending_cv_;
  int pending_ = 0;  // progress reports queued to the GUI thread, not yet drawn
};

/// A serial queue of instrument jobs on one thread.
class SessionWorker : public QObject {
  Q_OBJECT

 public:
  explicit SessionWorker(QObject* parent = nullptr);
  ~SessionWorker() override;

  /// `start_simulators` empty: the campaign's own instruments.
  void connectInstruments(const campaign::Campaign& c,
                          const bench::StartSimulators& start_simulators);
  void poll();
  void disconnectInstruments();
  bool connected() const { return connected_; }

 signals:
  void statuses(const std::vector<tvac::bench::InstrumentStatus>& st);
  void failed(const QString& message);

 private:
  void post(std::function<void()> job);
  void loop();

  std::unique_ptr<bench::InstrumentSession> session_;  // used on the worker thread only
  std::atomic<bool> connected_{false};
  std::atomic<bool> poll_pending_{
      false};  // at most one poll queued: a slow device cannot pile them
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace tvac::gui
