#pragma once
/// One instrument as the tick sees it during a run (issue #28): its I/O worker, a copy of what its
/// last job left of it (state, counters, identity), and jobs posted to it whose results come back
/// to the tick's thread through the run's Mailbox. The tick never waits inside a driver: it posts,
/// gathers what has finished, and goes on, so a stalled instrument costs only its own readings.
///
/// Thread contract: everything here from the tick's thread, but the work a job does, which runs
/// on the worker's; a job's `work` is the only code that touches the instrument during a run.

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <utility>

#include "bench/instruments.h"
#include "bench/io_worker.h"
#include "bench/roles.h"

namespace tvac::bench {

/// What finished jobs leave for the tick's thread, per role, in the order they finished. The tick
/// hands them out in role order (chamber, gauge, reference, payload), so what the record gets,
/// and in which order, does not depend on which instrument happened to answer first.
class Mailbox {
 public:
  void push(Role role, std::function<void()> delivery);
  /// Runs what is there for `role`, in order.
  void deliver(Role role);
  void deliverAll();
  /// Waits until there is something for `role`, or until `deadline`; true if there is.
  bool waitFor(Role role, std::chrono::steady_clock::time_point deadline);

 private:
  std::mutex mutex_;
  std::condition_variable arrived_;
  PerRole<std::deque<std::function<void()>>> queues_;
};

/// When a job ended, as the run's clock reads it (bench seconds since the run's start, real
/// seconds), and the instrument's lifecycle state then.
struct Stamp {
  double t_s = 0.0, real_s = 0.0;
  drivers::LifecycleState state = drivers::LifecycleState::kUnconfigured;
};

class Link {
 public:
  Link(Role role, drivers::Instrument& device, Mailbox& mailbox, std::function<Stamp()> stamp);
  ~Link();

  Role role() const { return role_; }
  /// `work()` on the worker (it may use the instrument), then `then(result, stamp)` on the tick's
  /// thread at the next delivery for this role.
  template <typename Work, typename Then>
  void post(Work work, Then then) {
    worker_.post([this, work, then]() mutable {
      auto result = work();
      deliver(std::move(result), then);
    });
  }
  /// Runs `work()` on the worker whenever it has no job, for as long as the link is up (the
  /// payload's stream in real time): `work` returns an optional result, delivered like a job's
  /// through `then` when it has one.
  template <typename Work, typename Then>
  void stream(Work work, Then then) {
    worker_.setIdleTask([this, work, then]() mutable {
      if (!up()) return false;  // closed until a reconnect: nothing to read
      auto result = work();
      if (!result) {
        takeSnapshot();
        return true;
      }
      deliver(std::move(*result), then);
      return true;
    });
  }
  /// `work()` on the worker, waited for: what the pre-check and the safe state do step by step.
  template <typename Work>
  auto call(Work work) -> decltype(work()) {
    std::optional<decltype(work())> out;
    worker_.post([&] {
      out.emplace(work());
      takeSnapshot();
    });
    worker_.drain();
    return std::move(*out);
  }
  /// Every job posted so far has run (and left its delivery); with a deadline, gives up there.
  bool drain(std::optional<std::chrono::steady_clock::time_point> deadline = std::nullopt) {
    return worker_.drain(deadline);
  }
  bool busy() const { return worker_.pending() > 0; }
  Mailbox& mailbox() { return mailbox_; }

  /// The instrument as its last job left it.
  DeviceSnapshot snapshot() const;
  /// Its transport is open (a broken link stays closed until a reconnect succeeds).
  bool up() const { return snapshot().state != drivers::LifecycleState::kError; }
  /// Called by the worker after a job or an idle run.
  void takeSnapshot();

 private:
  template <typename Result, typename Then>
  void deliver(Result result, Then& then) {
    takeSnapshot();
    Stamp at = stamp_();
    at.state = snapshot().state;
    mailbox_.push(
        role_, [then, result = std::move(result), at]() mutable { then(std::move(result), at); });
  }

  Role role_;
  drivers::Instrument& device_;
  Mailbox& mailbox_;
  std::function<Stamp()> stamp_;
  mutable std::mutex snapshot_mutex_;
  DeviceSnapshot snapshot_;
  IoWorker worker_;  // last: its thread ends before the rest goes
};

}  // namespace tvac::bench
