#include "estimator/io/model_file.h"

#include <gtest/gtest.h>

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
