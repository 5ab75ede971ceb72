#include "estimator/frame_clock.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tvac::estimator {

FrameClock::FrameClock(double period_s) : period_s_(period_s) {
  if (!(period_s > 0.0)) throw std::invalid_argument("frame clock: the period must be positive");
}

void FrameClock::restart(double payload_s, double bench_s) {
  p0_ = payload_s;
  b0_ = bench_s;
  sb_ = sp_ = sbb_ = sbp_ = span_ = 0.0;
  n_ = 0;
  drift_ = 0.0;
  rate_ = 1.0;
}

FrameClock::Placed FrameClock::place(std::uint64_t payload_ms, double bench_s) {
  const double payload_s = static_cast<double>(payload_ms) / 1000.0;
  Placed out;
  if (!have_ || payload_ms <= last_ms_) {
    if (have_) out.missed = -1;
    restart(payload_s, bench_s);
  } else {
    const double step = static_cast<double>(payload_ms - last_ms_) / 1000.0;  // payload seconds
    if (step >= 1.9 * period_s_) out.missed = std::lround(step / period_s_) - 1;
    out.dt_s = step / rate_;
  }
  have_ = true;
  last_ms_ = payload_ms;
  // The fit: payload time against bench time, both from the fit's first frame.
  const double b = bench_s - b0_, p = payload_s - p0_;
  ++n_;
  sb_ += b;
  sp_ += p;
  sbb_ += b * b;
  sbp_ += b * p;
  span_ = std::max(span_, b);
  const double nn = static_cast<double>(n_);
  const double var = sbb_ - sb_ * sb_ / nn;
  if (n_ >= kMinFrames && span_ >= kMinSpan_s && var > 0.0) {
    const double slope = (sbp_ - sb_ * sp_ / nn) / var;
    drift_ = slope - 1.0;
    // Applied only when it matters (0.01 % is 0.1 ms on a 1 s frame), and in steps of 1e-5, so
    // that a refit does not change every step's length a little (each length is a model the
    // Kalman filter builds): a perfect clock's steps stay the stamps' own.
    const bool applies = std::abs(drift_) >= kMinDrift && std::abs(drift_) <= kMaxDrift;
    rate_ = applies ? 1.0 + std::round(drift_ / 1e-5) * 1e-5 : 1.0;
  }
  return out;
}

}  // namespace tvac::estimator
