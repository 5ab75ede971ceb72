#include "twin/twin.h"

#include <gtest/gtest.h>

#include <cmath>

#include "estimator/dob_estimator.h"
#include "profiles/profile_file.h"

namespace tvac::twin {
namespace {

using estimator::ThermalModel;

std::vector<TwinSample> run(const profiles::Profile& p, const TwinConfig& c) {
  std::vector<TwinSample> out;
  runTwin(p, ThermalModel::paperTable3(), c, [&](const TwinSample& s) { out.push_back(s); });
  return out;
}

TEST(Twin, IsDeterministicForASeed) {
  const auto p = profiles::loadProfile("builtin:test3");
  TwinConfig c;
  c.seed = 42;
  const auto a = run(p, c), b = run(p, c);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].node_c, b[i].node_c) << i;
    EXPECT_EQ(a[i].reference_c, b[i].reference_c) << i;
    EXPECT_EQ(a[i].heater_w, b[i].heater_w) << i;
  }
  c.seed = 43;
  const auto other = run(p, c);
  EXPECT_NE(other[100].node_c, a[100].node_c);
}

TEST(Twin, ConservesEnergyInAClosedTwoNodeCase) {
  estimator::ThermalParameters p;
  p.capacity_j_per_k = Eigen::Vector2d(3.0, 40.0);
  p.conductance_w_per_k = Eigen::Matrix2d{{0.0, 0.2}, {0.2, 0.0}};
  p.air_conductance_w_per_k = Eigen::Vector2d::Zero();  // closed: no path to the air
  const Plant plant(p, ChamberDynamics{}, 0.317, 8.0);
  PlantState s;
  s.node_c = Eigen::Vector2d(50.0, -10.0);
  s.air_c = -40.0;  // must not matter
  PlantInputs in;
  in.heater_w = 2.5;
  in.air_setpoint_c = 30.0;
  const double e0 = plant.storedHeat_j(s);
  double t = 0.0;
  for (int k = 0; k < 100; ++k) {
    plant.advance(s, in, 3.0);
    t += 3.0;
    EXPECT_NEAR(plant.storedHeat_j(s) - e0, in.heater_w * t, 1e-6 * in.heater_w * t) << t;
  }
  // and the heat has spread: both nodes warmer than the start's mean
  EXPECT_GT(s.node_c[1], -10.0);
}

TEST(Twin, ChamberAirRespectsItsRateLimit) {
  const auto p = profiles::loadProfile("builtin:test1");
  TwinConfig c;
  c.sample_period_s = 1.0;
  const auto samples = run(p, c);
  double worst = 0.0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    worst = std::max(worst, std::abs(samples[i].air_true_c - samples[i - 1].air_true_c));
  }
  EXPECT_LE(worst, c.chamber.max_temperature_rate_c_per_s * 1.0 + 1e-6);
  EXPECT_GT(worst, 0.9);  // the 60 °C/min ascent drives it to the limit
  EXPECT_NEAR(samples.back().air_true_c, 15.0, 1.0);
  // The apogee's guaranteed soak waits while the lagging air enters its band.
  EXPECT_GT(samples.back().t_s, 1560.0);
  EXPECT_LT(samples.back().t_s, 1560.0 + 120.0);
}

TEST(Twin, HeaterDisturbanceOverridesTheController) {
  const auto p = profiles::loadProfile("builtin:test3");
  const auto samples = run(p, TwinConfig{});
  for (const auto& s : samples) {
    if (s.t_s >= 420.0 && s.t_s < 600.0) {
      EXPECT_EQ(s.heater_w, 3.0) << s.t_s;
    }
    if (s.t_s >= 900.0 && s.t_s < 1200.0) {
      EXPECT_EQ(s.unmodelled_heat_w, 0.5) << s.t_s;
    }
    EXPECT_GE(s.heater_w, 0.0);
    EXPECT_LE(s.heater_w, TwinConfig{}.heater.max_w);
  }
}

TEST(Twin, WithAPerfectModelAndNoNoiseTheEstimatorRecoversTheAir) {
  // Model = plant, no noise, no pressure effect: after a long soak the estimate is the air.
  const auto p = profiles::parseProfile(R"(
[profile]
name = "soak"
start_temperature_c = -10.0
start_pressure_kpa = 100.0
[[segment]]
type = "soak"
duration_s = 60000
)",
                                        "soak.toml");
  TwinConfig c;
  c.mismatch = 0.0;
  c.sensor_noise_c = c.probe_noise_c = c.gauge_noise_fraction = 0.0;
  c.sensor_quantum_c = 0.0;
  c.air_pressure_exponent = 0.0;
  c.max_duration_s = 1e6;
  const auto m = ThermalModel::paperTable3();
  estimator::DobT4Estimator est(m, estimator::EstimatorSettings{}, c.sample_period_s,
                                estimator::SensorVariant::kPhysical, "physical");
  double last = 0.0, air = 0.0;
  runTwin(p, m, c, [&](const TwinSample& s) {
    last = est.step(s.heater_w, s.node_c);
    air = s.air_true_c;
  });
  EXPECT_NEAR(air, -10.0, 1e-12);
  EXPECT_NEAR(last, -10.0, 1e-3);
}

TEST(Twin, MismatchPerturbsEveryParameterWithinItsBound) {
  const auto m = ThermalModel::paperTable3();
  const auto p = perturbedParameters(m.parameters(), 0.2, 5);
  const auto& q = m.parameters();
  for (int i = 0; i < 4; ++i) {
    const double r = p.capacity_j_per_k[i] / q.capacity_j_per_k[i];
    EXPECT_GE(r, 0.8);
    EXPECT_LE(r, 1.2);
    EXPECT_NE(r, 1.0);
  }
  EXPECT_EQ(p.conductance_w_per_k, p.conductance_w_per_k.transpose());
  EXPECT_EQ(perturbedParameters(q, 0.0, 5).capacity_j_per_k, q.capacity_j_per_k);
}

TEST(Twin, UnknownHeatLoadNodeIsAnError) {
  auto p = profiles::loadProfile("builtin:test3");
  p.disturbances[1].node = "battery";
  EXPECT_THROW(run(p, TwinConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace tvac::twin
