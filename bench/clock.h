#pragma once
/// One clock interface for the bench (DESIGN.md, "Time"): a real monotonic clock, optionally
/// accelerated to match a simulator's --speed, and a stepped clock for tests.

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
  /// Real seconds until bench time t_s (<= 0 once passed); a stepped clock has no real wait.
  virtual double realSecondsUntil(double t_s) const = 0;
  /// Real seconds since the clock started. A stepped clock stands for a run at speed 1 and
  /// answers its bench time.
  virtual double realNow_s() const = 0;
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

/// Moves only when told: sleepUntil() jumps there and calls the hook (a test drives a
/// simulator's manual clock with it).
class SteppedClock final : public Clock {
 public:
  template <typename F>
  explicit SteppedClock(F&& on_advance) : on_advance_(std::forward<F>(on_advance)) {}
  double now_s() const override { return t_s_; }
  void sleepUntil(double t_s) override {
    if (t_s > t_s_) t_s_ = t_s;
    on_advance_(t_s_);
  }
  double realSecondsUntil(double) const override { return 0.0; }
  double realNow_s() const override { return t_s_; }

 private:
  std::function<void(double)> on_advance_;
  double t_s_ = 0.0;
};

}  // namespace tvac::bench
