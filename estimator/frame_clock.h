#pragma once
/// Payload frames on the bench's time. A payload stamps each frame with its own clock, which
/// may run fast or slow against the bench's (drift) and whose frames need not come on a grid
/// (jitter). The frame clock turns the stamps into the estimator's steps: each step is the
/// stamps' difference in bench seconds, the payload's clock rate fitted against the bench times
/// at which the frames were taken (least squares over the test, so that the bench's own reading
/// delays average out). Frames missing from the payload's stream are counted as the offline
/// replay counts them: a step of 1.9 periods or more is a gap. Pure arithmetic on the times it is
/// given: live and a replay of the record place the same frames the same way.
#include <cstddef>
#include <cstdint>

namespace tvac::estimator {

class FrameClock {
 public:
  /// `period_s`: the payload's nominal period, on its own clock.
  explicit FrameClock(double period_s);

  struct Placed {
    long missed = 0;    ///< frames missing before this one; -1: the payload restarted
    double dt_s = 0.0;  ///< bench seconds since the frame before (0 for the first, a restart)
  };
  /// Places a frame stamped `payload_ms` on the payload's clock, taken at bench time `bench_s`.
  Placed place(std::uint64_t payload_ms, double bench_s);

  /// The payload clock's rate against the bench's, less one: +0.01 runs 1 % fast. 0 until the
  /// fit has kMinFrames frames over kMinSpan_s.
  double drift() const { return drift_; }
  /// Frames in the current fit (since the start or the last restart).
  std::size_t frames() const { return n_; }
  /// A fitted rate outside this is not a clock's drift but a wrong period or stamp unit: the
  /// rate is held at 1 and drift() says what was fitted.
  static constexpr double kMaxDrift = 0.05;
  /// A fitted drift below this is taken as none (the steps are the stamps').
  static constexpr double kMinDrift = 1e-4;
  static constexpr std::size_t kMinFrames = 10;
  static constexpr double kMinSpan_s = 60.0;

 private:
  void restart(double payload_s, double bench_s);
  double period_s_;
  bool have_ = false;
  std::uint64_t last_ms_ = 0;
  // The fit, on times relative to its first frame: payload = a + rate * bench.
  double p0_ = 0.0, b0_ = 0.0;
  double sb_ = 0.0, sp_ = 0.0, sbb_ = 0.0, sbp_ = 0.0, span_ = 0.0;
  std::size_t n_ = 0;
  double drift_ = 0.0, rate_ = 1.0;
};

}  // namespace tvac::estimator
