// The tvac-bench executable as a user meets it: exit codes, messages, --help everywhere.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "common/number_text.h"
#include "common/run_command.h"
#include "estimator/io/model_file.h"
#include "estimator/settings.h"

namespace {

using Result = tvac::testing::CommandResult;

Result run(const std::string& args) {
  return tvac::testing::runCommand(std::string(TVAC_BENCH_EXE) + " " + args);
}

std::string temp(const std::string& name) {
  return (std::filesystem::path(testing::TempDir()) / name).string();
}

TEST(Cli, EveryCommandHasHelp) {
  for (const char* cmd :
       {"offline", "simulate", "replay", "profile", "profile show", "mission", "model",
        "model show", "model save", "ports", "identify", "tune", "calibrate", "suite"}) {
    const auto r = run(std::string(cmd) + " --help");
    EXPECT_EQ(r.code, 0) << cmd << "\n" << r.output;
    EXPECT_NE(r.output.find("usage: tvac-bench"), std::string::npos) << cmd << "\n" << r.output;
  }
  EXPECT_EQ(run("--help").code, 0);
  EXPECT_EQ(run("").code, 2);
}

TEST(Cli, TheEstimatorsOptionsAndTheirDefaultsComeFromTheSettingsTable) {
  using namespace tvac;
  const estimator::KalmanSettings defaults;
  for (const char* cmd : {"replay", "offline", "tune"}) {
    const auto r = run(std::string(cmd) + " --help");
    for (const auto& k : estimator::kalmanSettings()) {
      EXPECT_NE(r.output.find("--" + std::string(k.flag)), std::string::npos)
          << cmd << " " << k.flag;
      const auto default_text = k.isNumber() ? shortText(defaults.*k.field)
                                             : estimator::nodeListText(defaults.*k.nodes, ",");
      EXPECT_NE(r.output.find("(default " + default_text + ")"), std::string::npos)
          << cmd << " " << k.flag;
    }
  }
}

TEST(Cli, UsageErrorsExitWithCode2AndPointToHelp) {
  auto r = run("replay x.csv --gian 0.1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown option '--gian'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--help"), std::string::npos) << r.output;
  r = run("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown command 'frobnicate'"), std::string::npos) << r.output;
  r = run("replay");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("LOG is required"), std::string::npos) << r.output;
  r = run("replay a.csv b.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unexpected argument 'b.csv'"), std::string::npos) << r.output;
  r = run("profile");  // a group without its command: the group's help, as an error
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("show"), std::string::npos) << r.output;
  r = run("replay x.csv --gain 0.1,abc");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("'abc' is not a number"), std::string::npos) << r.output;
}

// --first-seed K flies seeds K..K+N-1: the payloads differ from the default table's, and the
// header names the seeds flown.
TEST(Cli, SuiteFirstSeedFliesOtherPayloads) {
  const std::string base = "suite --estimator oracle --scenario 'Test I' --period 4 --seeds 2";
  const auto judged = run(base);
  const auto other = run(base + " --first-seed 4");
  ASSERT_NE(judged.output.find("mean over seeds 1-2"), std::string::npos) << judged.output;
  ASSERT_NE(other.output.find("mean over seeds 4-5"), std::string::npos) << other.output;
  auto row = [](const std::string& out) {
    const auto at = out.find("\nTest I ");
    return at == std::string::npos ? std::string() : out.substr(at, out.find('\n', at + 1) - at);
  };
  EXPECT_FALSE(row(judged.output).empty()) << judged.output;
  EXPECT_NE(row(judged.output), row(other.output));
  const auto json = run(base + " --first-seed 4 --json");
  EXPECT_NE(json.output.find("\"seed\": 4,"), std::string::npos) << json.output.substr(0, 400);
  EXPECT_EQ(json.output.find("\"seed\": 1,"), std::string::npos);
  EXPECT_EQ(run(base + " --first-seed 0").code, 2);
}

TEST(Cli, BadProfileFileExitsWithCode3NamingFileLineAndField) {
  const auto path = temp("bad-profile.toml");
  std::ofstream(path) << "[profile]\nname = \"x\"\nstart_temperature_c = 20\n"
                         "start_pressure_kpa = 100\n[[segment]]\ntype = \"soak\"\n"
                         "duration_s = \"ten\"\n";
  const auto r = run("profile show " + path);
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find(path + ":7: 'segment[1].duration_s': must be a number"),
            std::string::npos)
      << r.output;
  // and nothing runs: simulate refuses the same file before writing a log
  const auto out = temp("bad-profile-out");
  EXPECT_EQ(run("simulate " + path + " --out " + out).code, 3);
  EXPECT_FALSE(std::filesystem::exists(out + "/bad-profile.csv"));
}

TEST(Cli, OfflineChecksEveryProfileAgainstTheModelBeforeRunningAny) {
  const auto path = temp("bad-node.toml");
  std::ofstream(path) << "[profile]\nname = \"x\"\nstart_temperature_c = 20\n"
                         "start_pressure_kpa = 100\n[[segment]]\ntype = \"soak\"\n"
                         "duration_s = 60\n[[disturbance]]\ntype = \"heat_load\"\n"
                         "node = \"battery\"\nstart_s = 0\nduration_s = 10\npower_w = 1\n";
  const auto out = temp("bad-node-out");
  const auto r = run("offline --profile builtin:test1 --profile " + path + " --out " + out);
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("no model node named 'battery'"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out + "/test1.csv")) << "nothing runs";
}

TEST(Cli, MissingLogExitsWithCode3) {
  const auto r = run("replay /nonexistent/run.csv");
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.output.find("/nonexistent/run.csv"), std::string::npos) << r.output;
}

TEST(Cli, SimulateThenReplayPrintsTheMetrics) {
  const auto dir = temp("cli-sim");
  auto r = run("simulate builtin:test2 --out " + dir + " --seed 3");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run("replay " + dir + "/test2.csv --json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("\"schema\":\"tvac-metrics/1\""), std::string::npos);
  EXPECT_NE(r.output.find("\"name\":\"Test II\""), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir + "/test2-estimate.csv")) << "series by default";
  r = run("replay " + dir + "/test2.csv --estimator paper --gain 0.02,0.05,0.05,0.1 --series " +
          dir + "/s.csv");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("RMSE"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir + "/s.csv"));
}

TEST(Cli, OfflineCampaignPrintsTable5WithTheAverage) {
  const auto r = run("offline --out " + temp("cli-offline"));
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* s : {"Test I", "Test II", "Test III", "AVG", "RMSE", "R²", "slope"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
  }
}

TEST(Cli, ProfileCsvSamplesTheSetPoints) {
  const auto r = run("profile show builtin:test1 --csv --step 30");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("t_s,segment,temperature_c,pressure_kpa\n", 0), 0u);
  EXPECT_NE(r.output.find("\n150.000,1,-10.000,60.000\n"), std::string::npos) << r.output;
}

TEST(Cli, ModelSaveWritesAFileThatShowReads) {
  const auto path = temp("saved-model.toml");
  ASSERT_EQ(run("model save " + path).code, 0);
  const auto r = run("model show " + path);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("5580"), std::string::npos) << r.output;  // the 92-minute mode
}

}  // namespace

namespace {

Result runSim(const std::string& args) {
  return tvac::testing::runCommand(std::string(TVAC_SIM_EXE) + " " + args);
}

TEST(SimCli, PrintsTheRunbookAndRemovesItsLinksOnExit) {
  const auto dir = temp("sim-cli");
  const auto r = runSim("--dir " + dir + " --duration 0.2 --speed 10");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* device : {"chamber", "gauge", "reference", "payload"}) {
    EXPECT_NE(r.output.find(dir + "/" + device), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/" + device)) << device;
  }
  EXPECT_NE(r.output.find("mbpoll"), std::string::npos) << "the runbook shows how to look";
}

TEST(SimCli, BadOptionsAndFaultsExitWithCode2) {
  EXPECT_EQ(runSim("--help").code, 0);
  auto r = runSim("--fault gauge:dorp=0.1 --duration 0.1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown fault 'dorp'"), std::string::npos) << r.output;
  r = runSim("--chamber vötsch --duration 0.1");
  EXPECT_EQ(r.code, 2);
  r = runSim("--fault printer:drop=0.1 --duration 0.1");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("unknown device 'printer'"), std::string::npos) << r.output;
}

TEST(SimCli, AFaultFileWithATypoNamesFileLineAndField) {
  const auto path = temp("faults.toml");
  std::ofstream(path) << "[gauge]\ndrop = 0.1\n[chamber]\ndelay_msec = 20\n";
  const auto r = runSim("--faults " + path + " --duration 0.1");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find(path + ":4: 'chamber.delay_msec'"), std::string::npos) << r.output;
}

}  // namespace

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// identify as a user meets it: a fit on a run with heat the model does not know (Test III's
// 0.5 W on the twin) of a payload that is exactly the prior (no mismatch) predicts the held-out
// Test II worse on every node; identify says so, writes nothing and exits 1, and writes the model
// with --accept-worse. The model file carries its air law and fit, so replay with --model alone
// is the calibrated filter: bit for bit the same as the law given by hand to a model without it,
// and --kf-pressure-exponent beside such a model is refused.
TEST(Cli, IdentifyRefusesAFitWorseThanItsPriorAndItsModelCarriesTheLaw) {
  const auto dir = temp("cli-identify");
  std::filesystem::remove_all(dir);
  for (const char* p : {"test2", "test3"}) {
    const auto r =
        run(std::string("simulate builtin:") + p + " --out " + dir + " --mismatch 0 --seed 2");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  const auto model = dir + "/fitted.toml";
  const auto fit =
      "identify " + dir + "/test3.csv --holdout " + dir + "/test2.csv --law power --out " + model;
  auto r = run(fit);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("WORSE THAN THE PRIOR"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("model not written to " + model), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(model));
  r = run(fit + " --accept-worse");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto text = slurp(model);
  EXPECT_NE(text.find("[air_law]"), std::string::npos) << text;
  EXPECT_NE(text.find("prior_holdout_rmse_c"), std::string::npos) << text;

  // The same numbers without [air_law] and [fit], the exponent given by hand.
  const auto law_at = text.find("\n# The air conductances scale");
  ASSERT_NE(law_at, std::string::npos);
  const auto bare = dir + "/bare.toml";
  std::ofstream(bare) << text.substr(0, law_at + 1);
  const auto exponent_at = text.find("exponent = ", law_at);
  const auto exponent =
      text.substr(exponent_at + 11, text.find('\n', exponent_at) - exponent_at - 11);
  const auto replay = "replay " + dir + "/test2.csv --estimator kalman --json --model ";
  const auto with_law = run(replay + model);
  const auto by_hand = run(replay + bare + " --kf-pressure-exponent " + exponent);
  ASSERT_EQ(with_law.code, 0) << with_law.output;
  ASSERT_EQ(by_hand.code, 0) << by_hand.output;
  EXPECT_EQ(with_law.output, by_hand.output);
  r = run(replay + model + " --kf-pressure-exponent 0.3");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("carries its own air law"), std::string::npos) << r.output;
}

}  // namespace

namespace {

// calibrate as a user meets it: on a payload 20 % off Table 3 it identifies, tunes on the suite
// (a few evaluations here), and writes the model, the [estimator] table a campaign loads, and
// the report: JSON with every parameter, node and scenario; a PDF whose text says ACCEPTED and
// names every node; HTML. On the payload with unknown heat in its fitted run (no mismatch, so
// the prior is the truth), the held-out run is predicted worse: REFUSED, exit 1, the report
// written and saying why, no model.
TEST(Cli, CalibrateWritesTheModelTheSettingsAndTheReportOrRefuses) {
  const auto dir = temp("cli-calibrate");
  std::filesystem::remove_all(dir);
  for (const char* p : {"test1", "test2", "test3"}) {
    auto r = run(std::string("simulate builtin:") + p + " --out " + dir + "/off --seed 4");
    ASSERT_EQ(r.code, 0) << r.output;
    r = run(std::string("simulate builtin:") + p + " --out " + dir +
            "/exact --seed 2 --mismatch 0");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  const auto quick = " --seeds 1 --period 4 --max-evaluations 6 --reference-lag 8";
  const auto out = dir + "/cal";
  auto r = run("calibrate " + dir + "/off/test1.csv --holdout " + dir + "/off/test2.csv --out " +
               out + quick);
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f :
       {"model.toml", "estimator.toml", "calibration.json", "calibration.html", "calibration.pdf"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f << "\n" << r.output;
  const auto json = slurp(out + "/calibration.json");
  EXPECT_NE(json.find("\"schema\": \"tvac-calibration/1\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"accepted\": true"), std::string::npos);
  EXPECT_NE(json.find("\"g4 surface (W/K)\""), std::string::npos);
  EXPECT_NE(json.find("\"scenario\": \"Heater open\""), std::string::npos);
  EXPECT_NE(json.find("\"scenario\": \"recorded runs\""), std::string::npos);
  const auto text =
      tvac::testing::runCommand("pdftotext -layout '" + out + "/calibration.pdf' -").output;
  for (const char* s : {"ACCEPTED", "Parameters", "Residuals, ", "heater", "mainboard",
                        "enclosed_air", "surface", "tuned on the scenario suite"})
    EXPECT_NE(text.find(s), std::string::npos) << s << "\n" << text;
  // The settings load as a campaign's [estimator]: replay takes the model they name.
  const auto settings = slurp(out + "/estimator.toml");
  EXPECT_NE(settings.find("model = '" + std::filesystem::absolute(out + "/model.toml").string()),
            std::string::npos)
      << settings;
  EXPECT_EQ(settings.find("pressure_exponent"), std::string::npos) << settings;

  // A fit that predicts a held-out run worse than the prior is refused, and the flow goes on
  // with the prior (issue #24): its model and the settings tuned on it are written, never worse
  // than no calibration, and the output, the report and its JSON say so.
  const auto refused = dir + "/refused";
  r = run("calibrate " + dir + "/exact/test3.csv --holdout " + dir + "/exact/test2.csv --out " +
          refused + quick);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("PRIOR KEPT"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("identification refused"), std::string::npos) << r.output;
  ASSERT_TRUE(std::filesystem::exists(refused + "/model.toml")) << r.output;
  ASSERT_TRUE(std::filesystem::exists(refused + "/estimator.toml"));
  const auto why = slurp(refused + "/calibration.json");
  EXPECT_NE(why.find("\"accepted\": false"), std::string::npos) << why;
  EXPECT_NE(why.find("\"prior_kept\": true"), std::string::npos) << why;
  EXPECT_NE(why.find("predicted worse than by the prior"), std::string::npos) << why;
  // The model written is the prior's numbers (Table 3), saying where it came from.
  const auto kept = tvac::estimator::loadModelFile(refused + "/model.toml");
  EXPECT_NE(kept.source.find("identification on"), std::string::npos) << kept.source;
  EXPECT_EQ(kept.model.parameters().capacity_j_per_k,
            tvac::estimator::defaultModelFile().model.parameters().capacity_j_per_k);
  EXPECT_EQ(kept.model.parameters().conductance_w_per_k,
            tvac::estimator::defaultModelFile().model.parameters().conductance_w_per_k);
  const auto pdf =
      tvac::testing::runCommand("pdftotext -layout '" + refused + "/calibration.pdf' -").output;
  EXPECT_NE(pdf.find("PRIOR KEPT"), std::string::npos) << pdf;
}

}  // namespace
