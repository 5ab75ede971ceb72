// Identification recovers a simulated payload's parameters: the offline twin's payload is the
// Table 3 model with every parameter 20 % off (seed 3); fitting Table 3 to Test I lands close to
// the truth, and the fitted model predicts the held-out Test II. The air temperature input is the
// twin's true air here: the reference probe lags it by 8 s, which at the ascent's 1 K/s is a
// systematic 8 K input error that would bias the fit (with the probe the fit still predicts the
// held-out run; see the second test).

#include "identify/identify.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>

#include "estimator/settings.h"
#include "identify/tune.h"
#include "profiles/profile_file.h"
#include "twin/twin.h"

namespace tvac::estimator {
namespace {

// Test III without its unmodelled heat load: the ascent and excursions excite the air links, the
// heater pulse the inner nodes; everything the model does not contain is left out.
profiles::Profile excitingProfile() {
  std::string text = profiles::profileText("builtin:test3");
  const auto load = text.find("[[disturbance]]\ntype = \"heat_load\"");
  if (load != std::string::npos) text.erase(load);
  return profiles::parseProfile(text, "test3-without-heat-load");
}

IdentificationRun twinRun(const profiles::Profile& profile, const twin::TwinConfig& config,
                          bool true_air = true) {
  IdentificationRun run;
  run.name = profile.name;
  run.period_s = config.sample_period_s;
  twin::runTwin(profile, ThermalModel::paperTable3(), config, [&](const twin::TwinSample& s) {
    run.heater_w.push_back(s.heater_w);
    run.t4_c.push_back(true_air ? s.air_true_c : s.reference_c);
    run.pressure_kpa.push_back(s.pressure_kpa);
    run.node_c.push_back(s.node_c);
  });
  return run;
}

TEST(Identify, RecoversTheSimulatedPayloadsParametersAndPredictsAHeldOutRun) {
  twin::TwinConfig config;
  config.seed = 3;
  config.mismatch = 0.2;
  const auto truth = twin::perturbedParameters(ThermalModel::paperTable3().parameters(),
                                               config.mismatch, config.seed);
  const std::vector<IdentificationRun> fit = {twinRun(excitingProfile(), config)};
  const auto held_out = twinRun(profiles::loadProfile("builtin:test2"), config);
  // The pressure law is known here (the twin's); fitting it too is the next test.
  IdentificationOptions options;
  options.fit_pressure_exponent = false;
  options.law = AirLawForm::kPower;
  const auto result = identifyModel(ThermalModel::paperTable3(), fit, options);
  EXPECT_LT(result.final_rmse_c, 0.5 * result.start_rmse_c) << result.solver_report;
  // The fit is at the noise floor (0.1 K sensor noise, 0.0625 K steps).
  EXPECT_LT(result.final_rmse_c, 0.2) << result.solver_report;
  // Held out: the fitted model predicts Test II far better than the starting one.
  const auto before =
      simulationRmse(ThermalModel::paperTable3().parameters(), AirLaw{0.317, 0.0}, held_out);
  const auto after = simulationRmse(result.parameters, *result.parameters.air_law, held_out);
  EXPECT_LT(after.maxCoeff(), 0.3) << after.transpose();
  EXPECT_LT(after.maxCoeff(), 0.5 * before.maxCoeff()) << before.transpose();
  // What a 30-minute run determines comes back close to the truth: every capacity and the air
  // links of the enclosed air and the surface within 15 %, the node links as stated below. (The
  // surface's c3 / g34 time constant is over an hour, longer than the run: c3 is the loosest,
  // about 11 % here. The heater's 0.0003 W/K air link and the weak inner links are not
  // determined by these runs at all.)
  const auto& p = result.parameters;
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(p.capacity_j_per_k[i], truth.capacity_j_per_k[i], 0.15 * truth.capacity_j_per_k[i]);
    if (i >= 2) {
      EXPECT_NEAR(p.air_conductance_w_per_k[i], truth.air_conductance_w_per_k[i],
                  0.15 * truth.air_conductance_w_per_k[i]);
    }
    for (int j = i + 1; j < 4; ++j) {
      const double g = truth.conductance_w_per_k(i, j);
      // The strong links (0.2 and 0.7 W/K) within 15 %, the weak ones (0.03-0.04) within 30 %.
      if (g >= 0.01) {
        EXPECT_NEAR(p.conductance_w_per_k(i, j), g, (g >= 0.1 ? 0.15 : 0.30) * g) << i << "-" << j;
      }
    }
  }
  // The reported uncertainties are finite and smaller than the values they qualify.
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_GT(result.estimates[k].sd, 0.0);
    EXPECT_LT(result.estimates[k].sd, 0.1 * result.estimates[k].value);
  }
  // Each estimate carries its row of the posterior correlation: a symmetric matrix with a unit
  // diagonal, positive definite. A node's capacity and its air link are told apart only by how
  // fast the node follows the air, so the surface's two come out correlated.
  const auto m = result.estimates.size();
  Eigen::MatrixXd r(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(m));
  for (std::size_t i = 0; i < m; ++i) {
    ASSERT_EQ(result.estimates[i].correlation.size(), m) << result.estimates[i].name;
    for (std::size_t j = 0; j < m; ++j)
      r(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          result.estimates[i].correlation[j];
  }
  EXPECT_LT((r - r.transpose()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((r.diagonal().array() - 1.0).abs().maxCoeff(), 1e-9);
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(r).info(), Eigen::Success);
  std::size_t c3 = m, g34 = m;
  for (std::size_t k = 0; k < m; ++k) {
    if (result.estimates[k].name == "c surface (J/K)") c3 = k;
    if (result.estimates[k].name == "g4 surface (W/K)") g34 = k;
  }
  ASSERT_LT(c3, m);
  ASSERT_LT(g34, m);
  EXPECT_GT(result.estimates[c3].correlation[g34], 0.5);  // 0.97 here
  EXPECT_NEAR(result.estimates[g34].correlation[c3], result.estimates[c3].correlation[g34], 1e-12);
  std::printf("%s, %d iterations\n", result.solver_report.c_str(), result.iterations);
  for (const auto& e : result.estimates)
    std::printf("%-30s start %9.4f fit %9.4f sd %7.4f\n", e.name.c_str(), e.start, e.value, e.sd);
  for (int i = 0; i < 4; ++i)
    std::printf("truth c%d %.4f g4 %.4f\n", i, truth.capacity_j_per_k[i],
                truth.air_conductance_w_per_k[i]);
}

TEST(Identify, ThePressureExponentIsFittedToWithinItsUncertainty) {
  twin::TwinConfig config;
  config.seed = 3;
  const auto result =
      identifyModel(ThermalModel::paperTable3(), {twinRun(excitingProfile(), config)});
  // The twin's law is a pure power law: the evidence chooses it over the radiative floor.
  EXPECT_EQ(result.laws.front().form, AirLawForm::kPower) << result.law_choice;
  const auto& n = result.estimates.back();
  EXPECT_EQ(n.name, "n (pressure exponent)");
  EXPECT_GT(n.sd, 0.0);
  EXPECT_LT(n.sd, 0.05);
  EXPECT_NEAR(n.value, config.air_pressure_exponent, std::max(3.0 * n.sd, 0.05));
  EXPECT_LT(result.final_rmse_c, 0.2);
}

// The truth's value of each estimate, by the estimate's name (as identify names them).
double truthOf(const ParameterEstimate& e, const ThermalParameters& truth, const AirLaw& law) {
  const auto& names = truth.node_names;
  auto node = [&](const std::string& name) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no node " << name;
    return 0;
  };
  const auto unit = e.name.find(" (");
  const auto what = e.name.substr(0, unit);
  if (what == "n") return law.exponent;
  if (what == "f") return law.floor;
  const auto space = what.find(' ');
  const auto kind = what.substr(0, space), rest = what.substr(space + 1);
  if (kind == "c") return truth.capacity_j_per_k[node(rest)];
  if (kind == "g4") return truth.air_conductance_w_per_k[node(rest)];
  const auto dash = rest.find('-');
  return truth.conductance_w_per_k(node(rest.substr(0, dash)), node(rest.substr(dash + 1)));
}

// The stated sd means what an sd means: over payloads drawn 20 % around the prior, about 68 %
// of the parameters lie within 1 sd of the truth and nearly all within 2 sd (the MAP estimate's
// posterior covariance, the data weighted by the noise the fit finds). 4 payloads x 15
// parameters; a binomial at 68 % gives 0.56-0.80 for 95 % of such draws.
TEST(Identify, TheStatedUncertaintiesCoverTheTruthAsOftenAsTheySay) {
  int within1 = 0, within2 = 0, total = 0;
  for (std::uint64_t seed = 11; seed <= 14; ++seed) {
    twin::TwinConfig config;
    config.seed = seed;
    config.mismatch = 0.2;
    const auto truth = twin::perturbedParameters(ThermalModel::paperTable3().parameters(),
                                                 config.mismatch, config.seed);
    IdentificationOptions options;
    options.law = AirLawForm::kPower;
    const auto result =
        identifyModel(ThermalModel::paperTable3(), {twinRun(excitingProfile(), config)}, options);
    for (const auto& e : result.estimates) {
      const double t = truthOf(e, truth, AirLaw{config.air_pressure_exponent, 0.0});
      const double z = (e.value - t) / e.sd;
      std::printf("seed %2lu %-30s truth %10.5g fit %10.5g sd %9.2g z %+6.2f\n",
                  static_cast<unsigned long>(seed), e.name.c_str(), t, e.value, e.sd, z);
      ++total;
      within1 += std::abs(z) <= 1.0;
      within2 += std::abs(z) <= 2.0;
    }
  }
  const double f1 = static_cast<double>(within1) / total, f2 = static_cast<double>(within2) / total;
  std::printf("within 1 sd: %.2f, within 2 sd: %.2f of %d\n", f1, f2, total);
  EXPECT_GE(f1, 0.5);
  EXPECT_LE(f1, 0.9);
  EXPECT_GE(f2, 0.85);
}

// A profile of 300 s ramps to each (temperature, pressure), each followed by a 300 s soak, with a
// 3 W heater pulse at 700 s: the air links excited at the pressures given.
profiles::Profile swings(const std::vector<std::pair<double, double>>& targets,
                         const std::string& name) {
  std::string text = "format = \"tvac-profile/1\"\n[profile]\nname = \"" + name +
                     "\"\nstart_temperature_c = 20.0\nstart_pressure_kpa = 100.0\n"
                     "[chamber]\nmin_temperature_c = -40.0\nmin_pressure_kpa = 1.0\n";
  char buf[256];
  for (const auto& [t, p] : targets) {
    std::snprintf(buf, sizeof buf,
                  "[[segment]]\ntype = \"ramp\"\nname = \"to %g C %g kPa\"\ntemperature_c = %g\n"
                  "pressure_kpa = %g\nduration_s = 300\n"
                  "[[segment]]\ntype = \"soak\"\nname = \"at %g C %g kPa\"\nduration_s = 300\n",
                  t, p, t, p, t, p);
    text += buf;
  }
  text +=
      "[[disturbance]]\ntype = \"heater_power\"\nstart_s = 700\nduration_s = 120\n"
      "power_w = 3.0\n";
  return profiles::parseProfile(text, name);
}

// A parameter the runs cannot inform stays at its prior, with the prior's spread: at one pressure
// (100 kPa throughout) the air law's exponent changes the air links by under 2 % for any n the
// prior allows. What the run does inform (every capacity) is pinned far tighter than the prior.
TEST(Identify, AParameterTheDataCannotInformStaysAtItsPrior) {
  twin::TwinConfig config;
  config.seed = 3;
  config.mismatch = 0.2;
  IdentificationOptions options;
  options.law = AirLawForm::kPower;
  const auto result = identifyModel(
      ThermalModel::paperTable3(),
      {twinRun(swings({{-30, 100}, {10, 100}, {-20, 100}}, "one pressure"), config)}, options);
  const auto& n = result.estimates.back();
  ASSERT_EQ(n.name, "n (pressure exponent)");
  std::printf("n %.4f +- %.4f (prior %.3f +- %.3f)\n", n.value, n.sd, n.start, n.prior_sd);
  EXPECT_NEAR(n.value, n.start, 0.3 * n.prior_sd);
  EXPECT_GT(n.sd, 0.7 * n.prior_sd);
  EXPECT_LE(n.sd, 1.0001 * n.prior_sd);  // the data never make it less certain
  for (const auto& e : result.estimates) {
    if (e.name.rfind("c ", 0) == 0) {
      EXPECT_LT(e.sd, 0.3 * e.prior_sd) << e.name;
    }
  }
}

// Between 20 and 100 kPa (Tests I-III) a radiative floor and a pure power law with its own
// exponent are the same curve within 2 %: with the floor in the truth (g4 (0.3 + 0.7
// (p/p0)^0.5)), the evidence keeps the simpler power law there, and its fitted curve follows the
// truth's. Down to 2 kPa they part (0.35 against 0.18 of g4), and there the evidence chooses the
// floor, whose floor and exponent come back within their stated uncertainty.
TEST(Identify, TheEvidenceChoosesTheRadiativeFloorOnlyWhereTheRunsCanTellIt) {
  twin::TwinConfig config;
  config.seed = 3;
  config.air_pressure_floor = 0.3;
  config.air_pressure_exponent = 0.5;
  const AirLaw truth{0.5, 0.3};
  {
    const auto result =
        identifyModel(ThermalModel::paperTable3(), {twinRun(excitingProfile(), config)});
    ASSERT_EQ(result.laws.size(), 2u);
    std::printf("20-100 kPa: %s\n", result.law_choice.c_str());
    EXPECT_EQ(result.laws[0].form, AirLawForm::kPower) << result.law_choice;
    for (double p : {20.0, 35.0, 50.0, 75.0, 100.0}) {
      EXPECT_NEAR(result.parameters.air_law->factor(p), truth.factor(p), 0.02 * truth.factor(p))
          << p << " kPa";
    }
  }
  const auto result = identifyModel(
      ThermalModel::paperTable3(),
      {twinRun(swings({{-30, 100}, {10, 2}, {-20, 2}, {15, 20}}, "to 2 kPa"), config)});
  ASSERT_EQ(result.laws.size(), 2u);
  EXPECT_EQ(result.laws[0].form, AirLawForm::kFloor) << result.law_choice;
  EXPECT_LT(result.laws[0].rmse_c, result.laws[1].rmse_c);
  const auto& law = *result.parameters.air_law;
  double sd_f = 0, sd_n = 0;
  for (const auto& e : result.estimates) {
    if (e.name.rfind("f ", 0) == 0) sd_f = e.sd;
    if (e.name.rfind("n ", 0) == 0) sd_n = e.sd;
  }
  std::printf("to 2 kPa: %s; f %.3f +- %.3f, n %.3f +- %.3f\n", result.law_choice.c_str(),
              law.floor, sd_f, law.exponent, sd_n);
  EXPECT_NEAR(law.floor, 0.3, 3.0 * sd_f);
  EXPECT_NEAR(law.exponent, 0.5, 3.0 * sd_n);
}

TEST(Identify, ARunWithoutTheReferenceIsRefusedWithItsName) {
  IdentificationRun r;
  r.name = "no-reference";
  for (int k = 0; k < 20; ++k) {
    r.heater_w.push_back(0);
    r.t4_c.push_back(k == 5 ? std::nan("") : 20.0);
    r.pressure_kpa.push_back(100);
    r.node_c.push_back(Eigen::Vector4d::Constant(20));
  }
  try {
    identifyModel(ThermalModel::paperTable3(), {r});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no-reference"), std::string::npos);
  }
}

}  // namespace
}  // namespace tvac::estimator

namespace tvac::estimator {
namespace {

TEST(Tune, FromABadStartTheKalmanNoisesImproveTheCostAndNeverWorsenIt) {
  twin::TwinConfig config;
  config.seed = 5;
  const std::vector<IdentificationRun> runs = {
      twinRun(profiles::loadProfile("builtin:test1"), config, false)};
  EstimatorSettings start;
  start.name = "kalman";
  start.kalman.manoeuvre_rate_noise_k2_per_s3 = 0.0;  // the plain filter,
  start.kalman.rate_noise_k2_per_s3 = 1e-9;           // far too stiff: T4 can hardly move
  const auto r = tuneEstimator(ThermalModel::paperTable3(), start, runs);
  EXPECT_EQ(r.names.size(), 3u);
  EXPECT_LE(r.cost_c, r.start_cost_c);
  EXPECT_LT(r.cost_c, 0.7 * r.start_cost_c) << r.start_cost_c << " -> " << r.cost_c;
  // The reported cost is the cost of the reported settings.
  EXPECT_NEAR(tuningCost(ThermalModel::paperTable3(), r.settings, runs, 300.0), r.cost_c, 1e-9);
  // Tuning from the tuned point does not make it worse.
  const auto again = tuneEstimator(ThermalModel::paperTable3(), r.settings, runs);
  EXPECT_LE(again.cost_c, r.cost_c);
  // The two-mode filter (the default) has three settings more (the manoeuvre's noise, the
  // switch rate, the manoeuvre's rate decay), and tuning it is never worse.
  start.kalman = KalmanSettings{};
  TuneOptions few;
  few.max_evaluations = 40;
  const auto imm = tuneEstimator(ThermalModel::paperTable3(), start, runs, few);
  EXPECT_EQ(imm.names.size(), 6u);
  EXPECT_LE(imm.cost_c, imm.start_cost_c);
}

TEST(Tune, SearchesTheTunedRowsOfTheSettingsTableAndStaysWithinTheirRanges) {
  twin::TwinConfig config;
  config.seed = 5;
  const std::vector<IdentificationRun> runs = {
      twinRun(profiles::loadProfile("builtin:test1"), config, false)};
  EstimatorSettings start;
  start.name = "kalman";  // the two-mode filter: every tuned row
  std::vector<std::string> rows;
  for (const auto& k : kalmanSettings()) {
    if (!k.tuned) continue;
    rows.emplace_back(k.key);
    start.kalman.*k.field = 0.9 * k.range.max;  // within half a decade of the top
  }
  TuneOptions few;
  few.max_evaluations = 12;
  const auto r = tuneEstimator(ThermalModel::paperTable3(), start, runs, few);
  EXPECT_EQ(r.names, rows);
  for (const auto& k : kalmanSettings()) {
    if (!k.isNumber()) continue;
    EXPECT_TRUE(k.range.contains(r.settings.kalman.*k.field))
        << k.key << " " << r.settings.kalman.*k.field;
  }
  // A start the campaign would refuse is refused here too, by name.
  start.kalman.node_noise_k2_per_s = 2.0;
  try {
    (void)tuneEstimator(ThermalModel::paperTable3(), start, runs, few);
    FAIL() << "a start outside its range was tuned";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("node_noise_k2_per_s"), std::string::npos) << e.what();
  }
}

TEST(Tune, TheObserverGainIsTunedToo) {
  twin::TwinConfig config;
  config.seed = 5;
  const std::vector<IdentificationRun> runs = {
      twinRun(profiles::loadProfile("builtin:test1"), config, false)};
  EstimatorSettings start;  // the DOB with its physical sensor estimator
  start.gain_w_per_k_s = Eigen::VectorXd::Constant(1, 0.002);
  const auto r = tuneEstimator(ThermalModel::paperTable3(), start, runs);
  EXPECT_LT(r.cost_c, r.start_cost_c);
  EXPECT_NE(r.value.at(0), 0.002);
}

}  // namespace
}  // namespace tvac::estimator
