#include "profiles/isa.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace tvac::profiles {
namespace {

// Values from the U.S. Standard Atmosphere 1976 / ISO 2533 tables (geopotential altitude).
struct Row {
  double h_m, t_k, p_pa;
};

TEST(Isa, MatchesTheStandardTables) {
  const Row rows[] = {
      {0.0, 288.15, 101325.0},     {11000.0, 216.65, 22632.06}, {20000.0, 216.65, 5474.889},
      {32000.0, 228.65, 868.0187}, {47000.0, 270.65, 110.9063}, {51000.0, 270.65, 66.93887},
      {71000.0, 214.65, 3.956420},
  };
  for (const auto& r : rows) {
    const auto s = isaAtGeopotential(r.h_m);
    EXPECT_NEAR(s.temperature_k, r.t_k, 1e-9) << r.h_m;
    EXPECT_NEAR(s.pressure_pa / r.p_pa, 1.0, 2e-5) << r.h_m;
  }
  EXPECT_NEAR(isaAtGeopotential(0.0).density_kg_m3, 1.225, 5e-4);
}

TEST(Isa, IsContinuousAcrossLayerBoundaries) {
  for (double h : {11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0}) {
    const auto below = isaAtGeopotential(h - 1e-6), above = isaAtGeopotential(h + 1e-6);
    EXPECT_NEAR(below.temperature_k, above.temperature_k, 1e-6) << h;
    EXPECT_NEAR(below.pressure_pa / above.pressure_pa, 1.0, 1e-9) << h;
  }
}

TEST(Isa, GeometricAltitudeMapsToGeopotential) {
  EXPECT_NEAR(geopotentialFromGeometric(11000.0), 10981.0, 1.0);
  EXPECT_NEAR(geopotentialFromGeometric(30000.0), 29859.0, 1.0);
  // The 1976 table at 20 km geometric: 5529.3 Pa.
  EXPECT_NEAR(isaAtGeometric(20000.0).pressure_pa, 5529.3, 0.5);
}

TEST(Isa, RefusesAltitudesOutsideTheStandard) {
  EXPECT_THROW(isaAtGeopotential(90000.0), std::out_of_range);
  EXPECT_THROW(isaAtGeopotential(-6000.0), std::out_of_range);
}

}  // namespace
}  // namespace tvac::profiles
