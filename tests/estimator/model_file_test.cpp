#include "estimator/io/model_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/input_error.h"

namespace tvac::estimator {
namespace {

std::string tableText() {
  return R"(format = "tvac-model/1"
[model]
name = "two"
heater_node = "a"
[[node]]
name = "a"
capacity_j_per_k = 2.0
air_conductance_w_per_k = 0.1
[[node]]
name = "b"
capacity_j_per_k = 5.0
air_conductance_w_per_k = 0.2
[[link]]
between = ["a", "b"]
conductance_w_per_k = 0.3
)";
}

void expectError(const std::string& text, int line, const std::string& field,
                 const std::string& fragment) {
  try {
    parseModelFile(text, "m.toml");
    FAIL() << "accepted: " << fragment;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "m.toml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(ModelFile, DefaultModelIsTable3) {
  const auto f = defaultModelFile();
  const auto table3 = ThermalModel::paperTable3();
  EXPECT_EQ(f.name, "paper-table3");
  EXPECT_TRUE(f.model.continuous().a.isApprox(table3.continuous().a, 1e-15));
  EXPECT_EQ(f.model.parameters().node_names, table3.parameters().node_names);
}

TEST(ModelFile, SavedModelLoadsBackToTheSameNumbers) {
  const auto f = defaultModelFile();
  const auto path = (std::filesystem::path(testing::TempDir()) / "saved.toml").string();
  saveModelFile(f, path);
  const auto back = loadModelFile(path);
  EXPECT_EQ(back.model.parameters().capacity_j_per_k, f.model.parameters().capacity_j_per_k);
  EXPECT_EQ(back.model.parameters().conductance_w_per_k, f.model.parameters().conductance_w_per_k);
  EXPECT_EQ(back.model.parameters().air_conductance_w_per_k,
            f.model.parameters().air_conductance_w_per_k);
  EXPECT_EQ(back.model.parameters().heater_node, 0);
  EXPECT_EQ(back.source, f.source);
}

// An identified model keeps everything the estimator needs and what the fit saw: the air law
// (the radiative floor too) and the [fit] record, exactly, through a write and a read; an sd the
// fit could not tell stays unknown.
TEST(ModelFile, AnIdentifiedModelKeepsItsAirLawAndItsFit) {
  auto p = defaultModelFile().model.parameters();
  p.air_law = AirLaw{0.4731234567891234, 0.2718281828459045};
  FitRecord fit;
  fit.runs = {"test1.csv", "rec.db:3"};
  fit.holdout = {"test2.csv"};
  fit.law = "radiative floor (BIC -1 against 2)";
  fit.other_law = AirLaw{0.3170000000000001, 0.0};
  fit.parameters = {
      {"c heater (J/K)", 1.28, 1.3456789, 0.0123, "", {1.0, -0.4123456789012345, 0.0}},
      {"g4 heater (W/K)",
       2.63e-4,
       2.1e-4,
       3.3e-4,
       "sd larger than its value",
       {-0.4123456789012345, 1.0, 0.0}},
      {"f (radiative floor)", 0.2, 0.27, std::nan(""), "sd unknown"}};
  fit.nodes = {{"heater", 0.101, 0.2, 0.3}, {"surface", 0.05, std::nullopt, std::nullopt}};
  const ModelFile f{"identified", "unit test", ThermalModel(p), fit};
  const auto text = formatModelFile(f);
  EXPECT_NE(text.find("# NOTE: g4 heater (W/K) is sd larger than its value"), std::string::npos)
      << text;
  const auto back = parseModelFile(text, "m.toml");
  ASSERT_TRUE(back.model.parameters().air_law.has_value());
  EXPECT_EQ(*back.model.parameters().air_law, *p.air_law);
  ASSERT_TRUE(back.fit.has_value());
  const auto& b = *back.fit;
  EXPECT_EQ(b.runs, fit.runs);
  EXPECT_EQ(b.holdout, fit.holdout);
  EXPECT_EQ(b.law, fit.law);
  ASSERT_TRUE(b.other_law.has_value());
  EXPECT_EQ(*b.other_law, *fit.other_law);
  ASSERT_EQ(b.parameters.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(b.parameters[i].name, fit.parameters[i].name);
    EXPECT_EQ(b.parameters[i].prior, fit.parameters[i].prior);
    EXPECT_EQ(b.parameters[i].value, fit.parameters[i].value);
    EXPECT_EQ(b.parameters[i].flag, fit.parameters[i].flag);
    EXPECT_EQ(b.parameters[i].correlation, fit.parameters[i].correlation);
  }
  // A correlation row must have one number per parameter, each within [-1, 1].
  {
    auto bad = text;
    const std::string row = "correlation = [1.0, ";
    const auto at = bad.find(row);
    ASSERT_NE(at, std::string::npos) << text;
    bad.replace(at, row.size(), "correlation = [");
    try {
      parseModelFile(bad, "m.toml");
      ADD_FAILURE() << "a short correlation row was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "fit.parameter[1].correlation") << e.what();
      EXPECT_NE(std::string(e.what()).find("one per [[fit.parameter]] (3)"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(b.parameters[1].sd, 3.3e-4);
  EXPECT_TRUE(std::isnan(b.parameters[2].sd));
  ASSERT_EQ(b.nodes.size(), 2u);
  EXPECT_EQ(b.nodes[0].holdout_rmse_c, 0.2);
  EXPECT_EQ(b.nodes[0].prior_holdout_rmse_c, 0.3);
  EXPECT_FALSE(b.nodes[1].holdout_rmse_c.has_value());
  // A model without a law stays without one (the estimator's setting decides then).
  EXPECT_FALSE(parseModelFile(tableText(), "m.toml").model.parameters().air_law.has_value());
  // The law's numbers are checked like every other.
  expectError(tableText() + "[air_law]\nexponent = 2.5\n", 17, "air_law.exponent", "2.5");
  expectError(tableText() + "[air_law]\nexponent = 0.3\nfloor = -0.1\n", 18, "air_law.floor",
              "-0.1");
  expectError(tableText() + "[fit]\n[[fit.node]]\nname = \"c\"\nfit_rmse_c = 0.1\n", 18,
              "fit.node[1].name", "'c'");
}

TEST(ModelFile, ParsesATwoNodeModel) {
  const auto f = parseModelFile(tableText(), "m.toml");
  EXPECT_EQ(f.model.size(), 2);
  EXPECT_DOUBLE_EQ(f.model.parameters().conductance_w_per_k(1, 0), 0.3);
}

TEST(ModelFile, ErrorsNameFileLineAndField) {
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const auto t = tableText();
  expectError(replace(t, "capacity_j_per_k = 5.0", "capacity_j_per_k = \"five\""), 11,
              "node[2].capacity_j_per_k", "must be a number");
  expectError(replace(t, "capacity_j_per_k = 5.0", "capacity_j_per_kk = 5.0"), 11,
              "node[2].capacity_j_per_kk", "did you mean 'capacity_j_per_k'");
  expectError(replace(t, "conductance_w_per_k = 0.3", "conductance_w_per_k = -0.3"), 15,
              "link[1].conductance_w_per_k", "drop the sign");
  expectError(replace(t, "[\"a\", \"b\"]", "[\"a\", \"c\"]"), 14, "link[1].between",
              "names no [[node]]: 'c'");
  expectError(replace(t, "heater_node = \"a\"", "heater_node = \"x\""), 4, "model.heater_node",
              "names no [[node]]");
  expectError(replace(t, "[[link]]", "[[link]"), 13, "", "not valid TOML");
}

TEST(ModelFile, MissingFileSaysSo) {
  try {
    loadModelFile("/nonexistent/model.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/model.toml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  EXPECT_THROW(loadModelFile("builtin:nope"), InputError);
}

}  // namespace
}  // namespace tvac::estimator
