#include "profiles/mission.h"

#include <gtest/gtest.h>

#include <cmath>

#include "profiles/isa.h"

namespace tvac::profiles {
namespace {

TEST(Mission, ScenariosCarryTable4) {
  const auto a = scenarioI(), b = scenarioII();
  EXPECT_EQ(a.apogee_m, 30000.0);
  EXPECT_EQ(b.apogee_m, 10000.0);
  EXPECT_EQ(a.wing_altitude_m, 8500.0);
  EXPECT_EQ(b.wing_altitude_m, 8500.0);
  EXPECT_EQ(a.ballistic_s, 120.0);
  EXPECT_EQ(b.ballistic_s, 80.0);
  EXPECT_EQ(a.total_s, 1200.0);
  EXPECT_EQ(b.total_s, 1500.0);
}

TEST(Mission, TrajectoryPassesApogeeWingAltitudeAndLanding) {
  for (const auto& s : {scenarioI(), scenarioII()}) {
    const MissionTrajectory t(s);
    // free fall from apogee to the wings fixes the apogee time
    EXPECT_NEAR(s.ballistic_s - t.apogeeTime_s(), std::sqrt(2 * (s.apogee_m - 8500.0) / 9.80665),
                1e-9);
    EXPECT_NEAR(t.altitude_m(t.apogeeTime_s()), s.apogee_m, 1e-6);
    EXPECT_NEAR(t.altitude_m(s.ballistic_s), 8500.0, 1e-6);
    EXPECT_NEAR(t.altitude_m(s.total_s - 1e-9), 0.0, 1e-3);
    EXPECT_EQ(t.altitude_m(0.0), 0.0);
    // the highest point is the apogee
    for (double time = 0; time < s.total_s; time += 0.5) {
      EXPECT_LE(t.altitude_m(time), s.apogee_m + 1e-6);
    }
  }
}

TEST(Mission, DemandIsTheIsaAtTheAltitude) {
  const MissionTrajectory t(scenarioI());
  const auto d = t.demand(t.apogeeTime_s());
  const auto isa = isaAtGeometric(30000.0);
  EXPECT_NEAR(d.temperature_c, isa.temperature_k - 273.15, 1e-9);
  EXPECT_NEAR(d.pressure_kpa, isa.pressure_pa / 1000.0, 1e-9);
  EXPECT_LT(d.temperature_c, -40.0);  // colder than the chamber can go: Test I clamps
  EXPECT_NEAR(t.demand(0.0).pressure_kpa, 101.325, 1e-9);
}

TEST(Mission, RejectsImpossibleNumbers) {
  MissionScenario s = scenarioI();
  s.ballistic_s = 30.0;  // a fall from 30 km to 8.5 km takes 66 s
  EXPECT_THROW(MissionTrajectory{s}, std::invalid_argument);
  s = scenarioI();
  s.wing_altitude_m = 40000.0;
  EXPECT_THROW(MissionTrajectory{s}, std::invalid_argument);
}

}  // namespace
}  // namespace tvac::profiles
