#include "estimator/io/model_file.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "common/number_text.h"
#include "common/text_file.h"
#include "common/toml_reader.h"
#include "models_embedded.h"

namespace tvac::estimator {
namespace {

constexpr std::string_view kFormat = "tvac-model/1";

// The ranges of a model's numbers (docs/formats.md): a payload from grams to a tonne.
constexpr Range kCapacity{1e-2, 1e7, "J/K"};
constexpr Range kConductance{0.0, 1e4, "W/K"};
constexpr std::size_t kMaxNodes = 32;
constexpr Range kExponent{0.0, 2.0, ""};
constexpr Range kFloor{0.0, 1.0, ""};
constexpr Range kRmse{0.0, 1e4, "K"};
constexpr Range kOffset{-kMaxSensorOffsetC, kMaxSensorOffsetC, "K"};
constexpr Range kOffsetSd{0.0, kMaxSensorOffsetC, "K"};

FitRecord parseFit(const toml::Table& t, const std::map<std::string, int>& nodes) {
  t.rejectUnknownKeys({"runs", "holdout", "law", "other_law", "parameter", "node"});
  FitRecord fit;
  if (t.has("runs")) fit.runs = t.stringArray("runs");
  if (t.has("holdout")) fit.holdout = t.stringArray("holdout");
  fit.law = t.optionalString("law").value_or("");
  if (const auto other = t.optionalTable("other_law")) {
    other->rejectUnknownKeys({"exponent", "floor"});
    fit.other_law = AirLaw{other->number("exponent", kExponent),
                           other->optionalNumber("floor", kFloor).value_or(0.0)};
  }
  for (const auto& q : t.tableArray("parameter")) {
    q.rejectUnknownKeys({"name", "prior", "value", "sd", "flag", "correlation"});
    fit.parameters.push_back({q.string("name"), q.number("prior"), q.number("value"),
                              q.optionalNumber("sd", Range{0.0, 1e12, ""}).value_or(std::nan("")),
                              q.optionalString("flag").value_or(""),
                              q.has("correlation")
                                  ? q.numberArray("correlation", Range{-1.0, 1.0, ""})
                                  : std::vector<double>{}});
  }
  // A correlation row per parameter, each as long as there are parameters, or none at all.
  const auto& ps = fit.parameters;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (!ps[i].correlation.empty() && ps[i].correlation.size() != ps.size()) {
      t.tableArray("parameter")[i].fail("correlation",
                                        "has " + std::to_string(ps[i].correlation.size()) +
                                            " numbers; it needs one per [[fit.parameter]] (" +
                                            std::to_string(ps.size()) + ")");
    }
  }
  for (const auto& q : t.tableArray("node")) {
    q.rejectUnknownKeys({"name", "fit_rmse_c", "holdout_rmse_c", "prior_holdout_rmse_c"});
    FitRecord::Node node{q.string("name"), q.number("fit_rmse_c", kRmse),
                         q.optionalNumber("holdout_rmse_c", kRmse),
                         q.optionalNumber("prior_holdout_rmse_c", kRmse)};
    if (!nodes.count(node.name)) q.fail("name", "names no [[node]]: '" + node.name + "'");
    fit.nodes.push_back(std::move(node));
  }
  return fit;
}

std::string stringArray(const std::vector<std::string>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + toml::quote(v[i]);
  return out + "]";
}

}  // namespace

ModelFile parseModelFile(std::string_view text, const std::string& file) {
  const auto doc = toml::Document::fromString(text, file);
  const auto root = doc.root();
  root.rejectUnknownKeys({"format", "model", "node", "link", "air_law", "fit"});
  if (auto f = root.optionalString("format"); f && *f != kFormat) {
    root.fail("format",
              "unsupported format '" + *f + "'; this version reads '" + std::string(kFormat) + "'");
  }
  const auto model = root.table("model");
  model.rejectUnknownKeys({"name", "source", "heater_node"});

  const auto nodes = root.tableArray("node");
  if (nodes.empty()) root.fail("node", "needs at least one [[node]] table");
  if (nodes.size() > kMaxNodes)
    root.fail("node", "has " + std::to_string(nodes.size()) + " [[node]] tables; at most " +
                          std::to_string(kMaxNodes));
  ThermalParameters p;
  const auto n = static_cast<Eigen::Index>(nodes.size());
  p.capacity_j_per_k.resize(n);
  p.air_conductance_w_per_k.resize(n);
  p.conductance_w_per_k = Eigen::MatrixXd::Zero(n, n);
  std::map<std::string, int> index;
  for (int i = 0; i < n; ++i) {
    const auto& t = nodes[i];
    t.rejectUnknownKeys({"name", "capacity_j_per_k", "air_conductance_w_per_k", "sensor_offset_c",
                         "sensor_offset_sd_c"});
    const auto name = t.string("name");
    if (!index.emplace(name, i).second) t.fail("name", "node '" + name + "' is defined twice");
    p.node_names.push_back(name);
    p.capacity_j_per_k[i] = t.number("capacity_j_per_k", kCapacity);
    p.air_conductance_w_per_k[i] = t.number("air_conductance_w_per_k");
    if (p.air_conductance_w_per_k[i] < 0.0) {
      t.fail("air_conductance_w_per_k",
             "must be a non-negative magnitude in W/K (the paper prints conductances negative; "
             "drop the sign)");
    }
    if (!kConductance.contains(p.air_conductance_w_per_k[i]))
      t.fail("air_conductance_w_per_k", kConductance.complaint(p.air_conductance_w_per_k[i]));
    // A sensor's offset, as a soak measured it; a node without one has none (0 +- 0 K).
    const auto offset = t.optionalNumber("sensor_offset_c", kOffset);
    const auto offset_sd = t.optionalNumber("sensor_offset_sd_c", kOffsetSd);
    if (offset_sd && !offset) t.fail("sensor_offset_sd_c", "needs its sensor_offset_c");
    if (offset && p.sensor_offset_c.size() == 0) {
      p.sensor_offset_c = Eigen::VectorXd::Zero(n);
      p.sensor_offset_sd_c = Eigen::VectorXd::Zero(n);
    }
    if (offset) {
      p.sensor_offset_c[i] = *offset;
      p.sensor_offset_sd_c[i] = offset_sd.value_or(0.0);
    }
  }
  auto nodeIndex = [&](const toml::Table& t, std::string_view key, const std::string& name) {
    auto it = index.find(name);
    if (it == index.end()) t.fail(key, "names no [[node]]: '" + name + "'");
    return it->second;
  };
  for (const auto& t : root.tableArray("link")) {
    t.rejectUnknownKeys({"between", "conductance_w_per_k"});
    const auto ends = t.stringArray("between");
    if (ends.size() != 2) t.fail("between", "must name exactly two nodes");
    const int i = nodeIndex(t, "between", ends[0]);
    const int j = nodeIndex(t, "between", ends[1]);
    if (i == j) t.fail("between", "a link joins two different nodes");
    const double g = t.number("conductance_w_per_k");
    if (g < 0.0) {
      t.fail("conductance_w_per_k",
             "must be a non-negative magnitude in W/K (the paper prints conductances negative; "
             "drop the sign)");
    }
    if (!kConductance.contains(g)) t.fail("conductance_w_per_k", kConductance.complaint(g));
    if (p.conductance_w_per_k(i, j) != 0.0) {
      t.fail("between", "the link " + ends[0] + " - " + ends[1] + " is given twice");
    }
    p.conductance_w_per_k(i, j) = p.conductance_w_per_k(j, i) = g;
  }
  p.heater_node = nodeIndex(model, "heater_node", model.string("heater_node"));
  if (const auto law = root.optionalTable("air_law")) {
    law->rejectUnknownKeys({"exponent", "floor"});
    p.air_law = AirLaw{law->number("exponent", kExponent),
                       law->optionalNumber("floor", kFloor).value_or(0.0)};
  }
  std::optional<FitRecord> fit;
  if (const auto t = root.optionalTable("fit")) fit = parseFit(*t, index);
  try {
    return ModelFile{model.optionalString("name").value_or(""),
                     model.optionalString("source").value_or(""), ThermalModel(std::move(p)),
                     std::move(fit)};
  } catch (const std::invalid_argument& e) {
    throw InputError(file, 0, "", e.what());
  }
}

ModelFile loadModelFile(const std::string& spec) {
  return parseModelFile(readSpec(spec, {embedded::models::find, embedded::models::names, "model"}),
                        spec);
}

ModelFile defaultModelFile() { return loadModelFile("builtin:table3"); }

std::string formatModelFile(const ModelFile& file) {
  const auto& p = file.model.parameters();
  std::ostringstream out;
  out << "# Payload thermal model written by tvac-bench. Units are in the key names;\n"
         "# conductances are positive, symmetric magnitudes.\n"
      << "format = " << toml::quote(kFormat) << "\n\n[model]\n"
      << "name = " << toml::quote(file.name) << "\n"
      << "source = " << toml::quote(file.source) << "\n"
      << "heater_node = " << toml::quote(p.node_names[p.heater_node]) << "\n";
  const auto n = file.model.size();
  for (int i = 0; i < n; ++i) {
    out << "\n[[node]]\nname = " << toml::quote(p.node_names[i]) << "\n"
        << "capacity_j_per_k = " << exactText(p.capacity_j_per_k[i]) << "\n"
        << "air_conductance_w_per_k = " << exactText(p.air_conductance_w_per_k[i]) << "\n";
    if (p.sensor_offset_c.size() == n) {
      out << "sensor_offset_c = " << exactText(p.sensor_offset_c[i]) << "\n"
          << "sensor_offset_sd_c = " << exactText(p.sensor_offset_sd_c[i]) << "\n";
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (p.conductance_w_per_k(i, j) == 0.0) continue;
      out << "\n[[link]]\nbetween = [" << toml::quote(p.node_names[i]) << ", "
          << toml::quote(p.node_names[j]) << "]\n"
          << "conductance_w_per_k = " << exactText(p.conductance_w_per_k(i, j)) << "\n";
    }
  }
  if (const auto& law = p.air_law) {
    out << "\n# The air conductances scale as g4 (floor + (1 - floor) (p / 101.325 "
           "kPa)^exponent).\n"
        << "[air_law]\nexponent = " << exactText(law->exponent) << "\n"
        << "floor = " << exactText(law->floor) << "\n";
  }
  if (const auto& fit = file.fit) {
    out << "\n# What the identification saw (tvac-bench identify; docs/estimator.md, section 7).\n";
    for (const auto& q : fit->parameters)
      if (!q.flag.empty()) out << "# NOTE: " << q.name << " is " << q.flag << "\n";
    out << "[fit]\nruns = " << stringArray(fit->runs) << "\n"
        << "holdout = " << stringArray(fit->holdout) << "\n"
        << "law = " << toml::quote(fit->law) << "\n";
    if (const auto& other = fit->other_law) {
      out << "\n[fit.other_law]                # the form not chosen, as fitted\n"
          << "exponent = " << exactText(other->exponent) << "\n"
          << "floor = " << exactText(other->floor) << "\n";
    }
    for (const auto& q : fit->parameters) {
      out << "\n[[fit.parameter]]\nname = " << toml::quote(q.name) << "\n"
          << "prior = " << exactText(q.prior) << "\nvalue = " << exactText(q.value) << "\n"
          << (std::isfinite(q.sd) ? "sd = " + exactText(q.sd) + "\n" : "");
      if (!q.flag.empty()) out << "flag = " << toml::quote(q.flag) << "\n";
      if (!q.correlation.empty()) {
        out << "correlation = [";
        for (std::size_t j = 0; j < q.correlation.size(); ++j)
          out << (j ? ", " : "") << exactText(q.correlation[j]);
        out << "]\n";
      }
    }
    for (const auto& q : fit->nodes) {
      out << "\n[[fit.node]]\nname = " << toml::quote(q.name) << "\n"
          << "fit_rmse_c = " << exactText(q.fit_rmse_c) << "\n";
      if (q.holdout_rmse_c) out << "holdout_rmse_c = " << exactText(*q.holdout_rmse_c) << "\n";
      if (q.prior_holdout_rmse_c)
        out << "prior_holdout_rmse_c = " << exactText(*q.prior_holdout_rmse_c) << "\n";
    }
  }
  return out.str();
}

void saveModelFile(const ModelFile& file, const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << formatModelFile(file);
  out.flush();
  if (!out) throw InputError(path, 0, "", "cannot write the model file");
}

}  // namespace tvac::estimator
