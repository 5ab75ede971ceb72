#pragma once
/// One instrument's I/O on a thread of its own (issue #28: one stalled instrument never blocks the
/// others). Jobs run one at a time in the order they were posted, so the chamber's writes keep
/// their order; between jobs an idle task may run (the payload's telemetry stream in real time).
/// What a job found goes back to the tick's thread through the run's Mailbox (bench/link.h).
///
/// Thread contract: post(), setIdleTask() and drain() from one thread (the tick's); the jobs and
/// the idle task run on the worker's own thread.

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

namespace tvac::bench {

class IoWorker {
 public:
  IoWorker();
  /// Finishes the job in hand, drops those still waiting, and joins the thread.
  ~IoWorker();
  IoWorker(const IoWorker&) = delete;
  IoWorker& operator=(const IoWorker&) = delete;

  void post(std::function<void()> job);
  /// Run whenever no job waits; it returns false when it found nothing to do (the worker then
  /// waits up to 20 ms, or until a job is posted, before it runs it again). Empty: none.
  void setIdleTask(std::function<bool()> task);
  /// Waits until every job posted so far has run (not the idle task); with a deadline, gives up
  /// there. True when they have all run.
  bool drain(std::optional<std::chrono::steady_clock::time_point> deadline = std::nullopt);
  /// Jobs waiting or running.
  std::size_t pending() const;

 private:
  void loop();

  mutable std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::deque<std::function<void()>> jobs_;
  std::function<bool()> idle_;
  std::size_t running_ = 0;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace tvac::bench
