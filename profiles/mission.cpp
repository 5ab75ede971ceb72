#include "profiles/mission.h"

#include <cmath>
#include <stdexcept>

#include "profiles/isa.h"

namespace tvac::profiles {
namespace {
constexpr double kG0 = 9.80665;
}

MissionScenario scenarioI() { return {"Scenario I", 30000.0, 8500.0, 120.0, 1200.0}; }
MissionScenario scenarioII() { return {"Scenario II", 10000.0, 8500.0, 80.0, 1500.0}; }

MissionTrajectory::MissionTrajectory(MissionScenario scenario) : s_(std::move(scenario)) {
  if (!(s_.apogee_m > s_.wing_altitude_m && s_.wing_altitude_m > 0.0)) {
    throw std::invalid_argument(s_.name + ": needs apogee > wing altitude > 0");
  }
  if (!(s_.total_s > s_.ballistic_s && s_.ballistic_s > 0.0)) {
    throw std::invalid_argument(s_.name + ": needs total flight time > ballistic time > 0");
  }
  const double fall_s = std::sqrt(2.0 * (s_.apogee_m - s_.wing_altitude_m) / kG0);
  t_apogee_s_ = s_.ballistic_s - fall_s;
  if (!(t_apogee_s_ > 0.0)) {
    throw std::invalid_argument(s_.name + ": a free fall from apogee to the wing altitude takes " +
                                std::to_string(fall_s) + " s, longer than the ballistic time");
  }
}

double MissionTrajectory::altitude_m(double t) const {
  if (t <= 0.0 || t >= s_.total_s) return 0.0;
  if (t <= t_apogee_s_) {
    const double r = 1.0 - t / t_apogee_s_;
    return s_.apogee_m * (1.0 - r * r);
  }
  if (t <= s_.ballistic_s) {
    const double dt = t - t_apogee_s_;
    return s_.apogee_m - 0.5 * kG0 * dt * dt;
  }
  const double glide = (t - s_.ballistic_s) / (s_.total_s - s_.ballistic_s);
  return s_.wing_altitude_m * (1.0 - glide);
}

Demand MissionTrajectory::demand(double t) const {
  Demand d;
  d.altitude_m = altitude_m(t);
  const auto a = isaAtGeometric(d.altitude_m);
  d.temperature_c = a.temperature_k - 273.15;
  d.pressure_kpa = a.pressure_pa / 1000.0;
  return d;
}

}  // namespace tvac::profiles
