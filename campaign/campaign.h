#pragma once
/// Campaign files (TOML, format "tvac-campaign/1"; docs/campaign.md): the instruments, the
/// tests in order, the estimator, acceptance and safety limits, metadata, and where results go.
/// loadCampaign() checks everything a run needs (profiles, model, drivers, connection strings)
/// before any instrument is touched; a problem is an InputError naming file, line and field.

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "campaign/limits.h"
#include "estimator/estimator.h"
#include "estimator/io/model_file.h"
#include "profiles/chamber_profile.h"

namespace tvac::payload_format {
struct Format;
}

namespace tvac::campaign {

struct InstrumentConfig {
  std::string driver;
  std::string connection;
  int channel = 1;  ///< the reference thermometer's channel
  double stale_after_s =
      0;  ///< no fresh reading for longer: stale (0: Campaign::staleAfter's default)
  int reply_timeout_ms = 0;  ///< 0: the driver's own
  /// The payload's telemetry format ([instruments.payload] format): "builtin:NAME" or a file's
  /// path (resolved against the campaign's folder), and the format it declares.
  std::string payload_format = "builtin:tvp";
  std::shared_ptr<const payload_format::Format> format;
};

/// An estimator run live beside the primary ([[companion]]): recorded per sample, compared in
/// the report, judged by the limits that name it. It uses the primary's model.
struct Companion {
  std::string label;  ///< unique among the run's estimators; default: its name
  estimator::EstimatorSettings settings;
  int line = 0;
};

struct TestEntry {
  std::string profile_spec;
  std::string profile_text;  ///< the profile file's exact text, recorded with every run
  profiles::Profile profile;
};

/// Where this bench reports to a lab ([lab], docs/lab.md): never a password (those come from
/// the environment or the secrets file).
struct LabSettings {
  std::string bench;     ///< this bench's id on the broker and in the lab database
  std::string broker;    ///< mqtt://host[:port] or mqtts://host[:port]; empty: no telemetry
  std::string ca_file;   ///< mqtts: the CA certificate (PEM) the broker's certificate is checked
                         ///< against, resolved against the campaign file's folder
  std::string database;  ///< postgresql://user@host[:port]/db; empty: no lab database
  std::string secrets;   ///< a TOML file with mqtt_password / database_password, owner-only
};

/// A bench id: not empty; letters, digits, '-', '_' and '.' (an MQTT topic level, a file name).
bool isBenchId(const std::string& id);

struct Campaign {
  std::string file;         ///< path as given
  std::string source_text;  ///< the file's exact text, recorded with every run
  std::string name, operator_name, payload_serial, chamber_name, notes;
  std::string results_path;  ///< the SQLite database, resolved against the file's folder
  std::map<std::string, InstrumentConfig> instruments;  ///< chamber, gauge, reference, payload
  std::vector<TestEntry> tests;
  std::string model_spec;
  estimator::ModelFile model = estimator::defaultModelFile();
  estimator::EstimatorSettings estimator;
  std::vector<Companion> companions;
  double tick_s = 1.0;            ///< control period, bench seconds
  double payload_period_s = 1.0;  ///< the payload's frame period (the estimator's sample period)
  double settle_s = 300.0;
  double ride_out_s = 30.0;  ///< how long a lost instrument may be away before the run aborts
  /// A chamber that follows set points the bench did not write ends the run ([run] uncommanded =
  /// "abort"); by default it is an event only ("warn").
  bool uncommanded_abort = false;
  double safe_temperature_c = 20.0;
  double safe_pressure_kpa = 100.0;
  /// How long a safe state the chamber does not confirm is tried again, bench seconds.
  double safe_state_retry_s = 300.0;
  /// What the chamber can do ([chamber]; defaults after the paper's apparatus): the safe state
  /// and every test's set points lie within its limits.
  profiles::ChamberCapability chamber;
  std::vector<AcceptanceLimit> limits;
  std::vector<SafetyLimit> safety;
  std::optional<LabSettings> lab;  ///< [lab]; none: the embedded default (SQLite only)

  /// The staleness bound of an instrument's stream: its stale_after_s, or by default three ticks
  /// plus twice its reply timeout (one late reply and the retry that confirms the next), and at
  /// least 3 s; the payload, which is not asked: three ticks and at least three frame periods
  /// (docs/protocols.md, "Defaults").
  double staleAfter(const std::string& role) const;
  /// The instrument's reply timeout: its reply_timeout_ms, else its driver's default.
  double replyTimeout_s(const std::string& role) const;
};

/// What a record kept beside a campaign's text: the model and profile texts its runs used.
/// Parsing a recorded campaign with them needs none of the files it names to exist any more; a
/// test whose profile text was not kept and whose file is gone gets an empty profile named
/// "(profile not recorded)" instead of failing the parse.
struct RecordedTexts {
  std::string model_text;                    ///< empty: read the campaign's model spec
  std::map<int, std::string> test_profiles;  ///< test index (0-based) -> profile text
};

/// Reads and checks a campaign file. Throws InputError.
Campaign loadCampaign(const std::string& path);
Campaign parseCampaign(const std::string& text, const std::string& file,
                       const RecordedTexts* recorded = nullptr);

/// What a run ran with, resolved: the bench records it with every run (docs/record.md,
/// runs.settings_text), so that a report reads what was live without parsing the campaign
/// (whose model and profile files may be gone): the test count, the model's name, [run], the
/// primary estimator and the companions with every setting exact, and the acceptance limits.
struct RunSettings {
  int tests = 0;
  std::string model_name;
  double tick_s = 1.0, payload_period_s = 1.0, settle_s = 300.0;
  estimator::EstimatorSettings estimator;
  std::vector<Companion> companions;
  std::vector<AcceptanceLimit> limits;
};
/// The settings of `c` as the record keeps them ("tvac-run-settings/1", TOML).
std::string runSettingsToml(const Campaign& c);
/// Reads them back; InputError naming `where`.
RunSettings parseRunSettings(const std::string& text, const std::string& where);

/// The [estimator] table that parseCampaign reads back as `settings` with `model_spec` (empty:
/// no model key): the name, the start, and G for the observer (one value for every node) or every
/// Kalman setting of the settings table (but pressure_exponent when the model carries its own air
/// law, which the campaign would refuse beside it); numbers exact. What tune writes.
std::string estimatorToml(const estimator::EstimatorSettings& settings,
                          const std::string& model_spec, bool model_has_air_law = false);

}  // namespace tvac::campaign
