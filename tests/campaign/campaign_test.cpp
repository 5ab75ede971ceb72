#include "campaign/campaign.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/input_error.h"
#include "estimator/io/model_file.h"
#include "estimator/settings.h"
#include "payload_formats/format.h"

namespace tvac::campaign {
namespace {

const std::string kInstruments = R"(
[instruments.chamber]
driver = "watlow-f4t"
connection = "/tmp/tvac-sim/chamber"
[instruments.gauge]
driver = "pfeiffer-tpg"
connection = "/tmp/tvac-sim/gauge"
[instruments.reference]
driver = "fluke-1529"
connection = "/tmp/tvac-sim/reference"
[instruments.payload]
driver = "tvac-payload"
connection = "/tmp/tvac-sim/payload"
)";  // lines 3-14 of each campaign below

std::string campaign(const std::string& extra, const std::string& instruments = kInstruments) {
  return "[campaign]\nname = \"c\"" + instruments + "[[test]]\nprofile = \"builtin:test1\"\n" +
         extra;
}

void expectError(const std::string& text, int line, const std::string& field,
                 const std::string& fragment) {
  try {
    parseCampaign(text, "c.toml");
    FAIL() << "accepted: " << fragment;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "c.toml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Campaign, TheShippedExampleLoads) {
  const auto c = loadCampaign(std::string(TVAC_SOURCE_DIR) + "/campaigns/simulated.toml");
  EXPECT_EQ(c.tests.size(), 3u);
  EXPECT_EQ(c.tests[2].profile.name, "Test III");
  EXPECT_EQ(c.instruments.at("chamber").driver, "watlow-f4t");
  // The Kalman filter as primary, the paper's observer beside it, a limit on each.
  EXPECT_EQ(c.estimator.name, "kalman");
  ASSERT_EQ(c.companions.size(), 1u);
  EXPECT_EQ(c.companions[0].label, "physical");
  EXPECT_EQ(c.companions[0].settings.name, "physical");
  EXPECT_EQ(c.limits.size(), 5u);
  EXPECT_EQ(c.limits[2].estimator, "physical");
  EXPECT_EQ(c.limits[0].estimator, "");
  EXPECT_EQ(c.safety.size(), 4u);
  EXPECT_EQ(c.model.name, "paper-table3");
  // results resolve against the campaign's folder
  EXPECT_EQ(c.results_path, std::string(TVAC_SOURCE_DIR) + "/out/simulated-campaign.db");
  EXPECT_NE(c.source_text.find("tvac-campaign/1"), std::string::npos);
}

// docs/estimator.md 8.11 and 8.12: the soak's offsets on unless the campaign says otherwise, and
// every estimator's envelope the chamber's range with the margin.
TEST(Campaign, TheEstimatorsTakeTheSoaksOffsetsAndTheChambersEnvelope) {
  const auto c =
      parseCampaign(campaign("[[companion]]\nname = \"paper\"\n[chamber]\nmin_temperature_c = -70\n"
                             "max_temperature_c = 150\n"),
                    "c.toml");
  EXPECT_TRUE(c.estimator.soak_offsets);
  EXPECT_EQ(c.estimator.envelope_min_c, -80.0);
  EXPECT_EQ(c.estimator.envelope_max_c, 160.0);
  ASSERT_EQ(c.companions.size(), 1u);
  EXPECT_EQ(c.companions[0].settings.envelope_min_c, -80.0);
  const auto off = parseCampaign(campaign("[estimator]\nsoak_offsets = false\n"), "c.toml");
  EXPECT_FALSE(off.estimator.soak_offsets);
  // Written back as it was read (the record's settings_text).
  EXPECT_NE(estimatorToml(off.estimator, "builtin:table3", false).find("soak_offsets = false"),
            std::string::npos);
  expectError(campaign("[estimator]\nsoak_offsets = \"yes\"\n"), 18, "estimator.soak_offsets",
              "true or false");
  expectError(campaign("[[companion]]\nname = \"paper\"\nsoak_offsets = false\n"), 19,
              "companion[1].soak_offsets", "unknown field");
}

TEST(Campaign, ALaggedPrimaryIsRefusedNamingTheFieldAndWhereItRunsAndALaggedCompanionRuns) {
  try {
    (void)parseCampaign(campaign("[estimator]\nname = \"kalman-lag\"\n"), "c.toml");
    ADD_FAILURE() << "accepted a lagged primary";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("name"), std::string::npos) << what;
    EXPECT_NE(what.find("[[companion]]"), std::string::npos) << what;
    EXPECT_NE(what.find("replay FILE --lag"), std::string::npos) << what;
  }
  const auto c = parseCampaign(
      campaign("[[companion]]\nname = \"kalman-lag\"\nlabel = \"lag30\"\nlag_s = 30\n"), "c.toml");
  ASSERT_EQ(c.companions.size(), 1u);
  EXPECT_EQ(c.companions[0].settings.kalman.lag_s, 30.0);
}

TEST(Campaign, TheEstimatorTableWrittenForASettingReadsBackAsThatSetting) {
  // What tune writes is what a campaign reads: every Kalman row of the settings table, exactly.
  estimator::EstimatorSettings kalman;
  kalman.name = "kalman";
  kalman.initial = estimator::InitialState::kZero;
  double value = 1.0 / 3.0;
  for (const auto& k : estimator::kalmanSettings()) {
    if (!k.isNumber()) continue;
    value *= 0.7;  // a different, non-round value each, inside every range
    kalman.kalman.*k.field = value;
  }
  kalman.kalman.bias_nodes = {3, 0};
  const auto back = parseCampaign(campaign(estimatorToml(kalman, "")), "c.toml");
  EXPECT_EQ(back.estimator.name, "kalman");
  EXPECT_EQ(back.estimator.initial, estimator::InitialState::kZero);
  for (const auto& k : estimator::kalmanSettings()) {
    if (k.isNumber()) {
      EXPECT_EQ(back.estimator.kalman.*k.field, kalman.kalman.*k.field) << k.key;
    } else {
      EXPECT_EQ(back.estimator.kalman.*k.nodes, kalman.kalman.*k.nodes) << k.key;
    }
  }

  estimator::EstimatorSettings observer;
  observer.name = "paper";
  observer.gain_w_per_k_s = Eigen::VectorXd::Constant(1, 0.1 + 1e-12);
  const auto dob = parseCampaign(campaign(estimatorToml(observer, "builtin:table3")), "c.toml");
  EXPECT_EQ(dob.estimator.name, "paper");
  EXPECT_EQ(dob.estimator.gain_w_per_k_s[0], 0.1 + 1e-12);
  EXPECT_EQ(dob.model_spec, "builtin:table3");
  // A gain per node has no campaign key: refused rather than written as something else.
  observer.gain_w_per_k_s = Eigen::Vector4d(0.1, 0.1, 0.1, 0.2);
  EXPECT_THROW(estimatorToml(observer, ""), std::invalid_argument);
}

TEST(Campaign, CompanionsHaveLabelsOfTheirOwnAndLimitsNameThem) {
  const auto c = parseCampaign(
      campaign("[estimator]\nname = \"kalman\"\n[[companion]]\nname = \"physical\"\n"
               "gain_w_per_k_s = 0.1\n[[companion]]\nname = \"kalman\"\nlabel = \"stiff\"\n"
               "rate_noise_k2_per_s3 = 1e-12\n[[limit]]\nestimator = \"stiff\"\n"
               "metric = \"rmse_c\"\nmax = 9\n[[limit]]\nestimator = \"kalman\"\n"
               "metric = \"rmse_c\"\nmax = 5\n"),
      "c.toml");
  ASSERT_EQ(c.companions.size(), 2u);
  EXPECT_EQ(c.companions[0].label, "physical");
  EXPECT_DOUBLE_EQ(c.companions[0].settings.gain_w_per_k_s[0], 0.1);
  EXPECT_EQ(c.companions[1].label, "stiff");
  EXPECT_DOUBLE_EQ(c.companions[1].settings.kalman.rate_noise_k2_per_s3, 1e-12);
  EXPECT_EQ(c.limits[0].estimator, "stiff");
  EXPECT_EQ(c.limits[1].estimator, "");  // naming the primary is the primary
  EXPECT_EQ(c.limits[0].describe(), "stiff: rmse_c (whole) <= 9");
  // Lines: the first table of `extra` is line 17.
  expectError(campaign("[estimator]\nname = \"kalman\"\n[[companion]]\nname = \"kalman\"\n"), 20,
              "companion[1].name", "already an estimator of this campaign");
  expectError(campaign("[[companion]]\ngain_w_per_k_s = 0.1\n"), 17, "companion[1].name",
              "is required");
  expectError(campaign("[[companion]]\nname = \"unscented\"\n"), 18, "companion[1].name",
              "unknown estimator 'unscented'");
  // A companion runs on the primary's model.
  expectError(campaign("[[companion]]\nname = \"kalman\"\nmodel = \"x.toml\"\n"), 19,
              "companion[1].model", "unknown field");
  expectError(campaign("[[limit]]\nestimator = \"dob\"\nmetric = \"rmse_c\"\nmax = 1\n"), 18,
              "limit[1].estimator", "'dob' is not an estimator of this campaign");
}

TEST(Campaign, TheRunSettingsARunRecordsReadBackAsTheCampaignsOwn) {
  const auto c = parseCampaign(
      campaign("[run]\ntick_s = 0.5\npayload_period_s = 2\nsettle_s = 120\n[estimator]\n"
               "name = \"kalman\"\nbias_nodes = [1, 3]\ngate_sd = 4.5\nsoak_offsets = false\n"
               "[[companion]]\n"
               "name = \"paper\"\ngain_w_per_k_s = 0.07\n[[limit]]\nestimator = \"paper\"\n"
               "metric = \"rmse_c\"\nscope = \"settled\"\nmax = 9\n[[limit]]\n"
               "metric = \"slope\"\nmin = 0.9\nmax = 1.1\n"),
      "c.toml");
  const auto text = runSettingsToml(c);
  const auto s = parseRunSettings(text, "run 1");
  EXPECT_EQ(s.tests, 1);
  EXPECT_EQ(s.model_name, c.model.name);
  EXPECT_EQ(s.tick_s, 0.5);
  EXPECT_EQ(s.payload_period_s, 2.0);
  EXPECT_EQ(s.settle_s, 120.0);
  EXPECT_EQ(s.estimator.name, "kalman");
  EXPECT_EQ(s.estimator.kalman.bias_nodes, (std::vector<int>{1, 3}));
  EXPECT_EQ(s.estimator.kalman.gate_sd, 4.5);
  for (const auto& k : estimator::kalmanSettings()) {
    if (k.isNumber()) {
      EXPECT_EQ(s.estimator.kalman.*k.field, c.estimator.kalman.*k.field) << k.key;
    }
  }
  // The soak's offsets and the envelope (the chamber's range and 10 K) as the run had them.
  EXPECT_FALSE(s.estimator.soak_offsets);
  EXPECT_EQ(s.estimator.envelope_min_c, -50.0);
  EXPECT_EQ(s.estimator.envelope_max_c, 95.0);
  ASSERT_EQ(s.companions.size(), 1u);
  EXPECT_EQ(s.companions[0].label, "paper");
  EXPECT_EQ(s.companions[0].settings.gain_w_per_k_s[0], 0.07);
  EXPECT_EQ(s.companions[0].settings.envelope_max_c, 95.0);
  ASSERT_EQ(s.limits.size(), 2u);
  for (std::size_t i = 0; i < s.limits.size(); ++i)
    EXPECT_EQ(s.limits[i].describe(), c.limits[i].describe());
  // The text of another format, or a key the format lacks, is refused by name.
  EXPECT_THROW(parseRunSettings("format = \"tvac-run-settings/9\"\n", "run 1"), InputError);
  try {
    parseRunSettings(text + "speed = 3\n", "run 2");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "run 2");
  }
}

TEST(Campaign, BadFilesNameFileLineAndField) {
  std::string bad_driver = kInstruments;
  bad_driver.replace(bad_driver.find("watlow-f4t"), 10, "watlow-f5");
  expectError(campaign("", bad_driver), 4, "instruments.chamber.driver",
              "known: watlow-f4t, espec");
  std::string bad_conn = kInstruments;
  bad_conn.replace(bad_conn.find("/tmp/tvac-sim/gauge"), 19, "usb:/dev/x");
  // A bad connection string is the connection's fault, not the driver's.
  expectError(campaign("", bad_conn), 8, "instruments.gauge.connection", "connection 'usb:/dev/x'");
  expectError(campaign("[[limit]]\nmetric = \"rsme_c\"\nmax = 1\n"), 18, "limit[1].metric",
              "unknown metric 'rsme_c'");
  expectError(campaign("[[limit]]\nmetric = \"rmse_c\"\n"), 17, "limit[1].max", "needs min, max");
  expectError(campaign("[[safety]]\nquantity = \"humidity\"\nmax = 1\n"), 18, "safety[1].quantity",
              "unknown quantity");
  expectError(campaign("[[safety]]\nquantity = \"link_silent_s\"\nmax = 1\n"), 17,
              "safety[1].device", "is required");
  expectError(campaign("[run]\ntick_s = 0\n"), 18, "run.tick_s", "is 0 s; must be in [0.05, 60] s");
  expectError(campaign("[estimator]\nname = \"unscented\"\n"), 18, "estimator.name",
              "unknown estimator 'unscented'");
  expectError(campaign("[estimator]\nname = \"kalman\"\nrate_noise_k2_per_s3 = -1\n"), 19,
              "estimator.rate_noise_k2_per_s3", "is -1 K^2/s^3; must be in [0, 1] K^2/s^3");
  expectError("[campaign]\nname = \"c\"" + kInstruments, 1, "test", "at least one [[test]]");
}

// The payload's telemetry format: the shipped $TVP by default, a shipped or a file's format by
// [instruments.payload] format (a path relative to the campaign's folder); a payload that takes
// no commands cannot run a profile that commands it (Test III's disturbances).
TEST(Campaign, ThePayloadSpeaksItsDeclaredFormatAndOnlyACommandablePayloadIsCommanded) {
  EXPECT_EQ(parseCampaign(campaign(""), "c.toml").instruments.at("payload").format, nullptr);
  std::string csv = kInstruments;
  csv += "format = \"builtin:csv\"\n";  // line 15, in [instruments.payload]
  const auto c = parseCampaign(campaign("", csv), "c.toml");
  ASSERT_NE(c.instruments.at("payload").format, nullptr);
  EXPECT_EQ(c.instruments.at("payload").format->name, "csv");
  const auto commanded = "[campaign]\nname = \"c\"" + csv +
                         "[[test]]\nprofile = \"builtin:test1\"\n[[test]]\nprofile = "
                         "\"builtin:test3\"\n";
  expectError(commanded, 19, "test[2].profile", "takes no commands");
  std::string on_gauge = kInstruments;
  on_gauge.replace(on_gauge.find("connection = \"/tmp/tvac-sim/gauge\""), 34,
                   "connection = \"/tmp/tvac-sim/gauge\"\nformat = \"builtin:csv\"");
  expectError(campaign("", on_gauge), 9, "instruments.gauge.format", "payload's telemetry format");
  // The shipped example: its format file beside it (docs/payload-formats.md), Test I and II.
  const auto acme = loadCampaign(std::string(TVAC_SOURCE_DIR) + "/campaigns/acme-pl3.toml");
  EXPECT_EQ(acme.instruments.at("payload").payload_format,
            std::string(TVAC_SOURCE_DIR) + "/campaigns/formats/acme-pl3.toml");
  EXPECT_EQ(acme.instruments.at("payload").format->name, "acme-pl3");
  EXPECT_EQ(acme.tests.size(), 2u);
  std::string missing = kInstruments + "format = \"formats/ours.toml\"\n";
  try {
    parseCampaign(campaign("", missing), "/labs/a/c.toml");
    FAIL() << "a missing format file was accepted";
  } catch (const InputError& e) {
    // The campaign's line that names it, and the file it looked for.
    EXPECT_EQ(e.file(), "/labs/a/c.toml") << e.what();
    EXPECT_EQ(e.field(), "instruments.payload.format") << e.what();
    EXPECT_NE(std::string(e.what()).find("/labs/a/formats/ours.toml: cannot open"),
              std::string::npos)
        << e.what();
  }
}

TEST(Campaign, EachInstrumentMaySetItsStalenessBoundAndReplyTimeout) {
  std::string inst = kInstruments;
  inst.replace(
      inst.find("connection = \"/tmp/tvac-sim/reference\""), 38,
      "connection = \"/tmp/tvac-sim/reference\"\nstale_after_s = 5\nreply_timeout_ms = 250");
  const auto c = parseCampaign(campaign("[run]\ntick_s = 2\n", inst), "c.toml");
  EXPECT_EQ(c.staleAfter("reference"), 5.0);
  EXPECT_EQ(c.instruments.at("reference").reply_timeout_ms, 250);
  // Defaults: three ticks plus twice the reply timeout (a late reply and the retry after it),
  // at least 3 s; the payload, which is not asked, at least three frame periods. The F4T waits
  // 0.5 s for a reply, the TPG 1 s, the Espec 3 s.
  EXPECT_EQ(c.staleAfter("chamber"), 7.0);
  EXPECT_EQ(c.replyTimeout_s("reference"), 0.25);
  EXPECT_EQ(parseCampaign(campaign(""), "c.toml").staleAfter("gauge"), 5.0);
  std::string espec = kInstruments;
  espec.replace(espec.find("driver = \"watlow-f4t\""), 21, "driver = \"espec\"");
  EXPECT_EQ(parseCampaign(campaign("", espec), "c.toml").staleAfter("chamber"), 9.0);
  const auto fast =
      parseCampaign(campaign("[run]\ntick_s = 0.5\npayload_period_s = 4\n"), "c.toml");
  EXPECT_EQ(fast.staleAfter("payload"), 12.0);
  std::string bad = kInstruments;
  bad.replace(bad.find("connection = \"/tmp/tvac-sim/gauge\""), 34,
              "connection = \"/tmp/tvac-sim/gauge\"\nstale_after_s = 0");
  expectError(campaign("", bad), 9, "instruments.gauge.stale_after_s", "(0, 3600]");
  bad = kInstruments;
  bad.replace(bad.find("connection = \"/tmp/tvac-sim/gauge\""), 34,
              "connection = \"/tmp/tvac-sim/gauge\"\nreply_timeout_ms = 25.5");
  expectError(campaign("", bad), 9, "instruments.gauge.reply_timeout_ms", "whole number");
  // The reference's own temperature is a safety quantity.
  EXPECT_EQ(parseCampaign(campaign("[[safety]]\nquantity = \"reference_c\"\nmin = -60\n"), "c.toml")
                .safety.at(0)
                .quantity,
            "reference_c");
}

TEST(Campaign, AMissingProfileNamesTheCampaignLineAndTheProfile) {
  const auto text =
      "[campaign]\nname = \"c\"" + kInstruments + "[[test]]\nprofile = \"nope.toml\"\n";
  try {
    parseCampaign(text, "/tmp/dir/c.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 16) << e.what();
    EXPECT_EQ(e.field(), "test[1].profile");
    EXPECT_NE(std::string(e.what()).find("/tmp/dir/nope.toml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tvac::campaign

namespace tvac::campaign {
namespace {

// A model that carries its air law (an identified one) and a pressure_exponent beside it: the
// setting would be silently ignored, so the campaign is refused naming the field; tune's
// [estimator] table leaves the setting out for such a model, and that campaign loads.
TEST(Campaign, APressureExponentBesideAModelWithItsOwnAirLawIsRefused) {
  auto p = estimator::ThermalModel::paperTable3().parameters();
  p.air_law = estimator::AirLaw{0.41, 0.1};
  const auto path = (std::filesystem::path(testing::TempDir()) / "with-law.toml").string();
  estimator::saveModelFile({"with-law", "test", estimator::ThermalModel(p), std::nullopt}, path);
  estimator::EstimatorSettings kalman;
  kalman.name = "kalman";
  const auto with = estimatorToml(kalman, path);
  try {
    (void)parseCampaign(campaign(with), "c.toml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "estimator.pressure_exponent") << e.what();
    EXPECT_NE(std::string(e.what()).find("carries its own air law"), std::string::npos);
  }
  const auto without = estimatorToml(kalman, path, true);
  EXPECT_EQ(without.find("pressure_exponent"), std::string::npos);
  const auto c = parseCampaign(campaign(without), "c.toml");
  EXPECT_EQ(*c.model.model.parameters().air_law, *p.air_law);
}

}  // namespace
}  // namespace tvac::campaign
