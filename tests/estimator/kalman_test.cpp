// The Kalman filter and the smoother: consistency with their own covariance on data drawn from
// their own model (normalised estimation error squared), the discrete model against the
// continuous one, robustness to a reading that drops out, and the factory.

#include "estimator/kalman.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace tvac::estimator {
namespace {

KalmanSettings settings() {
  KalmanSettings s;
  s.heater_efficiency_noise_per_s = 1e-4;  // the efficiency state on: its transition is exercised
  s.node_noise_k2_per_s = 1e-4;
  s.rate_noise_k2_per_s3 = 1e-4;
  s.bias_noise_w2_per_s = 1e-3;
  s.pressure_exponent = 0.0;
  s.sensor_noise_c = 0.1;
  s.manoeuvre_rate_noise_k2_per_s3 = 0.0;  // the plain filter: its covariance is exact
  return s;
}

// The filter's physics without the heater-efficiency state: truths built by hand below carry
// x = [nodes, T4, rate, two biases] and the heater as a known input.
KalmanSettings plain(KalmanSettings s = settings()) {
  s.heater_efficiency_noise_per_s = 0.0;
  return s;
}

// Truth drawn from the filter's own discrete model: x[k+1] = phi x + gamma u + w, w ~ N(0, Q),
// y = H x + v, v ~ N(0, R), x[0] ~ N(x0, P0) with x0 the filter's own start.
struct Simulation {
  std::vector<Eigen::VectorXd> truth;
  std::vector<Eigen::VectorXd> readings;
  std::vector<double> heater;
};

Simulation simulate(KalmanT4Estimator& kf, int steps, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  auto draw = [&](const Eigen::MatrixXd& cov) {
    const Eigen::MatrixXd l =
        Eigen::LLT<Eigen::MatrixXd>(cov + 1e-15 * Eigen::MatrixXd::Identity(cov.rows(), cov.cols()))
            .matrixL();
    Eigen::VectorXd z(cov.rows());
    for (int i = 0; i < z.size(); ++i) z[i] = normal(rng);
    return Eigen::VectorXd(l * z);
  };
  const int n = 4;
  Simulation sim;
  Eigen::VectorXd y0 = Eigen::VectorXd::Constant(n, 20.0);
  kf.reset();
  kf.initialise(y0);
  Eigen::VectorXd x = kf.state() + draw(kf.covariance());
  const auto d = kf.discreteAt(101.325);
  for (int k = 0; k < steps; ++k) {
    const double u = (k / 100) % 2 == 0 ? 0.0 : 1.5;
    Eigen::VectorXd y = x.head(n);
    for (int i = 0; i < n; ++i) y[i] += 0.1 * normal(rng);
    sim.truth.push_back(x);
    sim.readings.push_back(y);
    sim.heater.push_back(u);
    x = kf.transition(d, u) * x + kf.inputTerm(d, u) + draw(d.q[0]);
  }
  return sim;
}

TEST(Kalman, ErrorsAreConsistentWithTheFiltersOwnCovariance) {
  const auto model = ThermalModel::paperTable3();
  std::mt19937_64 rng(7);
  const int runs = 40, steps = 600;
  const int m = 4 + 2 + 2 + 1;  // nodes, T4, rate, two biases, the heater's efficiency
  double nees_sum = 0.0, nis_sum = 0.0;
  long count = 0, inside = 0;
  for (int run = 0; run < runs; ++run) {
    KalmanT4Estimator kf(model, settings(), 4.0, "kalman");
    const auto sim = simulate(kf, steps, rng);
    kf.reset();
    kf.initialise(sim.readings[0]);
    for (int k = 1; k < steps; ++k) {
      kf.predict(sim.heater[static_cast<std::size_t>(k - 1)], 101.325);
      kf.update(sim.readings[static_cast<std::size_t>(k)]);
      if (k < 50) continue;  // past the start-up
      const Eigen::VectorXd e = sim.truth[static_cast<std::size_t>(k)] - kf.state();
      nees_sum += e.dot(kf.covariance().ldlt().solve(e));
      nis_sum += kf.innovation().dot(kf.innovationCovariance().ldlt().solve(kf.innovation()));
      // The band the bench reports: T4 +- 1.96 sd() (issue #24, "an honest band").
      inside += std::abs(e[4]) <= 1.96 * kf.sd();
      ++count;
    }
  }
  // The mean NEES of a consistent filter is the state dimension; the mean NIS the number of
  // readings. Over 40 x 550 correlated samples a 15 % band is wide enough not to flap and
  // narrow enough to catch a covariance off by a factor of 1.3.
  const double nees = nees_sum / static_cast<double>(count);
  const double nis = nis_sum / static_cast<double>(count);
  EXPECT_NEAR(nees, m, 0.15 * m) << "NEES " << nees;
  EXPECT_NEAR(nis, 4.0, 0.15 * 4.0) << "NIS " << nis;
  // On its own model the 95 % band holds 95 % of the truth (sd() is T4's, from the covariance).
  EXPECT_NEAR(static_cast<double>(inside) / static_cast<double>(count), 0.95, 0.02);
}

TEST(Kalman, TheSmootherIsCloserToTheTruthThanTheFilterAndItsSpreadIsHonest) {
  const auto model = ThermalModel::paperTable3();
  std::mt19937_64 rng(11);
  KalmanT4Estimator kf(model, settings(), 4.0, "kalman");
  const auto sim = simulate(kf, 1500, rng);
  FilterInputs inputs(4);
  for (std::size_t k = 0; k < sim.readings.size(); ++k)
    inputs.push(4.0, sim.heater[k], sim.readings[k].data(), 101.325);
  std::vector<double> sd;
  const auto smoothed = smoothT4(model, settings(), 4.0, inputs, &sd);
  KalmanT4Estimator live(model, settings(), 4.0, "kalman");
  double se_filter = 0.0, se_smooth = 0.0, z2 = 0.0;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const double truth = sim.truth[k][4];
    const double f = live.step(inputs.heater(k), inputs.nodeReadings(k), 101.325);
    if (k < 100) continue;
    se_filter += (f - truth) * (f - truth);
    se_smooth += (smoothed[k] - truth) * (smoothed[k] - truth);
    z2 += (smoothed[k] - truth) * (smoothed[k] - truth) / (sd[k] * sd[k]);
  }
  const double n = static_cast<double>(inputs.size() - 100);
  EXPECT_LT(se_smooth, 0.5 * se_filter);
  EXPECT_NEAR(z2 / n, 1.0, 0.3);  // the smoother's own standard deviation fits its errors
}

TEST(Kalman, ADroppedReadingIsLeftOutNotTakenAsZero) {
  const auto model = ThermalModel::paperTable3();
  KalmanT4Estimator a(model, settings(), 1.0, "kalman"), b(model, settings(), 1.0, "kalman");
  Eigen::VectorXd y = Eigen::VectorXd::Constant(4, 15.0);
  for (int k = 0; k < 200; ++k) {
    a.step(0.0, y, 100.0);
    Eigen::VectorXd z = y;
    if (k > 100) z[1] = std::numeric_limits<double>::quiet_NaN();  // the mainboard sensor is gone
    b.step(0.0, z, 100.0);
  }
  EXPECT_TRUE(std::isfinite(b.state()[4]));
  EXPECT_NEAR(b.state()[4], a.state()[4], 0.5);
}

// A deterministic truth from the filter's own augmented model: T4 ramping at `rate` K/s, the
// heater reported at `reported` W and delivering `reported + bias0` W from sample `fail_at`.
struct Scenario {
  std::vector<Eigen::VectorXd> readings;
  std::vector<double> heater;
};

Scenario scenario(double rate, double reported, double bias0, int fail_at, int steps) {
  auto ramp = plain();
  ramp.rate_decay_s = 0.0;  // the truth's ramp runs on (the filter's rate would relax)
  KalmanT4Estimator model(ThermalModel::paperTable3(), ramp, 1.0, "kalman");
  const auto d = model.discreteAt(101.325);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(8);
  x.head(5).setConstant(20.0);
  x[5] = rate;
  Scenario s;
  for (int k = 0; k < steps; ++k) {
    if (k == fail_at) x[6] = bias0;
    // Readings quantised as the payload's are (1/16 K).
    Eigen::VectorXd y = x.head(4);
    for (int i = 0; i < 4; ++i) y[i] = std::round(y[i] * 16.0) / 16.0;
    s.readings.push_back(y);
    s.heater.push_back(reported);
    x = d.phi * x + d.gamma * reported;
  }
  return s;
}

std::vector<std::string> runFlags(const Scenario& s, int stuck_node = -1, int stuck_from = -1,
                                  int stuck_to = -1) {
  // What a user gets: the default settings (the two-mode filter).
  KalmanSettings defaults;
  defaults.pressure_exponent = 0.0;
  KalmanT4Estimator kf(ThermalModel::paperTable3(), defaults, 1.0, "kalman");
  std::vector<std::string> flags;
  Eigen::VectorXd held;
  for (std::size_t k = 0; k < s.readings.size(); ++k) {
    Eigen::VectorXd y = s.readings[k];
    const int ki = static_cast<int>(k);
    if (ki == stuck_from) held = y;
    if (stuck_node >= 0 && ki >= stuck_from && ki < stuck_to) y[stuck_node] = held[stuck_node];
    kf.step(s.heater[k], y, 101.325);
    for (auto& f : kf.takeFlags()) flags.push_back(f);
  }
  return flags;
}

bool has(const std::vector<std::string>& flags, const std::string& text) {
  return std::any_of(flags.begin(), flags.end(),
                     [&](const std::string& f) { return f.find(text) != std::string::npos; });
}

TEST(Kalman, ASensorThatSticksDuringAColdRampIsFlaggedLeftOutAndTakenBackWhenItMoves) {
  const auto s = scenario(-0.05, 0.0, 0.0, -1, 1200);  // T4 falls 3 K a minute
  const auto flags = runFlags(s, 2, 300, 700);
  EXPECT_TRUE(has(flags, "sensor enclosed_air stuck")) << ::testing::PrintToString(flags);
  EXPECT_TRUE(has(flags, "sensor enclosed_air moves again")) << ::testing::PrintToString(flags);
  // A soak repeats quantised readings on every sensor: nothing is stuck.
  EXPECT_TRUE(runFlags(scenario(0.0, 0.0, 0.0, -1, 600)).empty());
}

TEST(Kalman, AHeaterThatStopsDeliveringWhileItsCommandIsReportedIsFlagged) {
  const auto failing = runFlags(scenario(0.0, 2.0, -2.0, 300, 900));
  EXPECT_TRUE(has(failing, "heater delivers about")) << ::testing::PrintToString(failing);
  const auto working = runFlags(scenario(0.0, 2.0, 0.0, -1, 900));
  EXPECT_FALSE(has(working, "heater delivers")) << ::testing::PrintToString(working);
}

TEST(Kalman, HeatTheModelDoesNotKnowIsFlaggedOnItsNode) {
  // 0.8 W more on the mainboard than the model has (bias state 1 of the truth).
  KalmanT4Estimator model(ThermalModel::paperTable3(), plain(), 1.0, "kalman");
  const auto d = model.discreteAt(101.325);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(8);
  x.head(5).setConstant(20.0);
  Scenario s;
  for (int k = 0; k < 1500; ++k) {
    if (k == 300) x[7] = 0.8;
    Eigen::VectorXd y = x.head(4);
    s.readings.push_back(y);
    s.heater.push_back(0.0);
    x = d.phi * x;
  }
  const auto flags = runFlags(s);
  EXPECT_TRUE(has(flags, "heat the model does not know on mainboard"))
      << ::testing::PrintToString(flags);
}

// Air that soaks, falls 60 K in a minute, soaks, then climbs slowly, 2700 s at 1 s: the truth
// from the filter's own model with the air set by hand, readings noisy (0.1 K) and quantised.
struct AirFlight {
  std::vector<Eigen::VectorXd> readings;
  std::vector<double> air;
};

AirFlight soakFallSoakClimb(const ThermalModel& model, std::uint64_t seed) {
  auto air = [](int k) {
    if (k < 600) return 20.0;
    if (k < 660) return 20.0 - (k - 600);
    if (k < 1500) return -40.0;
    return -40.0 + 0.05 * (k - 1500);
  };
  KalmanSettings physics;
  physics.pressure_exponent = 0.0;
  KalmanT4Estimator truth_model(model, plain(physics), 1.0, "kalman");
  const auto d = truth_model.discreteAt(101.325);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(8);
  x.head(5).setConstant(20.0);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  AirFlight out;
  for (int k = 0; k < 2700; ++k) {
    x[4] = air(k);
    Eigen::VectorXd y = x.head(4);
    for (int i = 0; i < 4; ++i) y[i] = std::round((y[i] + 0.1 * normal(rng)) * 16.0) / 16.0;
    out.readings.push_back(y);
    out.air.push_back(x[4]);
    x = d.phi * x;
  }
  return out;
}

// The two-mode filter (IMM) on air that soaks, falls 60 K in a minute, soaks, then climbs slowly
// (soakFallSoakClimb). Neither single model does as well: the quiet one is late at the corners, the
// quick one noisy in between; and the manoeuvre mode takes over at a corner and lets go in a soak.
TEST(Kalman, TheTwoModeFilterBeatsEitherOfItsModesAloneOnRampsAndSoaks) {
  const auto model = ThermalModel::paperTable3();
  KalmanSettings imm;
  imm.pressure_exponent = 0.0;
  KalmanSettings quiet = imm, quick = imm;
  quiet.manoeuvre_rate_noise_k2_per_s3 = 0.0;
  quick.rate_noise_k2_per_s3 = imm.manoeuvre_rate_noise_k2_per_s3;
  quick.rate_decay_s = imm.manoeuvre_rate_decay_s;  // the manoeuvre mode, its rate relaxing
  quick.manoeuvre_rate_noise_k2_per_s3 = 0.0;
  const auto flight = soakFallSoakClimb(model, 3);
  KalmanT4Estimator a(model, imm, 1.0, "kalman"), b(model, quiet, 1.0, "kalman"),
      c(model, quick, 1.0, "kalman");
  double se_imm = 0.0, se_quiet = 0.0, se_quick = 0.0;
  double manoeuvre_after_corner = 0.0, manoeuvre_in_soak = 1.0;
  for (int k = 0; k < static_cast<int>(flight.air.size()); ++k) {
    const auto& y = flight.readings[static_cast<std::size_t>(k)];
    const double t4 = flight.air[static_cast<std::size_t>(k)];
    const double ea = a.step(0.0, y, 101.325) - t4;
    const double eb = b.step(0.0, y, 101.325) - t4;
    const double ec = c.step(0.0, y, 101.325) - t4;
    if (k >= 300) {
      se_imm += ea * ea;
      se_quiet += eb * eb;
      se_quick += ec * ec;
    }
    if (k >= 600 && k < 700)
      manoeuvre_after_corner = std::max(manoeuvre_after_corner, a.modeProbabilities()[1]);
    if (k == 1400) manoeuvre_in_soak = a.modeProbabilities()[1];
  }
  // Seed 3: 0.05 of the quiet model's squared error, 0.95 of the quick one's (whose rate
  // relaxes as the manoeuvre mode's does: on this flight of one fall and one climb it is most
  // of what the IMM gains; 0.62-0.78 against a quick mode whose rate holds, seeds 3-6).
  EXPECT_LT(se_imm, 0.5 * se_quiet) << se_imm << " " << se_quiet;
  EXPECT_LT(se_imm, se_quick) << se_imm << " " << se_quick;
  EXPECT_GT(manoeuvre_after_corner, 0.5);
  // In a long soak both modes expect air that holds (the manoeuvre's rate relaxes to zero):
  // the steady one still the more probable.
  EXPECT_LT(manoeuvre_in_soak, 0.5);
  ASSERT_EQ(b.modeProbabilities().size(), 1u);
}

// The rate that relaxes (rate_decay_s, a Singer model) on the same air: after the 60 K fall the
// filter whose rate never relaxes carries the ramp on past the corner until the slow readings
// object; with the rate relaxing over 300 s it overshoots less and settles sooner. The price is
// a long slow ramp, which the relaxing rate must be told again and again: there it lags more.
// (Off by default for that reason.)
TEST(Kalman, ARateThatRelaxesOvershootsTheCornerLessAndLagsALongRampMore) {
  const auto model = ThermalModel::paperTable3();
  KalmanSettings holds;
  holds.pressure_exponent = 0.0;
  holds.rate_decay_s = 0.0;
  holds.manoeuvre_rate_decay_s = 0.0;  // in both modes
  KalmanSettings relaxes = holds;
  relaxes.rate_decay_s = 300.0;
  const auto flight = soakFallSoakClimb(model, 3);
  KalmanT4Estimator a(model, holds, 1.0, "kalman"), b(model, relaxes, 1.0, "kalman");
  double over_a = 0.0, over_b = 0.0, se_corner_a = 0.0, se_corner_b = 0.0, se_ramp_a = 0.0,
         se_ramp_b = 0.0;
  for (int k = 0; k < static_cast<int>(flight.air.size()); ++k) {
    const auto& y = flight.readings[static_cast<std::size_t>(k)];
    const double t4 = flight.air[static_cast<std::size_t>(k)];
    const double ea = a.step(0.0, y, 101.325) - t4;
    const double eb = b.step(0.0, y, 101.325) - t4;
    if (k >= 660 && k < 1500) {
      over_a = std::max(over_a, -ea);  // below -40 °C: past the corner
      over_b = std::max(over_b, -eb);
      se_corner_a += ea * ea;
      se_corner_b += eb * eb;
    }
    if (k >= 1800) {
      se_ramp_a += ea * ea;
      se_ramp_b += eb * eb;
    }
  }
  // Seed 3: overshoot 25.2 -> 23.2 K, squared error over the corner and soak 0.84x, over the
  // climb 3x. A modest gain at 1 s frames and full pressure (the suite's figures: section 8.6).
  EXPECT_LT(over_b, over_a - 1.0) << over_b << " " << over_a;
  EXPECT_LT(se_corner_b, 0.9 * se_corner_a) << se_corner_b << " " << se_corner_a;
  EXPECT_GT(se_ramp_b, 2.0 * se_ramp_a) << se_ramp_b << " " << se_ramp_a;
}

// The rate that relaxes in the manoeuvre mode alone (manoeuvre_rate_decay_s): the corner's
// manoeuvre ends by itself, and the steady mode still carries a long slow ramp. On the same air
// as above, against the filter whose rate never relaxes and the one whose rate relaxes in both
// modes (30 s each): it overshoots the corner less than the first and lags the climb less
// than the second. With one mode the setting changes nothing.
TEST(Kalman, AManoeuvreThatRelaxesOvershootsTheCornerLessAndStillFollowsALongRamp) {
  const auto model = ThermalModel::paperTable3();
  KalmanSettings holds;
  holds.pressure_exponent = 0.0;
  holds.manoeuvre_rate_decay_s = 0.0;
  KalmanSettings both = holds, manoeuvre = holds;
  both.rate_decay_s = 30.0;
  manoeuvre.manoeuvre_rate_decay_s = 30.0;
  EXPECT_EQ(manoeuvre.manoeuvre_rate_decay_s, KalmanSettings{}.manoeuvre_rate_decay_s);
  const auto flight = soakFallSoakClimb(model, 3);
  KalmanT4Estimator a(model, holds, 1.0, "kalman"), b(model, both, 1.0, "kalman"),
      c(model, manoeuvre, 1.0, "kalman");
  double over[3] = {0, 0, 0}, se_corner[3] = {0, 0, 0}, se_ramp[3] = {0, 0, 0};
  for (int k = 0; k < static_cast<int>(flight.air.size()); ++k) {
    const auto& y = flight.readings[static_cast<std::size_t>(k)];
    const double t4 = flight.air[static_cast<std::size_t>(k)];
    const double e[3] = {a.step(0.0, y, 101.325) - t4, b.step(0.0, y, 101.325) - t4,
                         c.step(0.0, y, 101.325) - t4};
    for (int i = 0; i < 3; ++i) {
      if (k >= 660 && k < 1500) {
        over[i] = std::max(over[i], -e[i]);
        se_corner[i] += e[i] * e[i];
      }
      if (k >= 1800) se_ramp[i] += e[i] * e[i];
    }
  }
  std::printf(
      "overshoot %.2f / %.2f / %.2f K, corner %.0f / %.0f / %.0f, climb %.0f / %.0f / %.0f K^2\n",
      over[0], over[1], over[2], se_corner[0], se_corner[1], se_corner[2], se_ramp[0], se_ramp[1],
      se_ramp[2]);
  EXPECT_LT(over[2], over[0] - 1.0);
  EXPECT_LT(se_corner[2], 0.9 * se_corner[0]);
  EXPECT_LT(se_ramp[2], 0.5 * se_ramp[1]);
  // One mode: nothing manoeuvres, nothing changes.
  KalmanSettings one = holds;
  one.manoeuvre_rate_noise_k2_per_s3 = 0.0;
  KalmanSettings one_decay = one;
  one_decay.manoeuvre_rate_decay_s = 30.0;
  KalmanT4Estimator d(model, one, 1.0, "kalman"), f(model, one_decay, 1.0, "kalman");
  for (const auto& y : flight.readings) EXPECT_EQ(d.step(0.0, y, 101.325), f.step(0.0, y, 101.325));
}

// Two minutes without frames while the air ramps down 3 K a minute: told nothing was measured
// (NaN), the filter predicts the ramp on; given the last frame again and again (what an estimator
// that cannot skip a sample gets), it takes the payload as standing still and the air with it.
TEST(Kalman, ThroughTwoMinutesWithoutFramesPredictingBeatsHoldingTheLastFrame) {
  const auto s = scenario(-0.05, 0.0, 0.0, -1, 1200);
  KalmanSettings defaults;
  defaults.pressure_exponent = 0.0;
  KalmanT4Estimator predict(ThermalModel::paperTable3(), defaults, 1.0, "kalman");
  KalmanT4Estimator hold(ThermalModel::paperTable3(), defaults, 1.0, "kalman");
  ASSERT_TRUE(predict.takesMissingReadings());
  const Eigen::VectorXd missing = Eigen::VectorXd::Constant(4, std::nan(""));
  double worst_predict = 0.0, worst_hold = 0.0;
  for (int k = 0; k < 1200; ++k) {
    const bool gap = k >= 700 && k < 820;
    const auto& y = s.readings[static_cast<std::size_t>(gap ? 699 : k)];
    const double truth = 20.0 - 0.05 * k;
    const double a =
        predict.step(0.0, gap ? missing : s.readings[static_cast<std::size_t>(k)], 101.325);
    const double b = hold.step(0.0, y, 101.325);
    if (k >= 700 && k < 900) {  // through the gap and the minute after it
      worst_predict = std::max(worst_predict, std::abs(a - truth));
      worst_hold = std::max(worst_hold, std::abs(b - truth));
    }
  }
  EXPECT_LT(worst_predict, 0.5 * worst_hold) << worst_predict << " " << worst_hold;
  EXPECT_LT(worst_predict, 3.0);
}

TEST(Kalman, TheFactoryBuildsItAndRefusesTheSmootherLive) {
  EstimatorSettings s;
  s.name = "kalman";
  const auto e = makeEstimator(s, ThermalModel::paperTable3(), 1.0);
  EXPECT_EQ(e->name(), "kalman");
  s.name = "rts";
  try {
    makeEstimator(s, ThermalModel::paperTable3(), 1.0);
    FAIL();
  } catch (const std::invalid_argument& err) {
    EXPECT_NE(std::string(err.what()).find("replay"), std::string::npos);
  }
  s.name = "kalman";
  s.kalman.bias_nodes = {7};
  EXPECT_THROW(makeEstimator(s, ThermalModel::paperTable3(), 1.0), std::invalid_argument);
}

// One 30 K spike on one sensor (a garbled frame that still parsed): the gate leaves it out,
// counts it and says so; without the gate the estimate jumps.
TEST(Kalman, AReadingFarOffItsPredictionIsGatedCountedAndReported) {
  const auto model = ThermalModel::paperTable3();
  std::mt19937_64 rng(5);
  KalmanT4Estimator truth(model, settings(), 4.0, "kalman");
  const auto sim = simulate(truth, 400, rng);
  // spike: 0 none, 1 +30 K, 2 the reading missing instead.
  auto run = [&](double gate, int spike, std::vector<std::string>* flags) {
    auto s = settings();
    s.gate_sd = gate;
    KalmanT4Estimator kf(model, s, 4.0, "kalman");
    std::vector<double> t4;
    for (std::size_t k = 0; k < sim.readings.size(); ++k) {
      Eigen::VectorXd y = sim.readings[k];
      if (spike == 1 && k == 300) y[2] += 30.0;
      if (spike == 2 && k == 300) y[2] = std::numeric_limits<double>::quiet_NaN();
      t4.push_back(kf.step(sim.heater[k], y, 101.325));
      for (auto& f : kf.takeFlags())
        if (flags) flags->push_back(f);
    }
    return std::pair{t4, kf.gatedReadings()};
  };
  std::vector<std::string> flags;
  const auto [clean, none] = run(6.0, 2, nullptr);
  const auto [gated, count] = run(6.0, 1, &flags);
  const auto [open, zero] = run(0.0, 1, nullptr);
  EXPECT_EQ(none, 0u);
  EXPECT_EQ(count, 1u);
  EXPECT_EQ(zero, 0u);
  double gated_off = 0.0, open_off = 0.0;
  for (std::size_t k = 300; k < 320; ++k) {
    gated_off = std::max(gated_off, std::abs(gated[k] - clean[k]));
    open_off = std::max(open_off, std::abs(open[k] - clean[k]));
  }
  EXPECT_LT(gated_off, 1e-9);  // the spike never entered: as if that reading were missing
  EXPECT_GT(open_off, 2.0);
  EXPECT_TRUE(has(flags, "reading of enclosed_air")) << ::testing::PrintToString(flags);
  EXPECT_TRUE(has(flags, "enclosed_air taken again after 1 gated reading"))
      << ::testing::PrintToString(flags);
}

// Every sensor steps by 5 K between two frames 20 ms apart (a payload re-seated, a log of
// flights joined end to end): no heat flow can do that. Before, the filter explained it with
// the air and T4 went to +2,200 °C and -1,000 °C over a day of such joins; now the readings that
// stayed off the gate are taken as where their nodes are, and T4 stays with the air.
TEST(Kalman, EverySensorSteppingAtOnceMovesTheNodesNotTheAir) {
  const auto model = ThermalModel::paperTable3();
  KalmanT4Estimator kf(model, KalmanSettings{}, 0.02, "kalman");
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1);
  double worst_after = 0.0;
  std::vector<std::string> flags;
  FilterInputs inputs(4);
  for (int k = 0; k < 30000; ++k) {  // 10 minutes at 50 Hz, the step at 5 minutes
    const double level = k < 15000 ? 20.0 : 25.0;
    Eigen::VectorXd y(4);
    for (int i = 0; i < 4; ++i) y[i] = level + noise(rng);
    inputs.push(0.02, 0.0, y.data(), 100.0);
    const double t4 = kf.stepAfter(0.02, 0.0, y, 100.0);
    for (auto& f : kf.takeFlags()) flags.push_back(f);
    if (k >= 15000) worst_after = std::max(worst_after, std::abs(t4 - 22.5));
  }
  EXPECT_TRUE(has(flags, "taken again after 2 gated readings")) << ::testing::PrintToString(flags);
  // Within a few kelvins of the two levels (7.2 K at worst, as the filter settles on the new
  // one); without the release the air took the step: 2,379 K.
  EXPECT_LT(worst_after, 15.0);
  // The smoother stops at the release: no information of after the jump flows back before it
  // (without that, a day of joined flights smoothed to 57 K RMSE, 2.9 K with it).
  const auto smoothed = smoothT4(model, KalmanSettings{}, 0.02, inputs);
  double worst_smoothed = 0.0;
  for (std::size_t k = 0; k < smoothed.size(); ++k)
    worst_smoothed = std::max(worst_smoothed, std::abs(smoothed[k] - (k < 15000 ? 20.0 : 25.0)));
  EXPECT_LT(worst_smoothed, 15.0);
}

// The heater stops delivering at sample 300 while its command is still reported: the truth is
// the filter's own model with eta set to 0 there. With no heat bias on the heater node (the
// default filter has one, which takes the missing heat as well; docs/estimator.md 8.2), the
// efficiency state takes the missing heat; a filter that takes the heater at its word puts it
// into T4.
TEST(Kalman, AHeaterThatFailsDrivesItsEfficiencyNotTheEstimate) {
  const auto model = ThermalModel::paperTable3();
  KalmanSettings s = settings();
  s.bias_nodes = {1};
  s.heater_efficiency_noise_per_s = 1e-4;
  KalmanT4Estimator truth_model(model, s, 4.0, "kalman");
  const auto d = truth_model.discreteAt(101.325);
  const int eta = truth_model.efficiencyIndex();
  ASSERT_GE(eta, 0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(truth_model.state().size());
  x.head(5).setConstant(10.0);
  x[eta] = 1.0;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> normal;
  KalmanT4Estimator with(model, s, 4.0, "kalman"), without(model, plain(s), 4.0, "kalman");
  double se_with = 0.0, se_without = 0.0;
  std::vector<std::string> flags;
  for (int k = 0; k < 900; ++k) {
    if (k == 300) x[eta] = 0.0;
    const double u = 3.0;
    Eigen::VectorXd y = x.head(4);
    for (int i = 0; i < 4; ++i) y[i] += 0.1 * normal(rng);
    const double a = with.step(u, y, 101.325), b = without.step(u, y, 101.325);
    for (auto& f : with.takeFlags()) flags.push_back(f);
    if (k >= 300) {
      se_with += (a - x[4]) * (a - x[4]);
      se_without += (b - x[4]) * (b - x[4]);
    }
    x = truth_model.transition(d, u) * x + truth_model.inputTerm(d, u);
  }
  EXPECT_LT(with.state()[eta], 0.3);
  EXPECT_LT(se_with, 0.5 * se_without);
  EXPECT_TRUE(has(flags, "heater delivers about")) << ::testing::PrintToString(flags);
}

// The smoother's forward pass is the live filter's, detections included: a sensor stuck from
// sample 200 is flagged there and left out of the smoothed estimate, which then equals the
// smoother over the same log with that sensor missing from the detection on.
TEST(Kalman, TheSmootherLeavesOutTheSensorTheFilterFoundStuck) {
  const auto model = ThermalModel::paperTable3();
  const auto s = scenario(-0.05, 0.0, 0.0, -1, 900);
  KalmanSettings k;
  k.pressure_exponent = 0.0;
  FilterInputs stuck(4), missing(4);
  for (std::size_t i = 0; i < s.readings.size(); ++i) {
    Eigen::VectorXd y = s.readings[i];
    if (i >= 200) y[2] = s.readings[200][2];
    stuck.push(1.0, s.heater[i], y.data(), 101.325);
  }
  std::vector<SampleFlag> flags;
  const auto with_stuck = smoothT4(model, k, 1.0, stuck, nullptr, &flags);
  ASSERT_FALSE(flags.empty());
  EXPECT_NE(flags.front().text.find("sensor enclosed_air stuck"), std::string::npos);
  const std::size_t found = flags.front().sample;
  EXPECT_GE(found, 209u);  // ten repeats, and the others moving 0.3 K in the slow ramp
  EXPECT_LE(found, 400u);
  for (std::size_t i = 0; i < stuck.size(); ++i) {
    Eigen::VectorXd y = stuck.nodeReadings(i);
    if (i >= found) y[2] = std::numeric_limits<double>::quiet_NaN();
    missing.push(1.0, stuck.heater(i), y.data(), 101.325);
  }
  const auto without = smoothT4(model, k, 1.0, missing);
  for (std::size_t i = 0; i < stuck.size(); ++i) EXPECT_NEAR(with_stuck[i], without[i], 1e-9) << i;
}

// The smoother fed sample by sample (KalmanSmoother, what a report runs beside its reading of
// the record) is smoothT4 to the bit, its flags too, whatever count it expected and on one
// thread or two: the blocks only decide where the forward pass is kept, not what it computes.
TEST(Kalman, TheSmootherFedAsTheSamplesArriveIsTheSmootherOverTheWholeRecord) {
  const auto model = ThermalModel::paperTable3();
  const auto s = scenario(-0.05, 0.0, 0.0, -1, 900);
  const KalmanSettings k;  // the defaults: two modes with their own transitions, the gate
  FilterInputs in(4);
  for (std::size_t i = 0; i < s.readings.size(); ++i) {
    Eigen::VectorXd y = s.readings[i];
    if (i >= 200) y[2] = s.readings[200][2];  // stuck: a flag
    in.push(i % 7 == 3 ? 0.0 : 1.0, s.heater[i], y.data(), i % 11 == 4 ? std::nan("") : 60.0);
  }
  std::vector<double> sd_whole;
  std::vector<SampleFlag> flags_whole;
  const auto whole = smoothT4(model, k, 1.0, in, &sd_whole, &flags_whole);
  ASSERT_FALSE(flags_whole.empty());
  for (const std::size_t expected : {in.size(), std::size_t{50}, 10 * in.size()}) {
    KalmanSmoother fed(model, k, 1.0, expected);
    for (std::size_t i = 0; i < in.size(); ++i)
      fed.push(in.dt(i), in.heater(i), in.nodeReadings(i).data(), in.pressure(i));
    EXPECT_EQ(fed.size(), in.size());
    std::vector<double> sd;
    std::vector<SampleFlag> flags;
    // Its backward pass on two threads (the blocks from the last in turns): the same numbers.
    const int threads = expected == in.size() ? 1 : 2;
    const auto got = fed.finish(&sd, &flags, threads);
    EXPECT_EQ(got, whole) << "expected " << expected << ", threads " << threads;
    EXPECT_EQ(sd, sd_whole) << "expected " << expected << ", threads " << threads;
    ASSERT_EQ(flags.size(), flags_whole.size());
    for (std::size_t i = 0; i < flags.size(); ++i) {
      EXPECT_EQ(flags[i].sample, flags_whole[i].sample);
      EXPECT_EQ(flags[i].text, flags_whole[i].text);
    }
  }
}

}  // namespace
}  // namespace tvac::estimator

namespace tvac::estimator {
namespace {

// A model that carries its air law (an identified one) drives the filter with it, whatever the
// settings' pressure_exponent says: the same estimates, bit for bit, as the same model without a
// law and the exponent given as a setting; and a radiative floor changes them.
TEST(Kalman, AModelsOwnAirLawIsTheOneTheFilterUses) {
  auto bare = ThermalModel::paperTable3().parameters();
  auto with_law = bare;
  with_law.air_law = AirLaw{0.47, 0.0};
  KalmanSettings by_setting;
  by_setting.pressure_exponent = 0.47;
  KalmanSettings ignored;
  ignored.pressure_exponent = 0.1;  // not used: the model has its law
  KalmanT4Estimator a(ThermalModel(bare), by_setting, 4.0, "kalman");
  KalmanT4Estimator b(ThermalModel(with_law), ignored, 4.0, "kalman");
  auto floored = with_law;
  floored.air_law->floor = 0.3;
  KalmanT4Estimator c(ThermalModel(floored), ignored, 4.0, "kalman");
  double largest_floor_change = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double p = 100.0 - 0.4 * k;  // 100 -> 20 kPa
    Eigen::VectorXd y = Eigen::VectorXd::Constant(4, 20.0 - 0.01 * k);
    const double ea = a.step(0.0, y, p), eb = b.step(0.0, y, p), ec = c.step(0.0, y, p);
    ASSERT_EQ(ea, eb) << k;
    largest_floor_change = std::max(largest_floor_change, std::abs(ec - eb));
  }
  EXPECT_GT(largest_floor_change, 0.1);
}

// The fixed-lag smoother (kalman-lag, issue #24): its estimate of a sample is the fixed-interval
// smoother's over the samples up to the step that made it due, exactly (the same backward pass
// over a window); every sample gets one, once, in order; the last ones at the end are the
// smoother's over the whole record. On the default two-mode filter with its gate, a pressure
// descent and irregular steps.
TEST(Kalman, TheFixedLagEstimateIsTheSmootherOverTheSamplesUpToItsWindowsEnd) {
  const auto model = ThermalModel::paperTable3();
  const KalmanSettings s;  // the defaults: IMM, gate, biases
  std::mt19937_64 rng(5);
  KalmanT4Estimator gen(model, plain(), 1.0, "kalman");
  const auto sim = simulate(gen, 320, rng);
  FilterInputs inputs(4);
  for (std::size_t k = 0; k < sim.readings.size(); ++k) {
    const double dt = 1.0 + 0.4 * std::sin(0.7 * static_cast<double>(k));  // 0.6 .. 1.4 s
    const double p = k % 37 == 5 ? std::nan("") : 100.0 - 0.25 * static_cast<double>(k);
    inputs.push(dt, sim.heater[k], sim.readings[k].data(), p);
  }
  const double lag_s = 20.0;
  KalmanT4Estimator lagged(model, s, 1.0, "kalman-lag", lag_s);
  ASSERT_EQ(lagged.lagS(), lag_s);
  std::vector<double> est(inputs.size(), std::nan("")), sd(inputs.size(), std::nan(""));
  std::vector<std::size_t> due_at(inputs.size(), 0);
  std::size_t next = 0;  // the next sample owed an estimate
  auto collect = [&](std::size_t taken) {
    for (const auto& d : lagged.lagged()) {
      const std::size_t j = taken - d.back;
      ASSERT_EQ(j, next) << "out of order or twice";
      est[j] = d.t4_c;
      sd[j] = d.sd_c;
      due_at[j] = taken;
      ++next;
    }
  };
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const double got =
        k == 0 ? lagged.step(inputs.heater(k), inputs.nodeReadings(k), inputs.pressure(k))
               : lagged.stepAfter(inputs.dt(k), inputs.heater(k), inputs.nodeReadings(k),
                                  inputs.pressure(k));
    collect(k);
    if (lagged.lagged().empty()) {
      EXPECT_TRUE(std::isnan(got)) << k;
    } else {
      EXPECT_EQ(got, lagged.lagged().back().t4_c);
      EXPECT_EQ(lagged.sd(), lagged.lagged().back().sd_c);
    }
  }
  const std::size_t before_end = next;
  EXPECT_GT(before_end, 250u);  // about lag_s / 1 s short of the end
  EXPECT_LT(before_end, inputs.size() - 10);
  lagged.finishLagged();
  collect(inputs.size() - 1);
  ASSERT_EQ(next, inputs.size()) << "a sample got no estimate";
  // Each estimate against the smoother over the samples there were when it came due.
  auto prefix = [&](std::size_t last) {
    FilterInputs in(4);
    for (std::size_t k = 0; k <= last; ++k)
      in.push(inputs.dt(k), inputs.heater(k), inputs.nodeReadings(k).data(), inputs.pressure(k));
    return in;
  };
  double worst = 0.0, worst_sd = 0.0;
  for (const std::size_t j : {std::size_t{0}, std::size_t{41}, std::size_t{160}, before_end - 1,
                              before_end, inputs.size() - 1}) {
    std::vector<double> smooth_sd;
    const auto smoothed = smoothT4(model, s, 1.0, prefix(due_at[j]), &smooth_sd);
    worst = std::max(worst, std::abs(smoothed[j] - est[j]));
    worst_sd = std::max(worst_sd, std::abs(smooth_sd[j] - sd[j]));
    // Due once the window after it spans the lag (or at the end).
    if (j < before_end) {
      double after = 0.0;
      for (std::size_t k = j + 1; k <= due_at[j]; ++k) after += inputs.dt(k);
      EXPECT_GE(after, lag_s - 1e-9) << j;
      EXPECT_LT(after - inputs.dt(due_at[j]), lag_s) << j << ": due a step late";
    }
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_sd, 1e-9);
  // Smoothing helps: closer to the truth than the filter it smooths, on average after the
  // start, where the filter's model is the flight's (drawn from the plain filter: a trend that
  // never ends, so the manoeuvre's rate does not relax either). With the default relaxing
  // manoeuvre the lagged estimate's squared error is 1.23x the live one's on this flight: the
  // window's mixed step (backwardGain) is an approximation, and the prior is wrong here.
  KalmanSettings matched = s;
  matched.manoeuvre_rate_decay_s = 0.0;
  KalmanT4Estimator live(model, matched, 1.0, "kalman"),
      window(model, matched, 1.0, "kalman-lag", lag_s);
  std::vector<double> est_matched(inputs.size(), std::nan(""));
  double se_live = 0.0, se_lag = 0.0;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const double f = k == 0
                         ? live.step(inputs.heater(k), inputs.nodeReadings(k), inputs.pressure(k))
                         : live.stepAfter(inputs.dt(k), inputs.heater(k), inputs.nodeReadings(k),
                                          inputs.pressure(k));
    if (k == 0) {
      window.step(inputs.heater(k), inputs.nodeReadings(k), inputs.pressure(k));
    } else {
      window.stepAfter(inputs.dt(k), inputs.heater(k), inputs.nodeReadings(k), inputs.pressure(k));
    }
    for (const auto& d : window.lagged()) est_matched[k - d.back] = d.t4_c;
    if (k >= 40) se_live += (f - sim.truth[k][4]) * (f - sim.truth[k][4]);
  }
  window.finishLagged();
  for (const auto& d : window.lagged()) est_matched[inputs.size() - 1 - d.back] = d.t4_c;
  for (std::size_t k = 40; k < inputs.size(); ++k)
    se_lag += (est_matched[k] - sim.truth[k][4]) * (est_matched[k] - sim.truth[k][4]);
  EXPECT_LT(se_lag, se_live);
}

}  // namespace
}  // namespace tvac::estimator
