#include "apps/tvac-bench/shared.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "analysis/identify_data.h"
#include "analysis/replay.h"
#include "common/number_text.h"
#include "estimator/estimator.h"
#include "estimator/registry.h"

namespace tvac::apps {

std::string helpText(const estimator::KalmanSetting& s) {
  const estimator::KalmanSettings defaults;
  if (!s.isNumber()) {
    return std::string(s.help) + ": node indices as N,N,.. or 'none' (default " +
           estimator::nodeListText(defaults.*s.nodes, ",") + ")";
  }
  return std::string(s.help) + (s.range.unit.empty() ? "" : ", " + std::string(s.range.unit)) +
         " (default " + shortText(defaults.*s.field) + ")";
}

void declareEstimatorOptions(Options& o) {
  o.option("model", "FILE", "thermal model file (default: builtin:table3, the paper's Table 3)");
  std::string help;
  for (const auto& k : estimator::estimatorKinds()) {
    help += (help.empty() ? "" : "; ") + std::string(k.name) + ": " + std::string(k.help) +
            (k.live ? "" : " (replay and offline only)");
  }
  o.option("estimator", "NAME", help + " (default " + estimator::EstimatorSettings{}.name + ")");
  declareEstimatorTuning(o);
}

void declareEstimatorTuning(Options& o) {
  o.option("gain", "G",
           "observer gain, W/(K s): one value, or one per node as G0,G1,.. (default 0.05)");
  o.option("init", "POLICY", "observer start: measured (default) or zero (as the paper)");
  o.option("settle", "S", "'after settling' metrics skip the first S seconds (default 300)");
  for (const auto& k : estimator::kalmanSettings()) o.option(std::string(k.flag), "X", helpText(k));
  o.flag("no-soak-offsets",
         "leave the sensors' offsets as they are (default: each test's opening soak measures them "
         "against the reference and they are taken off from its end on; docs/estimator.md 8.11)");
}

void declareTwinOptions(Options& o) {
  o.option("seed", "N", "random seed of noise and model mismatch (default 1)");
  o.option("mismatch", "M",
           "truth differs from the model by up to +-M per parameter (default 0.2)");
  o.option("period", "S", "sample period, s (default 4, the paper's 0.25 Hz)");
  o.option("noise", "K", "payload sensor noise, standard deviation in K (default 0.1)");
  o.option("pressure-exponent", "N", "air conductance scales as (p/101.325 kPa)^N (default 0.317)");
  o.option("pressure-floor", "F",
           "a floor of the air conductance that does not thin out: g0 (F + (1-F) (p/p0)^N) "
           "(default 0)");
  o.option("dropouts", "F", "payload frames lost at random, a fraction (default 0)");
  o.option("gap", "FROM,S", "every payload frame lost for S seconds from FROM");
  o.option("stuck", "NODE,FROM", "node NODE's sensor repeats its reading from FROM s on");
  o.option("heater-open", "FROM", "the heater delivers nothing from FROM s on, still reporting");
}

estimator::ModelFile modelFrom(const Options& o) {
  return estimator::loadModelFile(o.value("model", "builtin:table3"));
}

Eigen::VectorXd gainFrom(const Options& o) {
  Eigen::VectorXd g;
  try {
    g = analysis::parseGain(o.value("gain", "0.05"));
  } catch (const std::invalid_argument& e) {
    o.fail(std::string("--") + e.what());
  }
  for (const double v : g) {
    if (!estimator::kGainRange.contains(v)) o.fail("--gain " + estimator::kGainRange.complaint(v));
  }
  return g;
}

namespace {

/// A node list option: "0,1" or "none"; each a whole number within the row's range (whether the
/// model has the node is the settings check's, which knows the model).
std::vector<int> nodesFrom(const Options& o, const estimator::KalmanSetting& k) {
  const std::string flag(k.flag);
  const auto text = o.value(flag, "");
  std::vector<int> nodes;
  if (text == "none") return nodes;
  std::size_t at = 0;
  while (at <= text.size()) {
    const auto comma = std::min(text.find(',', at), text.size());
    const auto part = text.substr(at, comma - at);
    int v = 0;
    const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size() ||
        !k.range.contains(v)) {
      o.fail("--" + flag + " takes node indices as N,N,.. (each 0.." + shortText(k.range.max) +
             ") or 'none', got '" + text + "'");
    }
    nodes.push_back(v);
    at = comma + 1;
  }
  return nodes;
}

}  // namespace

void checkGainFits(const Options& o, const Eigen::VectorXd& gain, const estimator::ModelFile& m) {
  if (gain.size() != 1 && gain.size() != m.model.size()) {
    o.fail("--gain has " + std::to_string(gain.size()) + " values; give one, or one per node (" +
           std::to_string(m.model.size()) + " for " + m.name + ")");
  }
}

void declareSuiteTune(Options& o, const std::string& prefix) {
  const analysis::SuiteTuneOptions d;
  o.option("seeds", "N",
           prefix + "payloads per scenario (default " + std::to_string(d.seeds.size()) + ")");
  o.option("period", "S",
           prefix + "frame period of the flights, s (default " + shortText(d.period_s) + ")");
}

analysis::SuiteTuneOptions suiteTuneFrom(const Options& o, double settle_s) {
  analysis::SuiteTuneOptions t;
  t.settle_s = settle_s;
  t.max_evaluations =
      static_cast<int>(o.number("max-evaluations", t.max_evaluations, Range{1, 1e5, ""}));
  t.period_s = o.number("period", t.period_s, Range{0.1, 60.0, "s"});
  const long seeds = o.integer("seeds", static_cast<long>(t.seeds.size()), 1);
  if (seeds > 20) o.fail("--seeds: at most 20");
  t.seeds.clear();
  for (long i = 1; i <= seeds; ++i) t.seeds.push_back(static_cast<std::uint64_t>(i));
  return t;
}

void checkAirLawFlag(const Options& o, const estimator::ModelFile& m) {
  const auto& law = m.model.parameters().air_law;
  if (law && o.given("kf-pressure-exponent")) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "exponent %.4g, floor %.4g", law->exponent, law->floor);
    o.fail("--kf-pressure-exponent: the model " + m.name + " carries its own air law (" + buf +
           "), which the filter uses; the flag is for models without one");
  }
}

analysis::ReplayOptions replayFrom(const Options& o) {
  analysis::ReplayOptions r;
  r.estimator.name = o.value("estimator", estimator::EstimatorSettings{}.name);
  if (!estimator::findEstimator(r.estimator.name)) {
    o.fail("--estimator '" + r.estimator.name +
           "' is not one of: " + estimator::estimatorList(false));
  }
  tuningFrom(o, r);
  return r;
}

void tuningFrom(const Options& o, analysis::ReplayOptions& r) {
  if (o.given("gain")) r.estimator.gain_w_per_k_s = gainFrom(o);
  const auto init = o.value("init", "measured");
  if (init == "measured") {
    r.estimator.initial = estimator::InitialState::kFirstMeasurement;
  } else if (init == "zero") {
    r.estimator.initial = estimator::InitialState::kZero;
  } else {
    o.fail("--init takes 'measured' or 'zero', got '" + init + "'");
  }
  r.settle_s = o.number("settle", 300.0, Range{0.0, 86400.0, "s"});
  if (o.flag("no-soak-offsets")) r.estimator.soak_offsets = false;
  for (const auto& k : estimator::kalmanSettings()) {
    if (k.isNumber()) {
      auto& field = r.estimator.kalman.*k.field;
      field = o.number(std::string(k.flag), field, k.range);
    } else if (o.given(std::string(k.flag))) {
      r.estimator.kalman.*k.nodes = nodesFrom(o, k);
    }
  }
}

twin::TwinConfig twinFrom(const Options& o) {
  twin::TwinConfig c;
  const long seed = o.integer("seed", 1);
  if (seed < 0) o.fail("--seed must not be negative");
  c.seed = static_cast<std::uint64_t>(seed);
  c.mismatch = o.number("mismatch", c.mismatch, Range{0.0, 1.0, "", false, true});
  c.sample_period_s = o.number("period", c.sample_period_s, Range{0.01, 3600.0, "s"});
  c.sensor_noise_c = o.number("noise", c.sensor_noise_c, Range{0.0, 10.0, "K"});
  c.air_pressure_exponent =
      o.number("pressure-exponent", c.air_pressure_exponent, Range{0.0, 2.0, ""});
  c.air_pressure_floor = o.number("pressure-floor", 0.0, Range{0.0, 1.0, ""});
  c.faults.dropout_fraction = o.number("dropouts", 0.0, Range{0.0, 1.0, "", false, true});
  // "A,B": two numbers, each within its range.
  auto pair = [&](const std::string& name, const Range& first, const Range& second) {
    const auto text = o.value(name, "");
    const auto comma = text.find(',');
    double a = 0.0, b = 0.0;
    auto parse = [&](const std::string& part, double& v, const Range& range) {
      const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
      if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size() ||
          !range.contains(v))
        o.fail("--" + name + " '" + text + "': '" + part + "' " +
               (r.ec == std::errc() && !part.empty() ? range.complaint(v) : "is not a number"));
    };
    if (comma == std::string::npos)
      o.fail("--" + name + " takes two numbers as A,B, got '" + text + "'");
    parse(text.substr(0, comma), a, first);
    parse(text.substr(comma + 1), b, second);
    return std::pair{a, b};
  };
  if (o.given("gap")) {
    const auto [from, length] = pair("gap", {0.0, 1e7, "s"}, {0.0, 1e7, "s"});
    c.faults.gap_from_s = from;
    c.faults.gap_s = length;
  }
  if (o.given("stuck")) {
    const auto [node, from] = pair("stuck", {0.0, 63.0, ""}, {0.0, 1e7, "s"});
    if (node != std::floor(node)) o.fail("--stuck: the node is a number from 0");
    c.faults.stuck_node = static_cast<int>(node);
    c.faults.stuck_from_s = from;
  }
  if (o.given("heater-open"))
    c.faults.heater_open_from_s = o.number("heater-open", 0.0, Range{0.0, 1e7, "s"});
  return c;
}

std::vector<estimator::IdentificationRun> runsFrom(const Options& o, std::vector<std::string> first,
                                                   const std::string& option, int nodes) {
  for (const auto& v : o.values(option)) first.push_back(v);
  std::vector<estimator::IdentificationRun> out;
  try {
    for (const auto& spec : first) {
      auto more = analysis::identificationRuns(spec, nodes);
      out.insert(out.end(), more.begin(), more.end());
    }
  } catch (const analysis::RunSpecError& e) {
    o.fail(e.what());
  }
  return out;
}

void describeEstimator(std::ostream& out, const estimator::ModelFile& model,
                       const analysis::ReplayOptions& r) {
  const bool zero = r.estimator.initial == estimator::InitialState::kZero;
  out << "estimator: " << r.estimator.name
      << ", G = " << analysis::formatGain(r.estimator.gain_w_per_k_s) << " W/(K s), started from "
      << (zero ? "zero" : "the first measurement") << "; model " << model.name << "\n";
}

}  // namespace tvac::apps
