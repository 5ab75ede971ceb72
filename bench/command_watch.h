#pragma once
/// What the bench did not command (issue #28): the chamber's set points as it reads them back
/// against those the bench wrote last. A controller profile started at the panel, a set point
/// typed in, a loop another program drives: its set point moves away from the bench's. Off by
/// more than the set points' resolution on two readings in a row is an `uncommanded` event (and,
/// with [run] uncommanded = "abort", the run's end); back to what was written, another.

#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "drivers/instrument.h"

namespace tvac::bench {

class CommandWatch {
 public:
  /// The bench wrote these set points and the chamber took them (pressure NaN: no loop).
  void commanded(double air_c, double pressure_kpa);
  /// A reading of the chamber; returns an event's text when the chamber starts or stops
  /// following something else than the bench.
  std::optional<std::string> check(const drivers::ChamberReading& r);
  bool diverted() const { return diverted_; }

 private:
  static constexpr double kTolerance = 0.05;  // °C / kPa: the set points' resolution (Espec 0.1)
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double air_c_ = kNaN, pressure_kpa_ = kNaN;
  int off_readings_ = 0;
  bool diverted_ = false;
};

}  // namespace tvac::bench
