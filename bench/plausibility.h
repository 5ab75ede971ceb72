#pragma once
/// The last line of defence against a reply taken for another's (docs/protocols.md, "Confirmed
/// reads"): a reading that implies a faster change since the last trusted one than the chamber
/// can make (its [chamber] rates, with a margin, plus the instrument's noise) is not taken. Three
/// such readings in a row that agree with each other are a new level, not an accident: taken.
/// Pure: values and times come in as arguments.

#include <cmath>
#include <limits>

namespace tvac::bench {

class Plausibility {
 public:
  /// `rate_per_s`: the fastest change the quantity can make; `noise`: what two readings of one
  /// instant may differ by; `relative`: a share of the value added to it (a gauge's error).
  Plausibility(double rate_per_s, double noise, double relative = 0.0)
      : rate_(rate_per_s), noise_(noise), relative_(relative) {}

  /// True when `v` at `t_s` may follow the last trusted reading (and becomes it).
  bool accept(double v, double t_s);

 private:
  bool near(double a, double b, double dt) const {
    const double allowed =
        noise_ + relative_ * std::max(std::abs(a), std::abs(b)) + rate_ * std::max(dt, 0.0);
    return std::abs(a - b) <= allowed;
  }
  double rate_, noise_, relative_;
  double trusted_ = std::numeric_limits<double>::quiet_NaN(), trusted_t_ = 0.0;
  double doubted_ = std::numeric_limits<double>::quiet_NaN(), doubted_t_ = 0.0;
  int doubts_ = 0;  // rejected readings in a row that agree with each other
};

inline bool Plausibility::accept(double v, double t_s) {
  if (!std::isfinite(v)) return true;  // "no value" is judged elsewhere
  if (!std::isfinite(trusted_) || near(v, trusted_, t_s - trusted_t_)) {
    trusted_ = v;
    trusted_t_ = t_s;
    doubts_ = 0;
    return true;
  }
  doubts_ = doubts_ > 0 && near(v, doubted_, t_s - doubted_t_) ? doubts_ + 1 : 1;
  doubted_ = v;
  doubted_t_ = t_s;
  if (doubts_ >= 3) {  // a new level that keeps being read: the chamber did move
    trusted_ = v;
    trusted_t_ = t_s;
    doubts_ = 0;
    return true;
  }
  return false;
}

}  // namespace tvac::bench
