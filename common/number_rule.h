#pragma once
/// One rule for numbers in every file and option (docs/formats.md, "Numbers"): finite, and
/// within a documented range with its unit. A Range says which, and how to say it in a message.
/// Header-only: the pure modules (the estimator's settings checks) use it without I/O.

#include <cmath>
#include <string>
#include <string_view>

#include "common/number_text.h"

namespace tvac {

struct Range {
  double min;
  double max;
  std::string_view unit;  ///< "s", "°C", "" for a pure number
  bool min_open = false;  ///< (min, ...: min itself is out
  bool max_open = false;

  bool contains(double v) const {
    return (min_open ? v > min : v >= min) && (max_open ? v < max : v <= max);
  }
  /// "in (0, 60] s"
  std::string text() const {
    std::string s = std::string("in ") + (min_open ? "(" : "[") + shortText(min) + ", " +
                    shortText(max) + (max_open ? ")" : "]");
    if (!unit.empty()) s += " " + std::string(unit);
    return s;
  }
  /// "is 1e+300 s; must be in (0, 60] s" (or "must be a finite number" for NaN or infinity).
  std::string complaint(double v) const {
    if (!std::isfinite(v)) return "must be a finite number " + text() + ", got " + shortText(v);
    return "is " + shortText(v) + (unit.empty() ? "" : " " + std::string(unit)) + "; must be " +
           text();
  }
};

/// Ranges shared by the readers (docs/formats.md lists them all).
namespace ranges {
inline constexpr Range kTemperatureC{-273.15, 1000.0, "°C"};  ///< any temperature on Earth's bench
inline constexpr Range kPressureKpa{0.0, 200.0, "kPa"};
inline constexpr Range kDurationS{0.0, 7.0 * 86400.0, "s", true};  ///< a segment: (0, 7 days]
}  // namespace ranges

}  // namespace tvac
