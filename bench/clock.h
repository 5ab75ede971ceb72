#pragma once
/// One clock interface for the bench (DESIGN.md, "Time"): a real monotonic clock, optionally
/// accelerated to match a simulator's --speed, and a lockstep clock that moves only when the
/// bench asks it to, taking the simulators with it.

#include <chrono>
#include <functional>
#include <thread>

namespace tvac::bench {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Seconds of bench time since the clock started.
  virtual double now_s() const = 0;
  /// Waits until bench time t_s (returns at once if it has passed).
  virtual void sleepUntil(double t_s) = 0;
  /// Real seconds until bench time t_s (<= 0 once passed); a lockstep clock has no real wait.
  virtual double realSecondsUntil(double t_s) const = 0;
  /// Real seconds since the clock started. A lockstep clock stands for a run at speed 1 and
  /// answers its bench time.
  virtual double realNow_s() const = 0;
  /// Lockstep: time stands still until the bench moves it, so the bench waits for every
  /// instrument's answer to the present before it does (real time waits for no one).
  virtual bool lockstep() const { return false; }
};

/// steady_clock, scaled: `speed` bench seconds per real second.
class RealClock final : public Clock {
 public:
  explicit RealClock(double speed = 1.0)
      : speed_(speed), start_(std::chrono::steady_clock::now()) {}
  double now_s() const override {
    return speed_ *
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  void sleepUntil(double t_s) override {
    const auto real = start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(t_s / speed_));
    std::this_thread::sleep_until(real);
  }
  double realSecondsUntil(double t_s) const override { return (t_s - now_s()) / speed_; }
  double realNow_s() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  double speed_;
  std::chrono::steady_clock::time_point start_;
};

/// Lockstep (as ArduPilot SITL and Gazebo run): time moves only when the bench has done with
/// the present. sleepUntil() jumps there and calls `advance`, which moves the simulators' clock
/// to the same instant and returns once they have served it (their replies and telemetry due by
/// then written), so a run is as fast as the machine allows, never behind, and reproducible.
/// With `max_speed` > 0 it also goes no faster than that many bench seconds per real second
/// (to watch a run): the record is the same, only the pace differs.
class LockstepClock final : public Clock {
 public:
  explicit LockstepClock(std::function<void(double)> advance, double max_speed = 0.0)
      : on_advance_(std::move(advance)),
        max_speed_(max_speed),
        start_(std::chrono::steady_clock::now()) {}
  double now_s() const override { return t_s_; }
  void sleepUntil(double t_s) override {
    if (t_s > t_s_) t_s_ = t_s;
    on_advance_(t_s_);
    if (max_speed_ > 0.0) {
      std::this_thread::sleep_until(start_ +
                                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(t_s_ / max_speed_)));
    }
  }
  double realSecondsUntil(double) const override { return 0.0; }
  double realNow_s() const override { return t_s_; }
  bool lockstep() const override { return true; }

 private:
  std::function<void(double)> on_advance_;
  double max_speed_;
  std::chrono::steady_clock::time_point start_;
  double t_s_ = 0.0;
};

}  // namespace tvac::bench
