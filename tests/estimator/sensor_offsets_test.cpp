// Sensor offsets from a soak (docs/estimator.md, section 8.11): the meter against readings made
// with known offsets and noise, the heater's warming against the model integrated to its steady
// state (not the meter's own solve), the refusals, the combination of several soaks, and the
// estimators that take the offsets off the readings against the same estimators fed the clean
// readings.

#include "estimator/sensor_offsets.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <stdexcept>

#include "estimator/io/model_file.h"
#include "estimator/kalman.h"

namespace tvac::estimator {
namespace {

const Eigen::Vector4d kOffsets(0.3, -0.3, 0.25, -0.2);

/// Nodes in air at `air_c` with the heater at `heater_w`, at 100 kPa: the model stepped
/// (its exact discretisation) until nothing moves.
Eigen::Vector4d steadyNodes(const ThermalModel& m, double air_c, double heater_w) {
  const AirLaw law{0.317, 0.0};
  const auto sys = airLinkedSystem(m.parameters(), law.factor(100.0));
  const Eigen::MatrixXd zoh = zeroOrderHold(sys.a, sys.b, 10.0);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(4, air_c);
  const Eigen::Vector2d u(heater_w, air_c);
  for (int k = 0; k < 200000; ++k) {
    const Eigen::VectorXd next = zoh.leftCols(4) * x + zoh.rightCols(2) * u;
    if ((next - x).cwiseAbs().maxCoeff() < 1e-12) return next;
    x = next;
  }
  return x;
}

SoakOffsets soak(const ThermalModel& m, double heater_w, double noise_c, int frames,
                 double period_s, double drift_k = 0.0, unsigned seed = 7) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  SoakOffsetMeter meter(m);
  const Eigen::Vector4d nodes = steadyNodes(m, 20.0, heater_w);
  for (int k = 0; k < frames; ++k) {
    Eigen::Vector4d y = nodes + kOffsets;
    for (int i = 0; i < 4; ++i) y[i] += noise_c * n(rng);
    y[2] += drift_k * k / std::max(1, frames - 1);
    meter.add(k * period_s, heater_w, y, 20.0 + 0.01 * n(rng), 100.0);
  }
  return meter.result();
}

TEST(SensorOffsets, ASoakTellsEachSensorsOffsetWithinItsSd) {
  const auto m = ThermalModel::paperTable3();
  const auto r = soak(m, 0.0, 0.1, 120, 1.0);
  ASSERT_TRUE(r.measured()) << r.problem;
  EXPECT_EQ(r.samples, 120u);
  EXPECT_DOUBLE_EQ(r.span_s, 119.0);
  for (int i = 0; i < 4; ++i) {
    // The noise's standard error (0.1 / sqrt(120)) and the soak's own floor, in quadrature.
    const double expected_sd = std::hypot(0.1 / std::sqrt(120.0), SoakOffsetMeter::kSoakSdK);
    EXPECT_NEAR(r.sd_c[i], expected_sd, 0.2 * expected_sd) << i;
    EXPECT_NEAR(r.offset_c[i], kOffsets[i], 3.0 * 0.1 / std::sqrt(120.0)) << i;
    // Shrunk by o (1 - (sd / o)^2): an offset of 0.2-0.3 K against an sd of 0.03 K, by 1-3 %.
    const double keep = 1.0 - std::pow(r.sd_c[i] / r.offset_c[i], 2);
    EXPECT_NEAR(r.applied_c[i], r.offset_c[i] * keep, 1e-12) << i;
  }
  EXPECT_NE(r.text(m).find("heater +0.3"), std::string::npos) << r.text(m);
}

TEST(SensorOffsets, AnOffsetWithinItsNoiseIsNotApplied) {
  const auto m = ThermalModel::paperTable3();
  SoakOffsetMeter meter(m);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.1);
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector4d y(20.0 + n(rng), 20.0 + n(rng), 20.0 + n(rng), 20.0 + n(rng));
    meter.add(k, 0.0, y, 20.0, 100.0);
  }
  const auto r = meter.result();
  ASSERT_TRUE(r.measured()) << r.problem;
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(std::abs(r.offset_c[i]), r.sd_c[i]) << i;
    EXPECT_EQ(r.applied_c[i], 0.0) << i;
  }
  EXPECT_NE(r.text(m).find("not applied"), std::string::npos);
}

TEST(SensorOffsets, TheHeatersWarmingIsTakenOffByTheModel) {
  const auto m = ThermalModel::paperTable3();
  // 2 mW warm the heater node by about 0.1 K: under the refusal's 0.5 K.
  const double p = 0.002;
  const Eigen::Vector4d warm = steadyNodes(m, 20.0, p) - Eigen::Vector4d::Constant(20.0);
  ASSERT_GT(warm.maxCoeff(), 0.03);
  const auto r = soak(m, p, 0.0, 60, 2.0);
  ASSERT_TRUE(r.measured()) << r.problem;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.offset_c[i], kOffsets[i], 2e-3) << i;
  // A heater at work warms the nodes by kelvins: no offset can be told.
  const auto hot = soak(m, 1.0, 0.1, 60, 2.0);
  EXPECT_FALSE(hot.measured());
  EXPECT_NE(hot.problem.find("heater was at work"), std::string::npos) << hot.problem;
}

TEST(SensorOffsets, ASoakTooShortOrNotSteadyTellsNothingAndSaysWhy) {
  const auto m = ThermalModel::paperTable3();
  const auto brief = soak(m, 0.0, 0.1, 14, 2.0);  // 26 s
  EXPECT_FALSE(brief.measured());
  EXPECT_NE(brief.problem.find("at least 10 over 30 s"), std::string::npos) << brief.problem;
  // The enclosed air still 0.5 K on its way over the soak.
  const auto moving = soak(m, 0.0, 0.1, 120, 1.0, 0.5);
  EXPECT_FALSE(moving.measured());
  EXPECT_NE(moving.problem.find("enclosed_air moved 0.5"), std::string::npos) << moving.problem;
  // 0.05 K of drift is under the bound: measured.
  EXPECT_TRUE(soak(m, 0.0, 0.1, 120, 1.0, 0.05).measured());
  SoakOffsetMeter meter(m);
  EXPECT_THROW(meter.add(0.0, 0.0, Eigen::Vector3d(1, 2, 3), 20.0, 100.0), std::invalid_argument);
}

TEST(SensorOffsets, SeveralSoaksAreWeightedByTheirNoiseAndWidenedWhenTheyDisagree) {
  auto one = [](double o, double noise_sd) {
    SoakOffsets s;
    const double sd = std::hypot(noise_sd, SoakOffsetMeter::kSoakSdK);
    s.offset_c = Eigen::VectorXd::Constant(1, o);
    s.sd_c = s.applied_c = Eigen::VectorXd::Constant(1, sd);
    s.samples = 100;
    s.span_s = 99.0;
    return s;
  };
  // Agreeing soaks (within their noise): the inverse-variance mean; the floor stays.
  const auto agree = combineSoakOffsets({one(0.30, 0.02), one(0.32, 0.01)});
  ASSERT_TRUE(agree.measured());
  const double w1 = 1.0 / (0.02 * 0.02), w2 = 1.0 / (0.01 * 0.01);
  EXPECT_NEAR(agree.offset_c[0], (0.30 * w1 + 0.32 * w2) / (w1 + w2), 1e-12);
  EXPECT_NEAR(agree.sd_c[0], std::hypot(1.0 / std::sqrt(w1 + w2), SoakOffsetMeter::kSoakSdK),
              1e-12);
  EXPECT_EQ(agree.samples, 200u);
  // Disagreeing by 10 sd: the sd widened by the Birge ratio.
  const auto apart = combineSoakOffsets({one(0.20, 0.01), one(0.40, 0.01)});
  const double chi2 = 2.0 * 0.1 * 0.1 / (0.01 * 0.01);  // both 0.1 from their mean
  EXPECT_NEAR(apart.offset_c[0], 0.30, 1e-12);
  EXPECT_NEAR(apart.sd_c[0],
              std::hypot(std::sqrt(chi2 / 1.0 / (2.0 / (0.01 * 0.01))), SoakOffsetMeter::kSoakSdK),
              1e-12);
  // A soak that told nothing is left out; none that told anything: nothing, with their reasons.
  SoakOffsets refused;
  refused.problem = "too short";
  refused.offset_c = refused.sd_c = refused.applied_c = Eigen::VectorXd::Zero(1);
  EXPECT_NEAR(combineSoakOffsets({refused, one(0.3, 0.01)}).offset_c[0], 0.3, 1e-12);
  const auto none = combineSoakOffsets({refused, refused});
  EXPECT_FALSE(none.measured());
  EXPECT_NE(none.problem.find("too short"), std::string::npos);
}

TEST(SensorOffsets, AModelFileKeepsTheOffsetsAndRefusesWrongOnes) {
  const auto base = defaultModelFile();
  SoakOffsets o;
  o.applied_c = Eigen::Vector4d(0.3, -0.3, 0.0, 0.125);
  o.sd_c = Eigen::Vector4d(0.03, 0.031, 0.05, 0.04);
  auto file = base;
  file.model = withSensorOffsets(base.model, o);
  const auto text = formatModelFile(file);
  const auto back = parseModelFile(text, "offsets.toml");
  EXPECT_EQ(back.model.parameters().sensor_offset_c, o.applied_c);
  EXPECT_EQ(back.model.parameters().sensor_offset_sd_c, o.sd_c);
  // Without offsets nothing is written and nothing is read back.
  EXPECT_EQ(formatModelFile(base).find("sensor_offset"), std::string::npos);
  EXPECT_EQ(
      parseModelFile(formatModelFile(base), "m.toml").model.parameters().sensor_offset_c.size(), 0);
  auto replace = [&](const std::string& from, const std::string& to) {
    auto t = text;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  try {
    parseModelFile(replace("sensor_offset_c = 0.3\n", "sensor_offset_c = 6\n"), "big.toml");
    ADD_FAILURE() << "a 6 K offset was taken";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("big.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sensor_offset_c"), std::string::npos) << e.what();
  }
  try {
    parseModelFile(replace("sensor_offset_c = 0.3\n", ""), "lone.toml");
    ADD_FAILURE() << "an sd without its offset was taken";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("needs its sensor_offset_c"), std::string::npos)
        << e.what();
  }
  auto p = base.model.parameters();
  p.sensor_offset_c = Eigen::Vector3d(0.1, 0.1, 0.1);
  p.sensor_offset_sd_c = Eigen::Vector3d(0.1, 0.1, 0.1);
  EXPECT_THROW(ThermalModel{p}, std::invalid_argument);
}

/// Test I's first 20 minutes on the twin's readings shape: a corner and a cold soak, made by the
/// model itself (clean readings), at 4 s.
struct Flight {
  std::vector<Eigen::Vector4d> clean;
  std::vector<double> heater, pressure;
};
Flight flight(const ThermalModel& m) {
  Flight f;
  const double period = 4.0;
  const AirLaw law{0.317, 0.0};
  Eigen::VectorXd x = Eigen::VectorXd::Constant(4, 20.0);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 0.1);
  for (int k = 0; k < 300; ++k) {
    const double t = k * period;
    const double air = t < 120 ? 20.0 : std::max(-40.0, 20.0 - (t - 120.0));
    const double p = t < 120 ? 100.0 : std::max(20.0, 100.0 - 1.3 * (t - 120.0));
    const auto sys = airLinkedSystem(m.parameters(), law.factor(p));
    const Eigen::MatrixXd zoh = zeroOrderHold(sys.a, sys.b, period);
    x = zoh.leftCols(4) * x + zoh.rightCols(2) * Eigen::Vector2d(0.0, air);
    Eigen::Vector4d y = x;
    for (int i = 0; i < 4; ++i) y[i] += n(rng);
    f.clean.push_back(y);
    f.heater.push_back(0.0);
    f.pressure.push_back(p);
  }
  return f;
}

TEST(SensorOffsets, EveryEstimatorTakesTheModelsOffsetsOffTheReadings) {
  const auto plain = ThermalModel::paperTable3();
  SoakOffsets o;
  o.applied_c = kOffsets;
  o.sd_c = Eigen::Vector4d::Constant(0.03);
  const auto offset = withSensorOffsets(plain, o);
  const auto f = flight(plain);
  for (const char* name : {"kalman", "kalman-lag", "physical"}) {
    EstimatorSettings s;
    s.name = name;
    s.kalman.lag_s = 40.0;
    const auto clean = makeEstimator(s, plain, 4.0);
    const auto biased = makeEstimator(s, offset, 4.0);
    const auto late = makeEstimator(s, plain, 4.0);  // told the offsets at the 10th frame
    // Told at the 10th frame too, having kept the frames before (a soak measuring them).
    const auto awaited = makeEstimator(s, plain, 4.0);
    awaited->awaitSensorOffsets();
    const bool lagged = std::string(name) == "kalman-lag";
    double worst = 0.0, late_after = 0.0, awaited_worst = 0.0;
    for (std::size_t k = 0; k < f.clean.size(); ++k) {
      if (k == 10) {
        late->setSensorOffsets(kOffsets);
        awaited->setSensorOffsets(kOffsets);
      }
      const Eigen::Vector4d y = f.clean[k] + kOffsets;
      const double a = clean->step(f.heater[k], f.clean[k], f.pressure[k]);
      const double b = biased->step(f.heater[k], y, f.pressure[k]);
      const double c = late->step(f.heater[k], y, f.pressure[k]);
      const double d = awaited->step(f.heater[k], y, f.pressure[k]);
      if (k >= 10 && !lagged) awaited_worst = std::max(awaited_worst, std::abs(d - b));
      if (k >= 10 && lagged && std::isfinite(d)) {
        EXPECT_EQ(c, d) << k;
      }
      if (std::isfinite(a) || std::isfinite(b)) worst = std::max(worst, std::abs(a - b));
      if (k == f.clean.size() - 1) late_after = std::abs(a - c);
      if (k < 10 && std::isfinite(a)) {
        EXPECT_NE(a, c) << name << " " << k;
      }
    }
    EXPECT_LT(worst, 1e-9) << name;
    // Having kept its frames, from then on as if it had known them from the start (the frames
    // run again); a lagged estimator takes them from then on only, as one that kept none.
    EXPECT_LT(awaited_worst, 1e-9) << name;
    // Told late, the Kalman family's estimate comes back to the clean one within the flight;
    // the observer takes the change as a step in its readings and forgets it only with its own
    // time constants (still 1.7 K off 20 minutes later at the paper's gain).
    if (std::string(name) != "physical") {
      EXPECT_LT(late_after, 0.1) << name;
    } else {
      EXPECT_GT(late_after, 0.5) << name;
    }
  }
  // The smoother: the model's offsets over the whole record.
  FilterInputs clean(4), biased(4);
  for (std::size_t k = 0; k < f.clean.size(); ++k) {
    const Eigen::Vector4d y = f.clean[k] + kOffsets;
    clean.push(4.0, f.heater[k], f.clean[k].data(), f.pressure[k]);
    biased.push(4.0, f.heater[k], y.data(), f.pressure[k]);
  }
  const KalmanSettings ks;
  const auto a = smoothT4(plain, ks, 4.0, clean);
  const auto b = smoothT4(offset, ks, 4.0, biased);
  const auto c = smoothT4(plain, ks, 4.0, biased);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0.0, apart = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    worst = std::max(worst, std::abs(a[k] - b[k]));
    apart = std::max(apart, std::abs(a[k] - c[k]));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(apart, 0.3);  // the offsets matter: the uncorrected smoother is kelvins off
}

}  // namespace
}  // namespace tvac::estimator
