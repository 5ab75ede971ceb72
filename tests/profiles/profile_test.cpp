#include <gtest/gtest.h>

#include <cmath>

#include "common/input_error.h"
#include "profiles/chamber_profile.h"
#include "profiles/isa.h"
#include "profiles/profile_file.h"

namespace tvac::profiles {
namespace {

const char* kHead = R"(format = "tvac-profile/1"
[profile]
name = "t"
start_temperature_c = 20.0
start_pressure_kpa = 100.0
)";

Profile parse(const std::string& body) { return parseProfile(std::string(kHead) + body, "p.toml"); }

void expectError(const std::string& body, int line, const std::string& field,
                 const std::string& fragment) {
  try {
    parse(body);
    FAIL() << "accepted a profile that should fail with: " << fragment;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "p.toml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

// The suite's radiosonde (scripts/suite-profiles.py wrote it) against the ISA of profiles/isa.h:
// each 500 m ramp's targets are the ISA's at its top, within the chamber's limits.
TEST(ProfileFile, TheRadiosondeAscentFollowsTheIsaWithinTheChambersLimits) {
  const auto p = loadProfile("builtin:radiosonde");
  ASSERT_EQ(p.segments.size(), 26u);
  EXPECT_DOUBLE_EQ(p.nominalDuration_s(), 300.0 + 24 * 100.0 + 300.0);  // 5 m/s to 12 km
  for (int k = 1; k <= 24; ++k) {
    const auto& s = p.segments[static_cast<std::size_t>(k)];
    const auto isa = isaAtGeometric(500.0 * k);
    EXPECT_NEAR(s.temperature_c, std::max(isa.temperature_k - 273.15, -40.0), 0.006) << k;
    EXPECT_NEAR(s.pressure_kpa, std::max(isa.pressure_pa / 1000.0, 20.0), 0.006) << k;
    EXPECT_DOUBLE_EQ(s.duration_s, 100.0);
  }
}

TEST(ProfileFile, TheSinusoidIsTheSineAtEveryCorner) {
  const auto p = loadProfile("builtin:sinusoid");
  double t = p.segments[0].duration_s;
  for (std::size_t k = 1; k + 1 < p.segments.size(); ++k) {
    t += p.segments[k].duration_s;
    EXPECT_NEAR(p.segments[k].temperature_c,
                -10.0 + 10.0 * std::sin(2.0 * 3.14159265358979 * (t - 300.0) / 600.0), 6e-4);
    EXPECT_DOUBLE_EQ(p.segments[k].pressure_kpa, 50.0);
  }
  EXPECT_DOUBLE_EQ(t, 300.0 + 1800.0);
}

TEST(ProfileFile, ShippedTestProfilesLoad) {
  const auto names = builtinProfiles();
  // Test I-III and the scenario suite's radiosonde, sinusoid, step and pressure cycle.
  ASSERT_EQ(names.size(), 7u);
  const auto t1 = loadProfile("builtin:test1");
  EXPECT_EQ(t1.name, "Test I");
  EXPECT_DOUBLE_EQ(t1.nominalDuration_s(), 1560.0);
  EXPECT_EQ(t1.segments[1].kind, SegmentKind::kRamp);
  EXPECT_DOUBLE_EQ(t1.segments[1].temperature_c, -40.0);
  EXPECT_DOUBLE_EQ(t1.segments[1].pressure_kpa, 20.0);
  // a ramp that gives only pressure keeps the temperature
  EXPECT_DOUBLE_EQ(t1.segments[3].temperature_c, -40.0);
  EXPECT_DOUBLE_EQ(t1.segments[3].pressure_kpa, 33.0);
  const auto t3 = loadProfile("builtin:test3");
  ASSERT_EQ(t3.disturbances.size(), 2u);
  EXPECT_EQ(t3.disturbances[1].node, "mainboard");
  EXPECT_NO_THROW(loadProfile("builtin:test2"));
}

TEST(ProfileFile, RampDurationFollowsTheSlowerRate) {
  const auto p = parse(R"(
[[segment]]
type = "ramp"
temperature_c = -10.0
pressure_kpa = 50.0
temperature_rate_c_per_min = 10.0
pressure_rate_kpa_per_min = 100.0
)");
  EXPECT_DOUBLE_EQ(p.segments[0].duration_s, 180.0);  // 30 K at 10 K/min; 50 kPa takes 30 s
}

TEST(ProfileFile, BadFilesNameFileLineAndField) {
  expectError("[[segment]]\ntype = \"soak\"\n", 6, "segment[1].duration_s", "is required");
  expectError("[[segment]]\ntype = \"soak\"\nduraton_s = 5\n", 8, "segment[1].duraton_s",
              "did you mean 'duration_s'");
  expectError("[[segment]]\ntype = \"ramp\"\ntemperature_c = -40.0\nduration_s = 10\n", 9,
              "segment[1].duration_s", "at most 60 °C/min");
  expectError("[[segment]]\ntype = \"ramp\"\ntemperature_c = -60.0\nduration_s = 600\n", 8,
              "segment[1].temperature_c", "outside the chamber's range [-40, 85]");
  expectError("[[segment]]\ntype = \"ramp\"\npressure_kpa = 10.0\nduration_s = 600\n", 8,
              "segment[1].pressure_kpa", "outside the chamber's range");
  expectError("[[segment]]\ntype = \"hold\"\n[[segment]]\ntype = \"soak\"\nduration_s = 5\n", 7,
              "segment[1].type", "must be the last segment");
  expectError(
      "[[segment]]\ntype = \"ramp\"\ntemperature_c = 0.0\nduration_s = 60\n"
      "temperature_rate_c_per_min = 1\n",
      9, "segment[1].duration_s", "not both");
  expectError("[[segment]]\ntype = \"wait\"\n", 7, "segment[1].type", "unknown segment type");
  expectError("[[segment]]\ntype = \"soak\"\nduration_s = \"long\"\n", 8, "segment[1].duration_s",
              "must be a number, got a string");
  expectError("[[segment]]\ntype = \"soak\"\nduration_s = -1\n", 8, "segment[1].duration_s",
              "is -1 s; must be in (0, 604800] s");
  expectError("[[segment]]\ntype = \"soak\"\nduration_s = 5 5\n", 8, "", "not valid TOML");
  expectError("", 1, "segment", "at least one [[segment]]");
  expectError(
      "[[segment]]\ntype = \"soak\"\nduration_s = 5\n[[disturbance]]\ntype = \"heat_load\"\n"
      "start_s = 0\nduration_s = 5\npower_w = 1\n",
      9, "disturbance[1].node", "is required");
}

TEST(ProfileFile, MissingFileNamesThePath) {
  try {
    loadProfile("/nonexistent/profile.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/profile.toml");
  }
  try {
    loadProfile("builtin:test9");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("builtin:test1"), std::string::npos) << e.what();
  }
}

Profile simpleProfile() {
  return parse(R"(
[[segment]]
type = "ramp"
temperature_c = -20.0
pressure_kpa = 60.0
duration_s = 100
[[segment]]
type = "guaranteed_soak"
duration_s = 50
band_c = 2.0
[[segment]]
type = "hold"
)");
}

TEST(ProfileRunner, RampsInterpolateLinearly) {
  const auto p = simpleProfile();
  ProfileRunner r(p);
  EXPECT_DOUBLE_EQ(r.current().temperature_c, 20.0);
  const auto mid = r.advance(25.0, 0.0);
  EXPECT_DOUBLE_EQ(mid.temperature_c, 10.0);
  EXPECT_DOUBLE_EQ(mid.pressure_kpa, 90.0);
  EXPECT_EQ(mid.segment, 0);
}

TEST(ProfileRunner, GuaranteedSoakWaitsForTheAirToEnterItsBand) {
  const auto p = simpleProfile();
  ProfileRunner r(p);
  r.advance(100.0, -20.0);  // end of the ramp
  EXPECT_EQ(r.current().segment, 1);
  auto sp = r.advance(40.0, -15.0);  // 5 K off, band 2 K: the timer holds
  EXPECT_TRUE(sp.holding);
  EXPECT_DOUBLE_EQ(r.segmentElapsed_s(), 0.0);
  sp = r.advance(40.0, -21.5);  // inside the band
  EXPECT_FALSE(sp.holding);
  EXPECT_DOUBLE_EQ(r.segmentElapsed_s(), 40.0);
  sp = r.advance(10.0, -20.0);
  EXPECT_EQ(sp.segment, 2);
  EXPECT_TRUE(sp.finished);  // a hold ends an unattended run
  EXPECT_DOUBLE_EQ(sp.temperature_c, -20.0);
}

TEST(ProfileRunner, SamplingCoversTheNominalDuration) {
  const auto p = loadProfile("builtin:test1");
  const auto samples = sampleNominal(p, 10.0);
  EXPECT_DOUBLE_EQ(samples.front().first, 0.0);
  EXPECT_DOUBLE_EQ(samples.back().first, 1560.0);
  EXPECT_TRUE(samples.back().second.finished);
  EXPECT_EQ(samples.size(), 157u);
  // 150 s in: 30 s into the 60 s ascent, half way from 20 °C to -40 °C
  EXPECT_NEAR(samples[15].second.temperature_c, -10.0, 1e-9);
  EXPECT_NEAR(samples[15].second.pressure_kpa, 60.0, 1e-9);
}

}  // namespace
}  // namespace tvac::profiles
