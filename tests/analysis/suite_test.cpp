// The scenario suite (docs/estimator.md, section 8): what it runs, that its faults are what they
// say, and the bounds it judges. Deterministic: the twin, its payload draws and its faults are
// seeded.

#include "analysis/suite.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "analysis/suite_calibration.h"
#include "analysis/suite_tune.h"
#include "estimator/io/model_file.h"
#include "profiles/profile_file.h"

namespace tvac::analysis {
namespace {

const SuiteResult& fullSuite() {
  static const SuiteResult result = [] {
    const SuiteOptions options;
    return runSuite(options, estimator::defaultModelFile().model, [](const std::string&) {});
  }();
  return result;
}

TEST(Suite, EveryScenarioRunsOnEveryPayloadPeriodAndEstimatorWithTheBaselinesBeside) {
  const SuiteOptions options;
  const auto& r = fullSuite();
  EXPECT_EQ(r.judged, "kalman");
  ASSERT_EQ(options.scenarios.size(), 12u);
  EXPECT_EQ(r.scores.size(), options.scenarios.size() * 2 * 3 * 2 * 4);
  std::set<std::tuple<std::string, double, double>> judged_groups;
  for (const auto& c : r.checks) judged_groups.insert({c.scenario, c.spread, c.period_s});
  EXPECT_EQ(judged_groups.size(), options.scenarios.size() * 2 * 2);
  for (const auto& s : r.scores) {
    // Raw T3 is the reading itself: tens of kelvins off after the ascent, in every flight but the
    // ones at constant or slowly moving air.
    EXPECT_EQ(s.settled.count > 0, true) << s.scenario;
    if (s.estimator == "raw" && s.scenario.rfind("Test", 0) == 0) {
      EXPECT_GT(s.settled.rmse_c, 25.0);
    }
  }
}

// The seeds' air laws spread over their ranges: three seeds, three different laws, at 20 kPa
// some above the estimator's own law (p/p0)^0.317 and some below it. (A seeded pseudo-random
// draw once gave seeds 1-3 one law, 14 % above ours, three times.)
TEST(Suite, TheSeedsAirLawsLieOnBothSidesOfTheEstimatorsLaw) {
  const auto& r = fullSuite();
  std::map<std::uint64_t, std::pair<double, double>> laws;
  for (const auto& s : r.scores) laws[s.seed] = {s.floor, s.exponent};
  ASSERT_EQ(laws.size(), 3u);
  const double x = 20.0 / 101.325, ours = std::pow(x, 0.317);
  int above = 0, below = 0;
  std::set<double> floors;
  for (const auto& [seed, law] : laws) {
    const auto [f, n] = law;
    EXPECT_GE(f, 0.2);
    EXPECT_LE(f, 0.4);
    EXPECT_GE(n, 0.4);
    EXPECT_LE(n, 0.6);
    floors.insert(f);
    const double ratio = (f + (1.0 - f) * std::pow(x, n)) / ours;
    (ratio > 1.0 ? above : below) += 1;
  }
  EXPECT_EQ(floors.size(), 3u);
  EXPECT_GE(above, 1);
  EXPECT_GE(below, 1);
}

// Bounds of issue #14 that the estimator meets today, on every seed: they must keep holding
// (a change that breaks one is a regression). The ones it does not meet yet are listed in
// docs/estimator.md section 8 with their figures.
TEST(Suite, TheBoundsMetTodayKeepHolding) {
  const std::vector<std::tuple<std::string, double, double, std::string>> held = {
      {"Test I", 0.05, 1.0, "|MEAN| <= 2 K"},
      {"Test II", 0.05, 4.0, "|MEAN| <= 2 K"},
      {"Test II", 0.05, 1.0, "|MEAN| <= 2 K"},
      {"Test I", 0.05, 4.0, "slope >= 0.95"},
      {"Test II", 0.05, 1.0, "slope >= 0.95"},
      {"Test III", 0.05, 1.0, "slope >= 0.95"},
      {"Test II", 0.2, 1.0, "mean RMSE <= 5 K"},
      {"Test II", 0.2, 1.0, "RMSE <= 8 K"},
      {"Test I", 0.2, 1.0, "RMSE <= 8 K"},
      {"Step", 0.05, 1.0, "t63 <= 90 s"},
      {"Step", 0.05, 1.0, "t90 <= 150 s"},
      {"Step", 0.05, 4.0, "t90 <= 150 s"},
      {"T3 stuck", 0.05, 4.0, "flagged after <= 40 s"},
      {"T3 stuck", 0.05, 1.0, "flagged after <= 40 s"},
      {"Dropouts + gap", 0.05, 4.0, "finite >= 1"},
      {"Dropouts + gap", 0.05, 1.0, "finite >= 1"},
      {"Heater open", 0.05, 4.0, "flagged after (any)"},
      {"Heater open", 0.05, 1.0, "flagged after (any)"},
      // Since the laws spread over their ranges (Halton draws; December 2026), with a margin.
      {"Test I", 0.2, 4.0, "RMSE <= 8 K"},
      {"Test I", 0.2, 1.0, "mean RMSE <= 5 K"},
      {"Test II", 0.2, 4.0, "RMSE <= 8 K"},
      {"Test III", 0.2, 1.0, "RMSE <= 8 K"},
      {"Test III", 0.05, 4.0, "slope >= 0.95"},
      {"Test II", 0.05, 4.0, "rts RMSE <= 0.5 x live"},
      // Since the manoeuvre's rate relaxes (manoeuvre_rate_decay_s 30 s; December 2026). The
      // smoother's half of the live error no longer holds on Test I, the stuck sensor and the
      // gap at 4 s, the gap at 1 s: the live filter's error fell by 15 %, the smoother's not.
      {"Test III", 0.2, 1.0, "mean RMSE <= 5 K"},
      {"Sinusoid", 0.05, 1.0, "RMSE <= 4.5 K"},
      {"Step", 0.05, 1.0, "sd <= 1.2 K"},
      // Since the soak's sensor offsets and the envelope (docs/estimator.md 8.11, 8.12): the
      // open heater's worst error after settling 23.65 -> 13.08 K at 4 s, 15.60 -> 10.87 K at 1 s;
      // the biased sensors 4.02 -> 3.83 K at 1 s. Test III's "rts <= 0.5 x live" at 4 s no longer
      // holds (0.50 -> 0.51 x): the live filter's corner got better, the smoother's not.
      {"Heater open", 0.05, 4.0, "max |e| <= 15 K"},
      {"Heater open", 0.05, 1.0, "max |e| <= 15 K"},
      {"Sensor biases", 0.05, 1.0, "RMSE <= 4 K"},
  };
  const auto& r = fullSuite();
  for (const auto& [scenario, spread, period, bound] : held) {
    bool found = false;
    for (const auto& c : r.checks) {
      if (c.scenario == scenario && c.spread == spread && c.period_s == period && c.what == bound) {
        found = true;
        EXPECT_TRUE(c.pass) << scenario << " " << spread << " " << period << " s: " << bound
                            << " — worst " << c.worst;
      }
    }
    EXPECT_TRUE(found) << scenario << ": no check '" << bound << "'";
  }
}

// Whatever the payload does, no estimator's estimate is ever NaN, and the smoother is never
// worse than the live filter it smooths, but with sensor biases: a model that is wrong about
// the sensors misleads a smoother too, and the live filter whose manoeuvre ends by itself
// beats it there on one payload (±20 %, seed 3: 5.29 against 4.77 K at 4 s), within 15 %; and
// the gap, where the live filter kept within the chamber's range (estimator/envelope.h) beats
// the smoother through the 120 s without frames on one payload (±20 %, seed 3 at 4 s: 5.39
// against 4.95 K), within 10 %.
TEST(Suite, EveryEstimateIsFiniteAndTheSmootherBeatsTheFilterEverywhere) {
  const auto& r = fullSuite();
  for (const auto& s : r.scores) {
    EXPECT_TRUE(s.finite) << s.scenario << " " << s.estimator << " seed " << s.seed;
    if (s.estimator != "rts") continue;
    for (const auto& k : r.scores) {
      if (k.estimator == "kalman" && k.scenario == s.scenario && k.spread == s.spread &&
          k.seed == s.seed && k.period_s == s.period_s) {
        const double allowed = s.scenario == "Sensor biases"    ? 1.15
                               : s.scenario == "Dropouts + gap" ? 1.1
                                                                : 1.0;
        EXPECT_LT(s.settled.rmse_c, allowed * k.settled.rmse_c) << s.scenario << " seed " << s.seed;
      }
    }
  }
}

// Issue #24's band, measured: the filter and the smoother carry their sd, the observer and the
// raw reading none. On the suite's fault-free flights with the model +-5 % off, the filter's
// band holds the reference (its median row about 98 %); with +-20 % it does not on every
// flight (a pressure cycle 37 %): the band knows nothing of the model's error yet. These are
// the figures the calibration of the band (a later issue) starts from, held here so that a
// change to them is seen.
TEST(Suite, TheFiltersBandIsMeasuredOnEveryRunAndHoldsTheReferenceWhenTheModelIsClose) {
  const auto& r = fullSuite();
  std::map<std::string, std::pair<double, int>> close;  // estimator: coverage sum, runs
  for (const auto& s : r.scores) {
    const bool has_band = s.estimator == "kalman" || s.estimator == "rts";
    EXPECT_EQ(std::isfinite(s.band95_coverage), has_band) << s.estimator << " " << s.scenario;
    if (!has_band || s.spread != 0.05 || s.scenario.rfind("Test", 0) != 0) continue;
    close[s.estimator].first += s.band95_coverage;
    ++close[s.estimator].second;
  }
  ASSERT_EQ(close.count("kalman"), 1u);
  EXPECT_GT(close["kalman"].first / close["kalman"].second, 0.85);
}

// The filter's fault handling, against the paper's observer, which has none: a stuck surface
// sensor and a heater that fails are flagged, and the filter's estimate stays far closer than
// the observer's.
TEST(Suite, FlaggedFaultsLeaveTheFilterFarCloserThanTheObserver) {
  const auto& r = fullSuite();
  for (const auto* name : {"T3 stuck", "Heater open"}) {
    for (const auto& k : r.scores) {
      if (k.scenario != name || k.estimator != "kalman" || k.spread > 0.06) continue;
      EXPECT_TRUE(std::isfinite(k.flagged_after_s)) << name << " seed " << k.seed;
      for (const auto& d : r.scores) {
        if (d.scenario == name && d.estimator == "physical" && d.spread == k.spread &&
            d.seed == k.seed && d.period_s == k.period_s) {
          EXPECT_LT(k.settled.rmse_c, 0.6 * d.settled.rmse_c) << name << " seed " << k.seed;
        }
      }
    }
  }
}

// The twin's faults, read off its samples (not off the suite's bookkeeping).
TEST(Suite, TheTwinsFaultsAreWhatTheScenariosSay) {
  const auto model = estimator::defaultModelFile().model;
  const auto profile = profiles::loadProfile("builtin:test1");
  twin::TwinConfig c;
  c.mismatch = 0.05;
  c.faults.stuck_node = 3;
  c.faults.stuck_from_s = 600.0;
  c.faults.dropout_fraction = 0.2;
  c.faults.gap_from_s = 700.0;
  c.faults.gap_s = 120.0;
  c.faults.heater_open_from_s = 600.0;
  c.heater.setpoint_c = 20.0;
  std::size_t lost = 0, frames = 0, in_gap_lost = 0, in_gap = 0;
  double stuck = std::nan("");
  bool delivered_after_open = false, reported_after_open = false;
  twin::runTwin(profile, model, c, [&](const twin::TwinSample& s) {
    ++frames;
    const bool missing = std::isnan(s.node_c[0]);
    lost += missing;
    if (s.t_s >= 700.0 && s.t_s < 820.0) {
      ++in_gap;
      in_gap_lost += missing;
    }
    if (!missing && s.t_s >= 600.0) {
      if (std::isnan(stuck)) stuck = s.node_c[3];
      EXPECT_EQ(s.node_c[3], stuck) << s.t_s;
      reported_after_open = reported_after_open || s.heater_w > 0.5;
    }
    if (s.t_s >= 600.0) delivered_after_open = delivered_after_open || s.heater_delivered_w > 0.0;
  });
  EXPECT_EQ(in_gap_lost, in_gap);
  const double fraction = static_cast<double>(lost - in_gap) / static_cast<double>(frames - in_gap);
  EXPECT_NEAR(fraction, 0.2, 0.05);
  EXPECT_TRUE(reported_after_open);
  EXPECT_FALSE(delivered_after_open);
}

}  // namespace
}  // namespace tvac::analysis

namespace tvac::analysis {
namespace {

// "limit" (issue #24): each row's structure chosen on seeds 1001-1003, as an independent
// computation of every structure's RMSE there (flightRmse on the payload's own model) says, then
// flown on the judged seeds with that structure; the table prints every estimator's ratio to it.
TEST(Suite, TheLimitTakesTheStructureBestOnSeedsTheTableDoesNotJudge) {
  SuiteOptions options;
  options.estimators = {"oracle", "limit"};
  options.spreads = {0.05};
  options.periods_s = {4.0};
  std::vector<Scenario> flights;
  for (const auto& s : options.scenarios)
    if (s.name == "Test I" || s.name == "Pressure cycle") flights.push_back(s);
  options.scenarios = flights;
  const auto model = estimator::defaultModelFile().model;
  const auto r = runSuite(options, model, [](const std::string&) {});
  ASSERT_EQ(r.limit.size(), 2u);
  const auto& structures = limitStructures();
  ASSERT_GE(structures.size(), 4u);
  EXPECT_EQ(structures[0].name, "ours");
  for (const auto& c : r.limit) {
    auto tuning = options;
    tuning.scenarios.clear();
    for (const auto& s : options.scenarios)
      if (s.name == c.scenario) tuning.scenarios.push_back(s);
    tuning.seeds = {kLimitFirstSeed, kLimitFirstSeed + 1, kLimitFirstSeed + 2};
    std::vector<double> expected(structures.size(), 0.0);
    forEachFlight(
        tuning, model, [](const std::string&) {},
        [&](const SuiteFlight& f) {
          for (std::size_t j = 0; j < structures.size(); ++j) {
            estimator::EstimatorSettings settings;
            settings.name = "kalman";
            settings.kalman = structures[j].kalman;
            expected[j] +=
                flightRmse(f, estimator::ThermalModel(f.truth), settings, options.settle_s) / 3.0;
          }
        });
    ASSERT_EQ(c.tuning_rmse_c.size(), structures.size());
    for (std::size_t j = 0; j < structures.size(); ++j)
      EXPECT_NEAR(c.tuning_rmse_c[j], expected[j], 1e-9) << c.scenario << " " << structures[j].name;
    EXPECT_EQ(c.chosen, static_cast<std::size_t>(
                            std::min_element(expected.begin(), expected.end()) - expected.begin()))
        << c.scenario;
    // On the judged seeds, the chosen structure's own runs.
    auto judged = tuning;
    judged.seeds = options.seeds;
    std::vector<double> want;
    forEachFlight(
        judged, model, [](const std::string&) {},
        [&](const SuiteFlight& f) {
          estimator::EstimatorSettings settings;
          settings.name = "kalman";
          settings.kalman = structures[c.chosen].kalman;
          want.push_back(
              flightRmse(f, estimator::ThermalModel(f.truth), settings, options.settle_s));
        });
    std::vector<double> got;
    for (const auto& s : r.scores)
      if (s.estimator == "limit" && s.scenario == c.scenario) got.push_back(s.settled.rmse_c);
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-9);
  }
  std::ostringstream table;
  printSuite(table, r, options);
  EXPECT_NE(table.str().find("against the limit"), std::string::npos) << table.str();
  EXPECT_NE(table.str().find("oracle "), std::string::npos);
  EXPECT_NE(suiteJson(r, options).find("\"structure\""), std::string::npos);
}

// The oracle (the Kalman filter given each payload's own parameters and air law) is what the
// bounds ask of a perfect model: on the fault-free flights it beats the nominal filter on
// average and is never worse on a payload (within 1 %: on Test I at 1 s, seed 2, a payload 5 %
// off, the nominal model happens to do as well, 2.62 against 2.63 K), and a payload 20 % off is
// no harder for it than one 5 % off (its error is the filter's own, not the model's).
TEST(Suite, TheOracleWithThePayloadsOwnModelBeatsTheNominalFilter) {
  SuiteOptions options;
  options.estimators = {"kalman", "oracle"};
  options.periods_s = {1.0};
  std::vector<Scenario> flights;
  for (const auto& s : options.scenarios)
    if (s.name == "Test I" || s.name == "Radiosonde" || s.name == "Pressure cycle")
      flights.push_back(s);
  ASSERT_EQ(flights.size(), 3u);
  options.scenarios = flights;
  const auto r = runSuite(options, estimator::defaultModelFile().model, [](const std::string&) {});
  double oracle5 = 0.0, oracle20 = 0.0, nominal_sum = 0.0, oracle_sum = 0.0;
  int n5 = 0, n20 = 0;
  for (const auto& o : r.scores) {
    if (o.estimator != "oracle") continue;
    (o.spread < 0.1 ? oracle5 : oracle20) += o.settled.rmse_c;
    ++(o.spread < 0.1 ? n5 : n20);
    for (const auto& k : r.scores) {
      if (k.estimator == "kalman" && k.scenario == o.scenario && k.spread == o.spread &&
          k.seed == o.seed) {
        EXPECT_LT(o.settled.rmse_c, 1.01 * k.settled.rmse_c) << o.scenario << " seed " << o.seed;
        nominal_sum += k.settled.rmse_c;
        oracle_sum += o.settled.rmse_c;
      }
    }
  }
  ASSERT_GT(n5, 0);
  ASSERT_GT(n20, 0);
  EXPECT_LT(oracle20 / n20, 1.2 * oracle5 / n5);
  EXPECT_LT(oracle_sum, 0.8 * nominal_sum) << oracle_sum << " " << nominal_sum;
}

// Issue #24 item 6 (docs/estimator.md, section 8.11): with the offsets its opening soak measured,
// a flight whose sensors read +-0.3 K off scores as the same payload's flight without them (Test
// I, the same seeds and noise): within 10 % + 0.2 K on every seed for the live filter, the
// oracle and the smoother, where the uncorrected flight is up to 2.9 K off (seed 2 at 4 s: 6.10
// against 3.24 K). Flights without offsets get no more than 0.05 K worse (the soak's floor; the
// radiosonde's 1 s flight of seed 3 gains 0.08 K from the 0.03 K its 300 s soak reads).
TEST(Suite, TheSoakOffsetsBringABiasedFlightBackToTheUnbiasedOne) {
  SuiteOptions options;
  options.estimators = {"kalman", "oracle", "rts"};
  options.spreads = {0.05};
  std::vector<Scenario> flights;
  for (const auto& sc : options.scenarios)
    if (sc.name == "Test I" || sc.name == "Sensor biases" || sc.name == "Radiosonde")
      flights.push_back(sc);
  ASSERT_EQ(flights.size(), 3u);
  options.scenarios = flights;
  const auto model = estimator::defaultModelFile().model;
  options.settings.soak_offsets = false;
  const auto plain = runSuite(options, model, [](const std::string&) {});
  options.settings.soak_offsets = true;  // the default
  const auto soaked = runSuite(options, model, [](const std::string&) {});
  std::map<std::tuple<std::string, std::string, double, std::uint64_t>, double> before, after;
  for (const auto& o : plain.scores)
    before[{o.scenario, o.estimator, o.period_s, o.seed}] = o.settled.rmse_c;
  for (const auto& o : soaked.scores)
    after[{o.scenario, o.estimator, o.period_s, o.seed}] = o.settled.rmse_c;
  double worst_uncorrected = 0.0;
  for (const auto& [key, rmse] : after) {
    const auto& [scenario, estimator, period, seed] = key;
    const std::string what = scenario + " " + estimator + " " + std::to_string(period) +
                             " s seed " + std::to_string(seed);
    if (scenario == "Sensor biases") {
      const double unbiased = before.at({"Test I", estimator, period, seed});
      EXPECT_LT(std::abs(rmse - unbiased), 0.1 * unbiased + 0.2) << what;
      worst_uncorrected = std::max(worst_uncorrected, before.at(key) - unbiased);
    } else {
      EXPECT_LT(rmse, before.at(key) + 0.05) << what;
    }
  }
  EXPECT_GT(worst_uncorrected, 2.0);
}

}  // namespace
}  // namespace tvac::analysis

namespace tvac::analysis {
namespace {

// Issue #15's guard: each payload calibrated as a test engineer would (Test I and III without
// unknown heat, at 1 s, identify from Table 3 as the prior), then the whole suite with the
// calibrated filter, every spread, seed and frame period. No scenario gets worse than with the
// nominal model by more than 0.3 K (mean over seeds), the calibrated filter is within 0.3 K of the
// oracle's (the payload's own model) on the fault-free flights, and after the first 300 s no
// sample is further from the truth than the nominal filter's worst on the same flight plus 3 K
// (or 15 % of it, if that is more: the stuck sensor at ±20 %, seed 1, 25.7 against 22.7 K, both
// halved since the manoeuvre's rate relaxes, from 50.3 and 49.5 K), except with sensor biases
// (docs/estimator.md, section 8.5: a filter that trusts its model more trusts a biased sensor more;
// nothing estimates the offsets).
TEST(Suite, ACalibratedFilterIsNeverWorseThanTheNominalOneAndAsGoodAsTheOracle) {
  SuiteOptions options;
  options.estimators = {"kalman", "calibrated", "oracle"};
  options.judged = "calibrated";
  const auto model = estimator::defaultModelFile().model;
  options.calibrate = twinCalibration(model);
  const auto r = runSuite(options, model, [](const std::string&) {});
  std::map<std::tuple<std::string, double, double>, std::array<double, 3>> mean;
  for (const auto& c : r.scores) {
    if (c.estimator != "calibrated") continue;
    for (const auto& k : r.scores) {
      if (k.scenario != c.scenario || k.spread != c.spread || k.seed != c.seed ||
          k.period_s != c.period_s)
        continue;
      auto& m = mean[{c.scenario, c.spread, c.period_s}];
      if (k.estimator == "kalman") {
        m[0] += k.settled.rmse_c / 3.0;
        if (c.scenario != "Sensor biases") {
          EXPECT_LE(c.max_abs_settled_c,
                    k.max_abs_settled_c + std::max(3.0, 0.15 * k.max_abs_settled_c))
              << c.scenario << " " << c.spread << " " << c.period_s << " s seed " << c.seed;
        }
      }
      if (k.estimator == "calibrated") m[1] += k.settled.rmse_c / 3.0;
      if (k.estimator == "oracle") m[2] += k.settled.rmse_c / 3.0;
    }
  }
  ASSERT_EQ(mean.size(), options.scenarios.size() * 2 * 2);
  for (const auto& [key, m] : mean) {
    const auto& [scenario, spread, period] = key;
    SCOPED_TRACE(scenario + " " + std::to_string(spread) + " " + std::to_string(period) + " s");
    EXPECT_LE(m[1], m[0] + 0.3) << "nominal " << m[0] << ", calibrated " << m[1];
    if (scenario.rfind("Test", 0) == 0 || scenario == "Radiosonde" || scenario == "Step" ||
        scenario == "Pressure cycle" || scenario == "Sinusoid") {
      EXPECT_LE(m[1], m[2] + 0.3) << "oracle " << m[2] << ", calibrated " << m[1];
    }
  }
}

}  // namespace
}  // namespace tvac::analysis

namespace tvac::analysis {
namespace {

// Payloads drawn from a fit's uncertainty: each named parameter log-normal with its relative sd
// (the spread of 400 draws within 10 % of it), the exponent normal with its sd; parameters the
// fit does not name stay; the same seed draws the same payload.
TEST(SuiteTune, PayloadsAreDrawnFromTheFitsUncertainty) {
  auto p = estimator::ThermalModel::paperTable3().parameters();
  p.air_law = estimator::AirLaw{0.3, 0.0};
  estimator::FitRecord fit;
  fit.parameters = {{"c surface (J/K)", 381, 381, 0.1 * 381, ""},
                    {"g mainboard-surface (W/K)", 0.738, 0.738, 0.2 * 0.738, ""},
                    {"n (pressure exponent)", 0.3, 0.3, 0.05, ""},
                    {"g4 heater (W/K)", 2.63e-4, 2.63e-4, std::nan(""), "sd unknown"}};
  double s_c = 0, s_g = 0, s_n = 0;
  const int draws = 400;
  for (int k = 0; k < draws; ++k) {
    const auto d = drawFromFit(p, fit, static_cast<std::uint64_t>(k));
    s_c += std::pow(std::log(d.capacity_j_per_k[3] / 381.0), 2);
    s_g += std::pow(std::log(d.conductance_w_per_k(1, 3) / 0.738), 2);
    EXPECT_EQ(d.conductance_w_per_k(3, 1), d.conductance_w_per_k(1, 3));
    s_n += std::pow(d.air_law->exponent - 0.3, 2);
    EXPECT_EQ(d.capacity_j_per_k[0], p.capacity_j_per_k[0]);
    EXPECT_EQ(d.air_conductance_w_per_k[0], p.air_conductance_w_per_k[0]);  // sd unknown: kept
  }
  EXPECT_NEAR(std::sqrt(s_c / draws), 0.1, 0.01);
  EXPECT_NEAR(std::sqrt(s_g / draws), 0.2, 0.02);
  EXPECT_NEAR(std::sqrt(s_n / draws), 0.05, 0.005);
  EXPECT_EQ(drawFromFit(p, fit, 7).capacity_j_per_k, drawFromFit(p, fit, 7).capacity_j_per_k);
}

// With the form identify did not choose in the record, every second payload flies that law as it
// was fitted, the others the chosen law drawn with its sd: the law's form is uncertain too.
TEST(SuiteTune, EverySecondPayloadFliesTheLawsOtherForm) {
  auto p = estimator::ThermalModel::paperTable3().parameters();
  p.air_law = estimator::AirLaw{0.3, 0.0};
  estimator::FitRecord fit;
  fit.parameters = {{"n (pressure exponent)", 0.3, 0.3, 0.05, ""},
                    {"c surface (J/K)", 381, 381, 0.1 * 381, ""}};
  fit.other_law = estimator::AirLaw{0.45, 0.3};
  int other = 0, chosen = 0;
  for (std::uint64_t k = 1; k <= 40; ++k) {
    const auto d = drawFromFit(p, fit, k);
    ASSERT_TRUE(d.air_law.has_value());
    if (k % 2 == 0) {
      EXPECT_EQ(*d.air_law, *fit.other_law);
      ++other;
    } else {
      EXPECT_EQ(d.air_law->floor, 0.0);
      EXPECT_NE(d.air_law->exponent, 0.3);  // drawn with its sd
      ++chosen;
    }
    EXPECT_NE(d.capacity_j_per_k[3], 381.0);  // the other parameters are drawn either way
  }
  EXPECT_EQ(other, 20);
  EXPECT_EQ(chosen, 20);
  fit.other_law.reset();
  EXPECT_EQ(drawFromFit(p, fit, 2).air_law->floor, 0.0);
}

// With the fit's correlation rows in the record, the draws are correlated as the posterior is:
// the sample correlation of two parameters' log draws comes out as the record's (0.9 here, and
// -0.6 for a third), their spreads still their sds.
TEST(SuiteTune, PayloadsAreDrawnWithTheFitsCorrelations) {
  auto p = estimator::ThermalModel::paperTable3().parameters();
  p.air_law = estimator::AirLaw{0.3, 0.0};
  estimator::FitRecord fit;
  fit.parameters = {{"c surface (J/K)", 381, 381, 0.1 * 381, "", {1.0, 0.9, -0.6}},
                    {"g4 surface (W/K)", 0.0863, 0.0863, 0.2 * 0.0863, "", {0.9, 1.0, -0.6}},
                    {"n (pressure exponent)", 0.3, 0.3, 0.05, "", {-0.6, -0.6, 1.0}}};
  const int draws = 4000;
  std::vector<double> a, b, c;
  for (int k = 0; k < draws; ++k) {
    const auto d = drawFromFit(p, fit, static_cast<std::uint64_t>(k) + 1);
    a.push_back(std::log(d.capacity_j_per_k[3] / 381.0));
    b.push_back(std::log(d.air_conductance_w_per_k[3] / p.air_conductance_w_per_k[3]));
    c.push_back(d.air_law->exponent - 0.3);
  }
  auto corr = [&](const std::vector<double>& x, const std::vector<double>& y) {
    double sx = 0, sy = 0, sxy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      sx += x[i] * x[i];
      sy += y[i] * y[i];
      sxy += x[i] * y[i];
    }
    return sxy / std::sqrt(sx * sy);
  };
  EXPECT_NEAR(corr(a, b), 0.9, 0.03);
  EXPECT_NEAR(corr(a, c), -0.6, 0.05);
  double s_a = 0, s_b = 0;
  for (int k = 0; k < draws; ++k) {
    s_a += a[static_cast<std::size_t>(k)] * a[static_cast<std::size_t>(k)];
    s_b += b[static_cast<std::size_t>(k)] * b[static_cast<std::size_t>(k)];
  }
  EXPECT_NEAR(std::sqrt(s_a / draws), 0.1, 0.01);
  EXPECT_NEAR(std::sqrt(s_b / draws), 0.2, 0.02);
  // Without the rows the same seeds draw independently.
  for (auto& q : fit.parameters) q.correlation.clear();
  a.clear();
  b.clear();
  for (int k = 0; k < draws; ++k) {
    const auto d = drawFromFit(p, fit, static_cast<std::uint64_t>(k) + 1);
    a.push_back(std::log(d.capacity_j_per_k[3] / 381.0));
    b.push_back(std::log(d.air_conductance_w_per_k[3] / p.air_conductance_w_per_k[3]));
  }
  EXPECT_NEAR(corr(a, b), 0.0, 0.05);
  // A semidefinite posterior (the two pinned together exactly, so no Cholesky factor exists)
  // still draws them together, not independently.
  fit.parameters.resize(2);
  fit.parameters[0].correlation = {1.0, 1.0};
  fit.parameters[1].correlation = {1.0, 1.0};
  a.clear();
  b.clear();
  for (int k = 0; k < 400; ++k) {
    const auto d = drawFromFit(p, fit, static_cast<std::uint64_t>(k) + 1);
    a.push_back(std::log(d.capacity_j_per_k[3] / 381.0));
    b.push_back(std::log(d.air_conductance_w_per_k[3] / p.air_conductance_w_per_k[3]));
  }
  EXPECT_GT(corr(a, b), 0.999);
}

// The rules of tuning on the suite: a heat-bias noise below its physical floor starts at the
// floor (and says so), J never ends above its start, the rows are each scenario before and
// after, and a result that does not clear the refusal margin keeps the start (here a margin no
// tune can meet: every scenario must improve by 5 K).
TEST(SuiteTune, AStartBelowTheFloorIsRaisedAndAWorseResultIsRefused) {
  SuiteTuneOptions o;
  std::vector<Scenario> chosen;
  for (const auto& s : o.scenarios)
    if (s.name == "Test I" || s.name == "Pressure cycle") chosen.push_back(s);
  o.scenarios = chosen;
  o.seeds = {1};
  o.period_s = 4.0;
  o.max_evaluations = 8;
  o.max_worse_c = -5.0;
  estimator::EstimatorSettings start;
  start.name = "kalman";
  start.kalman.bias_noise_w2_per_s = 1e-7;
  const auto model = estimator::ThermalModel::paperTable3();
  const auto r = tuneOnSuite(model, std::nullopt, start, {}, o, [](const std::string&) {});
  ASSERT_EQ(r.tune.raised, std::vector<std::string>{"bias_noise_w2_per_s"});
  EXPECT_GE(r.tune.settings.kalman.bias_noise_w2_per_s, o.bias_noise_floor_w2_per_s);
  EXPECT_LE(r.tune.cost_c, r.tune.start_cost_c);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].name, "Test I");
  EXPECT_EQ(r.flights, 2u);
  EXPECT_TRUE(r.refused);
  EXPECT_NE(r.why.find("Test I"), std::string::npos) << r.why;
  EXPECT_EQ(r.settings.kalman.bias_noise_w2_per_s, 1e-7);  // the start, as it was
  // Tuning a DOB on the suite is refused by name.
  estimator::EstimatorSettings dob;
  EXPECT_THROW(tuneOnSuite(model, std::nullopt, dob, {}, o, [](const std::string&) {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace tvac::analysis
