#include "bench/command_watch.h"

#include "common/number_text.h"

namespace tvac::bench {

void CommandWatch::commanded(double air_c, double pressure_kpa) {
  air_c_ = air_c;
  pressure_kpa_ = pressure_kpa;
}

std::optional<std::string> CommandWatch::check(const drivers::ChamberReading& r) {
  if (!std::isfinite(air_c_)) return std::nullopt;  // nothing commanded yet
  auto off = [](double got, double want) {
    return std::isfinite(want) && std::isfinite(got) && std::abs(got - want) > kTolerance;
  };
  const bool air_off = off(r.air_setpoint_c, air_c_);
  const bool pressure_off = off(r.pressure_setpoint_kpa, pressure_kpa_);
  off_readings_ = air_off || pressure_off ? off_readings_ + 1 : 0;
  if (!diverted_ && off_readings_ >= 2) {
    diverted_ = true;
    std::string what;
    if (air_off) {
      what = "air set point " + fixedText(r.air_setpoint_c, 2) + " °C, the bench wrote " +
             fixedText(air_c_, 2) + " °C";
    }
    if (pressure_off) {
      what += (what.empty() ? "" : "; ") + std::string("pressure set point ") +
              fixedText(r.pressure_setpoint_kpa, 2) + " kPa, the bench wrote " +
              fixedText(pressure_kpa_, 2) + " kPa";
    }
    return "the chamber follows a set point the bench did not command (a profile or a set "
           "point from its panel?): " +
           what;
  }
  if (diverted_ && off_readings_ == 0) {
    diverted_ = false;
    return std::string("the chamber follows the bench's set points again");
  }
  return std::nullopt;
}

}  // namespace tvac::bench
