#include "analysis/suite.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <random>
#include <stdexcept>
#include <tuple>

#include "analysis/replay.h"
#include "common/check.h"
#include "common/input_error.h"
#include "common/number_text.h"
#include "estimator/envelope.h"
#include "estimator/kalman.h"
#include "estimator/registry.h"
#include "estimator/sensor_offsets.h"
#include "profiles/profile_file.h"

namespace tvac::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Scenario scenario(std::string name, std::string profile, ScenarioKind kind) {
  Scenario s;
  s.name = std::move(name);
  s.profile = std::move(profile);
  s.kind = kind;
  return s;
}

/// The RMSE bound of each scenario for the ±5 % payloads (issue #14's table).
double rmseBound(const std::string& scenario) {
  static const std::map<std::string, double> kBounds = {
      {"Test I", 3.0},         {"Test II", 3.0},    {"Test III", 3.0},       {"Radiosonde", 3.0},
      {"Sinusoid", 4.5},       {"Step", 3.5},       {"Pressure cycle", 2.0}, {"T3 stuck", 4.0},
      {"Dropouts + gap", 3.5}, {"Board heat", 3.0}, {"Sensor biases", 4.0},  {"Heater open", 3.5}};
  const auto it = kBounds.find(scenario);
  return it == kBounds.end() ? kNaN : it->second;
}

bool nominalSpread(double spread) { return spread <= 0.05 + 1e-12; }

/// The radical inverse of k in `base` (the Halton sequence): 1/2, 1/4, 3/4, 1/8, ... in base 2.
double radicalInverse(std::uint64_t k, std::uint64_t base) {
  double out = 0.0, scale = 1.0 / static_cast<double>(base);
  for (; k > 0; k /= base, scale /= static_cast<double>(base))
    out += static_cast<double>(k % base) * scale;
  return out;
}

/// The truth's pressure law for one seed: a radiative floor f in [0.2, 0.4] and an exponent n
/// in [0.4, 0.6], from the seed's point of a Halton sequence (bases 2 and 3), so that the first
/// few seeds already spread over both ranges (seeds 1-3: f 0.30, 0.25, 0.35; n 0.47, 0.53,
/// 0.42). A pseudo-random draw per seed did not: mt19937_64 seeded with seed * K + C gave
/// f 0.387, 0.380, 0.386 and n 0.45, 0.43, 0.46 for seeds 1-3, one law three times.
std::pair<double, double> pressureLaw(std::uint64_t seed) {
  const double f = 0.2 + 0.2 * radicalInverse(seed, 2);
  const double n = 0.4 + 0.2 * radicalInverse(seed, 3);
  return {f, n};
}

/// Sensor biases of +-size, the signs from the seed.
Eigen::VectorXd biases(double size, int nodes, std::uint64_t seed) {
  std::mt19937_64 rng(seed + 0x7f4a7c15ULL);
  Eigen::VectorXd b(nodes);
  for (int i = 0; i < nodes; ++i) b[i] = (rng() & 1u) ? size : -size;
  return b;
}

struct Series {
  std::vector<double> estimate;
  std::vector<double> sd;  ///< the estimate's sd per sample (empty: the estimator has none)
  std::vector<std::pair<double, std::string>> events;
};

Series runEstimator(const std::string& name, const estimator::EstimatorSettings& base,
                    const estimator::ThermalModel& model, const estimator::ThermalModel& truth,
                    const std::function<const SuiteCalibrated&()>& calibrated,
                    const SuiteFlight& flight) {
  const double period_s = flight.period_s;
  const auto& samples = flight.samples;
  const bool opens_with_soak = flight.opens_with_soak;
  Series out;
  const auto which = findSuiteEstimator(name);
  TVAC_CHECK(which.has_value(), "suite estimator '" + name + "' was checked before the run");
  const int n = model.size();
  if (which->kind.empty()) {  // the raw reading
    SampleFeed feed(n, false);
    const int raw = rawNode(model);
    for (const auto& s : samples) {
      feed.take(s.node_c.data(), s.heater_w);
      out.estimate.push_back(feed.nodes()[raw]);
    }
    return out;
  }
  // The row on its model: the nominal one, the payload's own, or a calibration's (with the
  // settings the calibration's tune found, where it tuned).
  auto settings = base;
  settings.name = std::string(which->kind);
  settings.envelope_min_c = flight.envelope_min_c;
  settings.envelope_max_c = flight.envelope_max_c;
  const estimator::ThermalModel* m = &model;
  if (which->model == SuiteModel::kTruth || which->model == SuiteModel::kLimit) m = &truth;
  if (which->model == SuiteModel::kCalibrated) {
    m = &calibrated().model;
    if (calibrated().kalman) settings.kalman = *calibrated().kalman;
  }
  // Sensor offsets from the flight's opening soak: the live estimators take them from the soak's
  // end on, the smoother over the whole flight.
  estimator::OpeningSoak soak(*m, settings.kalman.pressure_exponent,
                              opens_with_soak && settings.soak_offsets);
  auto soaked = [&](const twin::TwinSample& s) {
    return soak.take(s.segment, s.t_s, s.heater_w, s.node_c, s.reference_c, s.pressure_kpa);
  };
  std::optional<estimator::ThermalModel> with_offsets;
  if (!estimator::estimatorKind(settings.name).live) {  // the smoother: the whole record at once
    std::optional<estimator::SoakOffsets> told;
    for (std::size_t k = 0; k < samples.size() && soak.measuring(); ++k) told = soaked(samples[k]);
    if (!told) told = soak.finish();
    if (told && told->measured())
      m = &with_offsets.emplace(estimator::withSensorOffsets(*m, *told));
    SampleFeed feed(m->size(), true);
    estimator::FilterInputs inputs(m->size());
    inputs.reserve(samples.size());
    for (const auto& s : samples) {
      feed.take(s.node_c.data(), s.heater_w);
      inputs.push(period_s, feed.heater(), feed.nodes().data(), s.pressure_kpa);
    }
    std::vector<estimator::SampleFlag> flags;
    out.estimate = estimator::smoothT4(*m, settings.kalman, period_s, inputs, &out.sd, &flags);
    estimator::clampToEnvelope(out.estimate, &out.sd, settings.envelope_min_c,
                               settings.envelope_max_c);
    for (auto& f : flags) out.events.emplace_back(samples[f.sample].t_s, std::move(f.text));
    return out;
  }
  const auto est = estimator::makeEstimator(settings, *m, period_s);
  if (soak.active()) est->awaitSensorOffsets();
  SampleFeed feed(m->size(), est->takesMissingReadings());
  // A lagged estimator's estimates land on the samples they are for, as they come due.
  const bool lagged = est->lagS() > 0.0;
  if (lagged) {
    out.estimate.assign(samples.size(), kNaN);
    out.sd.assign(samples.size(), kNaN);
  }
  auto place = [&](std::size_t taken) {
    for (const auto& d : est->lagged()) {
      out.estimate[taken - d.back] = d.t4_c;
      out.sd[taken - d.back] = d.sd_c;
    }
  };
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    if (const auto told = soaked(s))
      est->setSensorOffsets(told->measured() ? told->applied_c : estimator::sensorOffsets(*m));
    feed.take(s.node_c.data(), s.heater_w);
    const double e = est->step(feed.heater(), feed.nodes(), s.pressure_kpa);
    if (lagged) {
      place(k);
    } else {
      out.estimate.push_back(e);
      if (const double sd = est->sd(); std::isfinite(sd) || !out.sd.empty()) {
        out.sd.resize(out.estimate.size(), kNaN);
        out.sd.back() = sd;
      }
    }
    for (auto& f : est->takeFlags()) out.events.emplace_back(s.t_s, std::move(f));
  }
  if (lagged && !samples.empty()) {
    est->finishLagged();  // the flight's last lag_s: from the samples there are
    place(samples.size() - 1);
  }
  return out;
}

double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t i = from; i < to && i < v.size(); ++i) {
    if (std::isfinite(v[i])) {
      sum += v[i];
      ++count;
    }
  }
  return count ? sum / static_cast<double>(count) : kNaN;
}

void score(ScenarioScore& sc, const Scenario& scenario, const std::vector<twin::TwinSample>& s,
           const Series& series, double settle_s) {
  estimator::TestMetricsAccumulator acc(settle_s);
  const std::size_t count = s.size();
  std::vector<double> e(count, kNaN);
  const double t0 = s.empty() ? 0.0 : s.front().t_s;
  double max_abs = 0.0;
  std::size_t banded = 0, inside = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double est = series.estimate[i];
    if (!std::isfinite(est)) {
      sc.finite = false;
      continue;
    }
    e[i] = s[i].reference_c - est;
    acc.add(s[i].t_s, s[i].segment, s[i].reference_c, est);
    if (s[i].t_s - t0 < settle_s) continue;
    max_abs = std::max(max_abs, std::abs(e[i]));
    if (i < series.sd.size() && std::isfinite(series.sd[i])) {
      ++banded;
      inside += std::abs(e[i]) <= 1.96 * series.sd[i];
    }
  }
  sc.settled = acc.result().settled;
  sc.max_abs_settled_c = max_abs;
  if (banded > 0) sc.band95_coverage = static_cast<double>(inside) / static_cast<double>(banded);
  sc.events = series.events.size();

  // conv5: from the reference's first 5 K move away from where it started.
  std::size_t start = count;
  for (std::size_t i = 0; i < count; ++i) {
    if (std::abs(s[i].reference_c - s.front().reference_c) > 5.0) {
      start = i;
      break;
    }
  }
  for (std::size_t i = start; i < count; ++i) {
    std::size_t j = i;
    while (j < count && s[j].t_s - s[i].t_s <= 60.0 && std::isfinite(e[j]) && std::abs(e[j]) < 5.0)
      ++j;
    if (j < count && s[j].t_s - s[i].t_s > 60.0) {
      sc.conv5_s = s[i].t_s - s[start].t_s;
      break;
    }
    i = j;  // the window broke at j: no start before it can hold
  }

  if (scenario.kind == ScenarioKind::kStep && std::isfinite(scenario.step_at_s)) {
    const double period = count > 1 ? s[1].t_s - s[0].t_s : 1.0;
    auto index = [&](double t) {
      return static_cast<std::size_t>(std::clamp((t - t0) / period, 0.0, double(count)));
    };
    const std::size_t step = index(scenario.step_at_s);
    const double before = mean(series.estimate, index(scenario.step_at_s - 300.0), step);
    const double after = mean(series.estimate, index(s.back().t_s - 300.0), count);
    const double rise = after - before;
    for (std::size_t i = step; i < count && std::abs(rise) > 0.0; ++i) {
      const double done = (series.estimate[i] - before) / rise;
      if (std::isnan(sc.t63_s) && done >= 0.632) sc.t63_s = s[i].t_s - scenario.step_at_s;
      if (std::isnan(sc.t90_s) && done >= 0.9) {
        sc.t90_s = s[i].t_s - scenario.step_at_s;
        break;
      }
    }
    const std::size_t from = index(scenario.step_at_s - 600.0);
    const double m = mean(e, from, step);
    double ss = 0.0;
    std::size_t k = 0;
    for (std::size_t i = from; i < step; ++i) {
      if (std::isfinite(e[i])) {
        ss += (e[i] - m) * (e[i] - m);
        ++k;
      }
    }
    sc.sd_c = k > 1 ? std::sqrt(ss / static_cast<double>(k - 1)) : kNaN;
  }
  if (std::isfinite(scenario.fault_at_s)) {
    const char* sign = scenario.kind == ScenarioKind::kStuck ? "stuck" : "heater delivers about";
    for (const auto& [t, text] : series.events) {
      if (t >= scenario.fault_at_s && text.find(sign) != std::string::npos) {
        sc.flagged_after_s = t - scenario.fault_at_s;
        break;
      }
    }
  }
}

std::string kText(double v, int decimals = 2) {
  return std::isfinite(v) ? fixedText(v, decimals) : std::string("-");
}

/// One bound on one group of runs (the same scenario, spread and period over the seeds).
struct Bound {
  std::string what;
  double (*value)(const ScenarioScore&);
  bool upper;  ///< value <= limit (else >=)
  double limit;
  std::string unit;
};

std::vector<Bound> boundsFor(const Scenario& s) {
  std::vector<Bound> b;
  const double rmse = rmseBound(s.name);
  auto rmse_of = [](const ScenarioScore& x) { return x.settled.rmse_c; };
  switch (s.kind) {
    case ScenarioKind::kTest:
      b.push_back({"RMSE", rmse_of, true, rmse, " K"});
      b.push_back({"|MEAN|", [](const ScenarioScore& x) { return std::abs(x.settled.mean_c); },
                   true, 2.0, " K"});
      b.push_back({"R²", [](const ScenarioScore& x) { return x.settled.r2; }, false, 0.98, ""});
      b.push_back(
          {"slope", [](const ScenarioScore& x) { return x.settled.slope; }, false, 0.95, ""});
      b.push_back(
          {"slope", [](const ScenarioScore& x) { return x.settled.slope; }, true, 1.05, ""});
      if (s.conv5)
        b.push_back({"conv5", [](const ScenarioScore& x) { return x.conv5_s; }, true, 150.0, " s"});
      break;
    case ScenarioKind::kStep:
      b.push_back({"t63", [](const ScenarioScore& x) { return x.t63_s; }, true, 90.0, " s"});
      b.push_back({"t90", [](const ScenarioScore& x) { return x.t90_s; }, true, 150.0, " s"});
      b.push_back({"RMSE", rmse_of, true, rmse, " K"});
      b.push_back({"sd", [](const ScenarioScore& x) { return x.sd_c; }, true, 1.2, " K"});
      break;
    case ScenarioKind::kStuck:
      b.push_back({"flagged after", [](const ScenarioScore& x) { return x.flagged_after_s; }, true,
                   40.0, " s"});
      b.push_back({"RMSE", rmse_of, true, rmse, " K"});
      break;
    case ScenarioKind::kDropouts:
      b.push_back(
          {"finite", [](const ScenarioScore& x) { return x.finite ? 1.0 : 0.0; }, false, 1.0, ""});
      b.push_back({"RMSE", rmse_of, true, rmse, " K"});
      break;
    case ScenarioKind::kHeaterOpen:
      b.push_back({"flagged after", [](const ScenarioScore& x) { return x.flagged_after_s; }, true,
                   1e9, " s"});
      b.push_back({"RMSE", rmse_of, true, rmse, " K"});
      b.push_back({"max |e|", [](const ScenarioScore& x) { return x.max_abs_settled_c; }, true,
                   15.0, " K"});
      break;
    case ScenarioKind::kFlight:
      b.push_back({"RMSE", rmse_of, true, rmse, " K"});
      break;
  }
  return b;
}

std::string limitText(const Bound& b) {
  if (b.limit >= 1e9) return b.what + " (any)";
  return b.what + (b.upper ? " <= " : " >= ") + shortText(b.limit) + b.unit;
}

void addChecks(SuiteResult& result, const Scenario& scenario, double spread, double period,
               const std::vector<const ScenarioScore*>& judged,
               const std::vector<const ScenarioScore*>& smoothed) {
  if (judged.empty()) return;
  auto check = [&](std::string what, double worst_value, std::uint64_t seed, bool pass,
                   const std::string& unit) {
    BoundCheck c;
    c.scenario = scenario.name;
    c.spread = spread;
    c.period_s = period;
    c.what = std::move(what);
    c.worst = kText(worst_value) + unit + (seed ? " (seed " + std::to_string(seed) + ")" : "");
    c.pass = pass;
    result.checks.push_back(std::move(c));
  };
  if (nominalSpread(spread)) {
    for (const auto& b : boundsFor(scenario)) {
      // The worst seed decides; a missing value (never converged, never flagged) fails.
      const ScenarioScore* worst = nullptr;
      double worst_value = 0.0;
      bool pass = true;
      for (const auto* sc : judged) {
        const double v = b.value(*sc);
        const bool ok = std::isfinite(v) && (b.upper ? v <= b.limit : v >= b.limit);
        const bool worse = !worst || (!ok && pass) ||
                           (ok == pass && (b.upper ? v > worst_value : v < worst_value));
        if (worse) {
          worst = sc;
          worst_value = v;
        }
        pass = pass && ok;
      }
      check(limitText(b), worst_value, worst->seed, pass, b.unit);
    }
  } else if (scenario.kind == ScenarioKind::kTest) {
    // Payloads ±20 % off: RMSE 5 K on average over the seeds, none above 8 K.
    double sum = 0.0, worst = 0.0;
    std::uint64_t worst_seed = 0;
    bool finite = true;
    for (const auto* sc : judged) {
      const double v = sc->settled.rmse_c;
      finite = finite && std::isfinite(v);
      sum += v;
      if (!(v <= worst)) {
        worst = v;
        worst_seed = sc->seed;
      }
    }
    const double avg = sum / static_cast<double>(judged.size());
    check("mean RMSE <= 5 K", avg, 0, finite && avg <= 5.0, " K");
    check("RMSE <= 8 K", worst, worst_seed, finite && worst <= 8.0, " K");
  }
  // The smoother: at most half the live filter's RMSE, on each seed.
  if (!smoothed.empty() && smoothed.size() == judged.size()) {
    double worst = 0.0;
    std::uint64_t worst_seed = 0;
    bool pass = true;
    for (std::size_t i = 0; i < judged.size(); ++i) {
      const double ratio = smoothed[i]->settled.rmse_c / judged[i]->settled.rmse_c;
      const bool ok = std::isfinite(ratio) && ratio <= 0.5;
      if (!(ratio <= worst)) {
        worst = ratio;
        worst_seed = judged[i]->seed;
      }
      pass = pass && ok;
    }
    check("rts RMSE <= 0.5 x live", worst, worst_seed, pass, " x");
  }
}

std::string spreadText(double spread) { return "±" + shortText(spread * 100.0) + " %"; }

void writeSeries(const SuiteOptions& options, const Scenario& scenario, double spread,
                 std::uint64_t seed, double period, const std::vector<twin::TwinSample>& samples,
                 const std::vector<Series>& series) {
  std::string stem = scenario.name;
  for (char& c : stem) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '-';
  }
  const auto path = (std::filesystem::path(options.series_dir) /
                     (stem + "-" + shortText(spread * 100.0) + "pc-seed" + std::to_string(seed) +
                      "-" + shortText(period) + "s.csv"))
                        .string();
  std::error_code ec;
  std::filesystem::create_directories(options.series_dir, ec);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw InputError(path, 0, "", std::string("cannot create: ") + std::strerror(errno));
  std::fprintf(f, "t_s,segment,T4_ref_c,air_c,p_kpa,heater_w,delivered_w,unknown_w");
  for (Eigen::Index i = 0; i < samples.front().node_c.size(); ++i)
    std::fprintf(f, ",T%d_c", int(i));
  for (const auto& e : options.estimators) std::fprintf(f, ",%s_c", e.c_str());
  std::fprintf(f, "\n");
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    std::fprintf(f, "%.3f,%d,%.4f,%.4f,%.3f,%.4f,%.4f,%.4f", s.t_s, s.segment, s.reference_c,
                 s.air_true_c, s.pressure_kpa, s.heater_w, s.heater_delivered_w,
                 s.unmodelled_heat_w);
    for (Eigen::Index i = 0; i < s.node_c.size(); ++i) std::fprintf(f, ",%.4f", s.node_c[i]);
    for (const auto& e : series) std::fprintf(f, ",%.4f", e.estimate[k]);
    std::fprintf(f, "\n");
  }
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || bad) throw InputError(path, 0, "", "writing the series failed");
}

}  // namespace

std::vector<Scenario> standardScenarios() {
  std::vector<Scenario> out;
  auto test1 = scenario("Test I", "builtin:test1", ScenarioKind::kTest);
  test1.conv5 = true;
  out.push_back(test1);
  auto test2 = scenario("Test II", "builtin:test2", ScenarioKind::kTest);
  test2.conv5 = true;
  out.push_back(test2);
  out.push_back(scenario("Test III", "builtin:test3", ScenarioKind::kTest));
  out.push_back(scenario("Radiosonde", "builtin:radiosonde", ScenarioKind::kFlight));
  out.push_back(scenario("Sinusoid", "builtin:sinusoid", ScenarioKind::kFlight));
  auto step = scenario("Step", "builtin:step", ScenarioKind::kStep);
  step.step_at_s = 1800.0;  // the end of the profile's soak
  out.push_back(step);
  out.push_back(scenario("Pressure cycle", "builtin:pressure-cycle", ScenarioKind::kFlight));
  auto stuck = scenario("T3 stuck", "builtin:test1", ScenarioKind::kStuck);
  stuck.faults.stuck_node = 3;
  stuck.faults.stuck_from_s = stuck.fault_at_s = 600.0;
  out.push_back(stuck);
  auto drop = scenario("Dropouts + gap", "builtin:test1", ScenarioKind::kDropouts);
  drop.faults.dropout_fraction = 0.2;
  drop.faults.gap_from_s = 700.0;
  drop.faults.gap_s = 120.0;
  out.push_back(drop);
  auto bursts = scenario("Board heat", "builtin:test1", ScenarioKind::kFlight);
  bursts.burst_w = 1.0;
  bursts.burst_from_s = 400.0;
  bursts.burst_s = 120.0;
  bursts.burst_every_s = 400.0;
  out.push_back(bursts);
  auto bias = scenario("Sensor biases", "builtin:test1", ScenarioKind::kFlight);
  bias.sensor_bias_c = 0.3;
  out.push_back(bias);
  auto open = scenario("Heater open", "builtin:test1", ScenarioKind::kHeaterOpen);
  open.faults.heater_open_from_s = open.fault_at_s = 600.0;
  open.heater_setpoint_c = 20.0;  // at work from the ascent on
  out.push_back(open);
  return out;
}

bool SuiteResult::passed() const {
  return std::all_of(checks.begin(), checks.end(), [](const BoundCheck& c) { return c.pass; });
}

namespace {

/// The profile a scenario flies: its own, with the board heat bursts added.
profiles::Profile scenarioProfile(const Scenario& scenario) {
  auto profile = profiles::loadProfile(scenario.profile);
  if (scenario.burst_w != 0.0 && scenario.burst_every_s > 0.0) {
    for (double t = scenario.burst_from_s; t < profile.nominalDuration_s();
         t += scenario.burst_every_s) {
      profiles::Disturbance d;
      d.kind = profiles::DisturbanceKind::kHeatLoad;
      d.node = "mainboard";
      d.start_s = t;
      d.duration_s = scenario.burst_s;
      d.power_w = scenario.burst_w;
      profile.disturbances.push_back(d);
    }
  }
  return profile;
}

}  // namespace

void forEachFlight(const SuiteOptions& options, const estimator::ThermalModel& model,
                   const std::function<void(const std::string&)>& progress,
                   const std::function<void(const SuiteFlight&)>& sink) {
  std::vector<profiles::Profile> loaded;
  for (const auto& sc : options.scenarios) loaded.push_back(scenarioProfile(sc));
  for (std::size_t k = 0; k < options.scenarios.size(); ++k) {
    const auto& scenario = options.scenarios[k];
    for (double spread : options.spreads) {
      progress(scenario.name +
               (options.draw ? ", payloads as drawn" : ", payloads " + spreadText(spread)));
      for (double period : options.periods_s) {
        for (std::uint64_t seed : options.seeds) {
          SuiteFlight flight;
          flight.scenario = &scenario;
          flight.opens_with_soak = !loaded[k].segments.empty() &&
                                   loaded[k].segments.front().kind == profiles::SegmentKind::kSoak;
          flight.envelope_min_c = loaded[k].chamber.min_temperature_c - estimator::kEnvelopeMarginK;
          flight.envelope_max_c = loaded[k].chamber.max_temperature_c + estimator::kEnvelopeMarginK;
          flight.spread = spread;
          flight.period_s = period;
          flight.seed = seed;
          if (options.draw) {
            flight.truth = options.draw(model.parameters(), spread, seed);
          } else {
            flight.truth = twin::perturbedParameters(model.parameters(), spread, seed);
            auto [floor, exponent] = pressureLaw(seed);
            if (std::isfinite(options.truth_floor)) floor = options.truth_floor;
            if (std::isfinite(options.truth_exponent)) exponent = options.truth_exponent;
            flight.truth.air_law = estimator::AirLaw{exponent, floor};
          }
          const auto law = flight.truth.air_law.value_or(estimator::AirLaw{});
          twin::TwinConfig config;
          config.sample_period_s = period;
          config.seed = seed;
          config.mismatch = 0.0;  // the twin's payload is the truth drawn above
          config.air_pressure_floor = law.floor;
          config.air_pressure_exponent = law.exponent;
          config.faults = scenario.faults;
          if (std::isfinite(scenario.heater_setpoint_c))
            config.heater.setpoint_c = scenario.heater_setpoint_c;
          if (scenario.sensor_bias_c != 0.0)
            config.faults.sensor_bias_c = biases(scenario.sensor_bias_c, model.size(), seed);
          twin::runTwin(loaded[k], estimator::ThermalModel(flight.truth), config,
                        [&](const twin::TwinSample& s) { flight.samples.push_back(s); });
          sink(flight);
        }
      }
    }
  }
}

double flightRmse(const SuiteFlight& flight, const estimator::ThermalModel& model,
                  const estimator::EstimatorSettings& settings, double settle_s) {
  const estimator::ThermalModel truth(flight.truth);
  const auto series = runEstimator(
      settings.name, settings, model, truth,
      []() -> const SuiteCalibrated& {
        TVAC_CHECK(false, "flightRmse scores a live estimator on its model");
      },
      flight);
  ScenarioScore sc;
  score(sc, *flight.scenario, flight.samples, series, settle_s);
  return sc.settled.rmse_c;
}

const std::vector<SuiteEstimator>& suiteEstimators() {
  static const std::vector<SuiteEstimator> kVariants = {
      {"raw", "", SuiteModel::kNominal, "the surface reading"},
      {"oracle", estimator::kKalmanFilter, SuiteModel::kTruth,
       "the Kalman filter given each payload's own parameters and air law: what the bounds ask "
       "of a perfect model"},
      {"oracle-lag", estimator::kLaggedFilter, SuiteModel::kTruth,
       "the fixed-lag smoother (lag_s, default 60 s) given each payload's own parameters and air "
       "law"},
      {"calibrated", estimator::kKalmanFilter, SuiteModel::kCalibrated,
       "the Kalman filter on the model identify fits to each payload's Test I and III, from "
       "--model as the prior"},
      {"calibrated-rts", estimator::kSmoother, SuiteModel::kCalibrated,
       "the smoother on that model"},
      {"limit", estimator::kKalmanFilter, SuiteModel::kLimit,
       "the best of a few filter structures given each payload's own parameters and air law, "
       "chosen per row on seeds 1001-1003 (what a live estimate can reach; every estimator's "
       "ratio to it is printed)"},
  };
  return kVariants;
}

const std::vector<LimitStructure>& limitStructures() {
  static const std::vector<LimitStructure> kStructures = [] {
    std::vector<LimitStructure> out;
    const estimator::KalmanSettings ours;
    out.push_back({"ours", ours});
    auto no_bias = ours;
    no_bias.bias_nodes.clear();
    out.push_back({"ours without heat biases", no_bias});
    auto relaxing = ours;
    relaxing.rate_decay_s = 30.0;
    relaxing.manoeuvre_rate_decay_s = 0.0;  // as the steady mode's
    out.push_back({"ours, the rate relaxing in both modes", relaxing});
    // The plain filter: one mode, the rate relaxing in 10 s (T4 a random walk of q = r tau^2
    // beyond that), no heat biases, no gate.
    for (const double q : {0.1, 0.3, 1.0}) {
      auto plain = ours;
      plain.manoeuvre_rate_noise_k2_per_s3 = 0.0;
      plain.rate_decay_s = 10.0;
      plain.rate_noise_k2_per_s3 = q / 100.0;
      plain.bias_nodes.clear();
      plain.gate_sd = 0.0;
      out.push_back({"plain q=" + shortText(q), plain});
    }
    auto guarded = out.back();
    guarded.kalman = out[out.size() - 2].kalman;  // q = 0.3
    guarded.kalman.bias_nodes = ours.bias_nodes;
    guarded.kalman.gate_sd = ours.gate_sd;
    guarded.name = "plain q=0.3 with heat biases and gate";
    out.push_back(guarded);
    return out;
  }();
  return kStructures;
}

std::optional<SuiteEstimator> findSuiteEstimator(std::string_view name) {
  for (const auto& v : suiteEstimators())
    if (v.name == name) return v;
  if (const auto* k = estimator::findEstimator(name))
    return SuiteEstimator{k->name, k->name, SuiteModel::kNominal, k->help};
  return std::nullopt;
}

std::string suiteEstimatorList() {
  std::string out = "raw, " + estimator::estimatorList(false);
  for (const auto& v : suiteEstimators())
    if (!v.kind.empty()) out += ", " + std::string(v.name);
  return out;
}

SuiteResult runSuite(const SuiteOptions& options, const estimator::ThermalModel& model,
                     const std::function<void(const std::string&)>& progress) {
  SuiteResult result;
  result.judged = options.judged;
  const auto& e = options.estimators;
  auto listed = [&](std::string_view name) {
    return std::find(e.begin(), e.end(), name) != e.end();
  };
  // Everything read and checked before anything runs.
  for (const auto& name : e) {
    const auto which = findSuiteEstimator(name);
    if (!which) {
      throw std::invalid_argument("unknown suite estimator '" + name +
                                  "'; choose one of: " + suiteEstimatorList());
    }
    if (which->model == SuiteModel::kCalibrated && !options.calibrate) {
      throw std::invalid_argument("the '" + name + "' estimator needs SuiteOptions::calibrate");
    }
    if (which->kind.empty() || which->model != SuiteModel::kNominal) continue;
    auto settings = options.settings;
    settings.name = std::string(which->kind);
    const auto& kind = estimator::estimatorKind(settings.name);
    if (const auto p = kind.problem(settings, model, 1.0))
      throw std::invalid_argument(name + ": " + p->key + " " + p->message);
  }
  // The judged one: the Kalman filter if run, else the first live one.
  if (result.judged.empty()) {
    if (listed(estimator::kKalmanFilter)) {
      result.judged = std::string(estimator::kKalmanFilter);
    } else {
      for (const auto& name : e) {
        const auto which = findSuiteEstimator(name);
        if (!which->kind.empty() && estimator::estimatorKind(which->kind).live) {
          result.judged = name;
          break;
        }
      }
    }
  }
  // The smoother judged against the live estimate: on the same model.
  const auto judged_kind = findSuiteEstimator(result.judged);
  std::string smoother(estimator::kSmoother);
  for (const auto& v : suiteEstimators()) {
    if (judged_kind && v.kind == estimator::kSmoother && v.model == judged_kind->model &&
        listed(v.name))
      smoother = std::string(v.name);
  }
  for (const auto& sc : options.scenarios) (void)profiles::loadProfile(sc.profile);
  // One calibration per payload (spread and seed), whatever the scenario and period.
  std::map<std::pair<double, std::uint64_t>, SuiteCalibrated> calibrations;

  // "limit": for each row, the structure with the least mean RMSE on seeds the table does not
  // judge, flown like the row's own flights.
  std::map<std::tuple<std::string, double, double>, std::size_t> limit_choice;
  if (listed("limit")) {
    for (const auto& scenario : options.scenarios) {
      for (double spread : options.spreads) {
        for (double period : options.periods_s) {
          auto tuning = options;
          tuning.scenarios = {scenario};
          tuning.spreads = {spread};
          tuning.periods_s = {period};
          tuning.seeds.clear();
          for (int i = 0; i < kLimitSeeds; ++i) tuning.seeds.push_back(kLimitFirstSeed + i);
          LimitChoice choice{scenario.name, spread, period, 0,
                             std::vector<double>(limitStructures().size(), 0.0)};
          forEachFlight(
              tuning, model, [](const std::string&) {},
              [&](const SuiteFlight& f) {
                for (std::size_t j = 0; j < limitStructures().size(); ++j) {
                  auto settings = options.settings;
                  settings.kalman = limitStructures()[j].kalman;
                  const auto series = runEstimator(
                      "limit", settings, model, estimator::ThermalModel(f.truth),
                      []() -> const SuiteCalibrated& {
                        TVAC_CHECK(false, "the limit runs on the payload's own model");
                      },
                      f);
                  ScenarioScore sc;
                  score(sc, *f.scenario, f.samples, series, options.settle_s);
                  // A structure that loses the estimate (NaN) is never the limit.
                  choice.tuning_rmse_c[j] += std::isfinite(sc.settled.rmse_c)
                                                 ? sc.settled.rmse_c / kLimitSeeds
                                                 : std::numeric_limits<double>::infinity();
                }
              });
          choice.chosen = static_cast<std::size_t>(
              std::min_element(choice.tuning_rmse_c.begin(), choice.tuning_rmse_c.end()) -
              choice.tuning_rmse_c.begin());
          limit_choice[{scenario.name, spread, period}] = choice.chosen;
          result.limit.push_back(std::move(choice));
        }
      }
    }
  }

  // The checks judge each group of runs (one scenario, spread and period over the seeds).
  const Scenario* group_scenario = nullptr;
  double group_spread = 0.0, group_period = 0.0;
  std::vector<std::vector<ScenarioScore>> by_estimator(options.estimators.size());
  auto closeGroup = [&] {
    if (!group_scenario) return;
    std::vector<const ScenarioScore*> judged, smoothed;
    for (std::size_t j = 0; j < options.estimators.size(); ++j) {
      for (const auto& sc : by_estimator[j]) {
        if (sc.estimator == result.judged) judged.push_back(&sc);
        if (sc.estimator == smoother && result.judged != smoother) smoothed.push_back(&sc);
      }
    }
    addChecks(result, *group_scenario, group_spread, group_period, judged, smoothed);
    for (auto& v : by_estimator) v.clear();
  };
  forEachFlight(options, model, progress, [&](const SuiteFlight& flight) {
    const auto& scenario = *flight.scenario;
    if (flight.scenario != group_scenario || flight.spread != group_spread ||
        flight.period_s != group_period) {
      closeGroup();
      group_scenario = flight.scenario;
      group_spread = flight.spread;
      group_period = flight.period_s;
    }
    const auto law = flight.truth.air_law.value_or(estimator::AirLaw{});
    const estimator::ThermalModel truth(flight.truth);
    auto calibrated = [&]() -> const SuiteCalibrated& {
      const auto key = std::make_pair(flight.spread, flight.seed);
      auto it = calibrations.find(key);
      if (it == calibrations.end()) {
        progress("calibrating payload " + spreadText(flight.spread) + " seed " +
                 std::to_string(flight.seed));
        twin::TwinConfig clean;
        clean.seed = flight.seed;
        clean.air_pressure_floor = law.floor;
        clean.air_pressure_exponent = law.exponent;
        it = calibrations.emplace(key, options.calibrate(flight.truth, clean)).first;
      }
      return it->second;
    };
    std::vector<Series> all;
    for (std::size_t j = 0; j < options.estimators.size(); ++j) {
      ScenarioScore sc;
      sc.scenario = scenario.name;
      sc.estimator = options.estimators[j];
      sc.kind = scenario.kind;
      sc.spread = flight.spread;
      sc.period_s = flight.period_s;
      sc.seed = flight.seed;
      sc.floor = law.floor;
      sc.exponent = law.exponent;
      auto settings = options.settings;
      if (sc.estimator == "limit")
        settings.kalman =
            limitStructures()[limit_choice.at({scenario.name, flight.spread, flight.period_s})]
                .kalman;
      const auto series = runEstimator(sc.estimator, settings, model, truth, calibrated, flight);
      score(sc, scenario, flight.samples, series, options.settle_s);
      by_estimator[j].push_back(sc);
      result.scores.push_back(sc);
      all.push_back(series);
    }
    if (!options.series_dir.empty()) {
      writeSeries(options, scenario, flight.spread, flight.seed, flight.period_s, flight.samples,
                  all);
    }
  });
  closeGroup();
  return result;
}

namespace {

/// Each estimator's row means against the limit's: the mean ratio over the rows and the worst
/// row; then which structure the limit took how often.
void printLimit(std::ostream& out, const SuiteResult& result, const SuiteOptions& options) {
  std::map<std::tuple<std::string, std::string, double, double>, std::pair<double, int>> rows;
  for (const auto& sc : result.scores) {
    auto& r = rows[{sc.estimator, sc.scenario, sc.spread, sc.period_s}];
    r.first += sc.settled.rmse_c;
    ++r.second;
  }
  auto rowMean = [&](const std::string& e, const LimitChoice& c) {
    const auto it = rows.find({e, c.scenario, c.spread, c.period_s});
    return it == rows.end() ? kNaN : it->second.first / it->second.second;
  };
  out << "\n\nagainst the limit (row means; the limit chose each row's structure on seeds "
      << kLimitFirstSeed << "-" << kLimitFirstSeed + kLimitSeeds - 1 << "):";
  for (const auto& e : options.estimators) {
    if (e == "limit") continue;
    double sum = 0.0, worst = 0.0;
    int count = 0;
    const LimitChoice* at = nullptr;
    for (const auto& c : result.limit) {
      const double ratio = rowMean(e, c) / rowMean("limit", c);
      if (!std::isfinite(ratio)) continue;
      sum += ratio;
      ++count;
      if (ratio > worst) {
        worst = ratio;
        at = &c;
      }
    }
    if (!count) continue;
    char text[256];
    std::snprintf(text, sizeof text, "\n  %-14s %.2fx on average, %.2fx at worst (%s %s %s s)",
                  e.c_str(), sum / count, worst, at->scenario.c_str(),
                  spreadText(at->spread).c_str(), shortText(at->period_s).c_str());
    out << text;
  }
  std::map<std::size_t, int> taken;
  for (const auto& c : result.limit) ++taken[c.chosen];
  out << "\n  structures taken:";
  for (const auto& [j, n] : taken)
    out << (j == taken.begin()->first ? " " : ", ") << limitStructures()[j].name << " " << n;
}

}  // namespace

void printSuite(std::ostream& out, const SuiteResult& result, const SuiteOptions& options) {
  char line[512];
  out << "RMSE after " << exactText(options.settle_s)
      << " s, e = T4_ref - estimate, K: mean over seed";
  if (!options.seeds.empty()) {
    const auto [lo, hi] = std::minmax_element(options.seeds.begin(), options.seeds.end());
    out << (*hi != *lo ? "s " + std::to_string(*lo) + "-" : " ") << *hi;
  }
  out << " (worst)\n\n";
  std::snprintf(line, sizeof line, "%-16s %-7s %-6s", "scenario", "payload", "frames");
  out << line;
  for (const auto& e : options.estimators) {
    std::snprintf(line, sizeof line, " %15s", (e == "raw" ? "raw T3" : e).c_str());
    out << line;
  }
  out << "  bounds (" << result.judged << ")\n";
  for (const auto& scenario : options.scenarios) {
    for (double spread : options.spreads) {
      for (double period : options.periods_s) {
        std::snprintf(line, sizeof line, "%-16s %-7s %-6s", scenario.name.c_str(),
                      spreadText(spread).c_str(), (shortText(period) + " s").c_str());
        out << line;
        for (const auto& e : options.estimators) {
          double sum = 0.0, worst = 0.0;
          std::size_t count = 0;
          for (const auto& sc : result.scores) {
            if (sc.scenario != scenario.name || sc.spread != spread || sc.period_s != period ||
                sc.estimator != e)
              continue;
            sum += sc.settled.rmse_c;
            worst = std::max(worst, sc.settled.rmse_c);
            if (std::isnan(sc.settled.rmse_c)) worst = sc.settled.rmse_c;
            ++count;
          }
          const std::string cell =
              count ? kText(sum / static_cast<double>(count)) + " (" + kText(worst) + ")" : "-";
          std::snprintf(line, sizeof line, " %15s", cell.c_str());
          out << line;
        }
        std::size_t held = 0, total = 0;
        std::string failed;
        for (const auto& c : result.checks) {
          if (c.scenario != scenario.name || c.spread != spread || c.period_s != period) continue;
          ++total;
          if (c.pass) {
            ++held;
          } else {
            failed += "; " + c.what + ": " + c.worst;
          }
        }
        out << "  " << held << "/" << total << failed << "\n";
      }
    }
  }
  // How honest each estimator's own band is: the range over the table's rows (mean over seeds
  // of the coverage of the reference by estimate +- 1.96 sd after settling).
  std::map<std::string, std::pair<double, double>> band;  // estimator: lowest, highest row mean
  std::map<std::tuple<std::string, std::string, double, double>, std::pair<double, int>> rows;
  for (const auto& sc : result.scores) {
    if (!std::isfinite(sc.band95_coverage)) continue;
    auto& r = rows[{sc.estimator, sc.scenario, sc.spread, sc.period_s}];
    r.first += sc.band95_coverage;
    ++r.second;
  }
  for (const auto& [key, r] : rows) {
    const double m = r.first / r.second;
    auto [it, fresh] = band.try_emplace(std::get<0>(key), m, m);
    it->second.first = std::min(it->second.first, m);
    it->second.second = std::max(it->second.second, m);
  }
  for (const auto& [name, range] : band) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "\n%s: its 95 %% band (+-1.96 sd) covers %.0f-%.0f %% of the reference after "
                  "settling, by row (calibrated: 95 %%)",
                  name.c_str(), 100.0 * range.first, 100.0 * range.second);
    out << text;
  }
  if (!result.limit.empty()) printLimit(out, result, options);
  std::size_t held = 0;
  for (const auto& c : result.checks) held += c.pass;
  out << "\n"
      << held << " of " << result.checks.size() << " bounds hold"
      << (result.passed() ? "" : " (the failing ones are listed after each row)") << "\n";
}

std::string suiteJson(const SuiteResult& result, const SuiteOptions& options) {
  using nlohmann::json;
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json runs = json::array();
  for (const auto& s : result.scores) {
    runs.push_back({{"scenario", s.scenario},
                    {"estimator", s.estimator},
                    {"spread", s.spread},
                    {"seed", s.seed},
                    {"period_s", s.period_s},
                    {"truth_pressure_floor", s.floor},
                    {"truth_pressure_exponent", s.exponent},
                    {"rmse_c", num(s.settled.rmse_c)},
                    {"mean_c", num(s.settled.mean_c)},
                    {"max_c", num(s.settled.max_c)},
                    {"min_c", num(s.settled.min_c)},
                    {"r2", num(s.settled.r2)},
                    {"slope", num(s.settled.slope)},
                    {"samples", s.settled.count},
                    {"conv5_s", num(s.conv5_s)},
                    {"t63_s", num(s.t63_s)},
                    {"t90_s", num(s.t90_s)},
                    {"sd_c", num(s.sd_c)},
                    {"max_abs_settled_c", num(s.max_abs_settled_c)},
                    {"finite", s.finite},
                    {"flagged_after_s", num(s.flagged_after_s)},
                    {"events", s.events},
                    {"band95_coverage", num(s.band95_coverage)}});
  }
  json checks = json::array();
  for (const auto& c : result.checks) {
    checks.push_back({{"scenario", c.scenario},
                      {"spread", c.spread},
                      {"period_s", c.period_s},
                      {"bound", c.what},
                      {"worst", c.worst},
                      {"pass", c.pass}});
  }
  json doc = {{"schema", "tvac-suite/1"},
              {"error_definition", "T4_ref - estimate"},
              {"settle_s", options.settle_s},
              {"judged", result.judged},
              {"estimators", options.estimators},
              {"passed", result.passed()},
              {"runs", runs},
              {"checks", checks}};
  if (!result.limit.empty()) {
    json limit = json::array();
    for (const auto& c : result.limit) {
      json tried = json::object();
      for (std::size_t j = 0; j < c.tuning_rmse_c.size(); ++j)
        tried[limitStructures()[j].name] = num(c.tuning_rmse_c[j]);
      limit.push_back({{"scenario", c.scenario},
                       {"spread", c.spread},
                       {"period_s", c.period_s},
                       {"structure", limitStructures()[c.chosen].name},
                       {"tuning_rmse_c", tried}});
    }
    doc["limit"] = {{"seeds", {kLimitFirstSeed, kLimitFirstSeed + kLimitSeeds - 1}},
                    {"rows", limit}};
  }
  return doc.dump(1) + "\n";
}

}  // namespace tvac::analysis
