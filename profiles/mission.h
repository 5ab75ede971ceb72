#pragma once
/// The rocket-assisted UAV missions of paper Table 4 as altitude-against-time trajectories, and
/// the temperature and pressure they demand of a chamber through the ISA.
///
/// The paper flew a 6-DOF simulation we do not have; this is a documented kinematic
/// reconstruction (docs/profiles.md) with the same four numbers:
///  - ascent (boost and coast) to apogee with the vertical speed falling linearly to zero:
///        h = h_a (1 - (1 - t / t_a)^2),      0 <= t <= t_a
///  - free fall from apogee to the wing-deployment altitude h_w:
///        h = h_a - g (t - t_a)^2 / 2,       t_a <= t <= t_b,  t_b - t_a = sqrt(2 (h_a - h_w) / g)
///    where t_b is the ballistic flight time, which fixes t_a;
///  - winged descent at a constant sink rate from h_w to the ground at the total flight time.

#include <string>

namespace tvac::profiles {

struct MissionScenario {
  std::string name;
  double apogee_m = 0.0;
  double wing_altitude_m = 0.0;
  double ballistic_s = 0.0;
  double total_s = 0.0;
};

/// Table 4, scenario I: 30 km apogee, wings at 8.5 km, 120 s ballistic, 1200 s in all.
MissionScenario scenarioI();
/// Table 4, scenario II: 10 km apogee, wings at 8.5 km, 80 s ballistic, 1500 s in all.
MissionScenario scenarioII();

/// Temperature and pressure demand at one instant.
struct Demand {
  double altitude_m = 0.0;
  double temperature_c = 0.0;
  double pressure_kpa = 0.0;
};

class MissionTrajectory {
 public:
  /// Throws std::invalid_argument if the numbers cannot describe such a flight (e.g. the fall
  /// from apogee to the wing altitude takes longer than the ballistic time).
  explicit MissionTrajectory(MissionScenario scenario);

  const MissionScenario& scenario() const { return s_; }
  double apogeeTime_s() const { return t_apogee_s_; }
  /// Geometric altitude at t (clamped to the flight: 0 before launch and after landing).
  double altitude_m(double t_s) const;
  /// ISA temperature and pressure at the altitude at t.
  Demand demand(double t_s) const;

 private:
  MissionScenario s_;
  double t_apogee_s_ = 0.0;
};

}  // namespace tvac::profiles
