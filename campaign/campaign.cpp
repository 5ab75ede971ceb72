#include "campaign/campaign.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "common/input_error.h"
#include "common/number_text.h"
#include "common/text_file.h"
#include "common/toml_reader.h"
#include "common/url.h"
#include "drivers/registry.h"
#include "estimator/envelope.h"
#include "estimator/metrics.h"
#include "estimator/registry.h"
#include "estimator/settings.h"
#include "payload_formats/format.h"
#include "profiles/profile_file.h"

namespace tvac::campaign {
namespace {

constexpr std::string_view kFormat = "tvac-campaign/1";
constexpr std::string_view kRunSettingsFormat = "tvac-run-settings/1";

// The ranges of a campaign's numbers (docs/campaign.md): what the bench can honour.
constexpr Range kTick{0.05, 60.0, "s"};
constexpr Range kPayloadPeriod{0.01, 60.0, "s"};
constexpr Range kSettle{0.0, 86400.0, "s"};
constexpr Range kRideOut{0.0, 3600.0, "s", true};
constexpr Range kSafeRetry{0.0, 86400.0, "s"};
constexpr Range kStaleAfter{0.0, 3600.0, "s", true};
constexpr Range kReplyTimeout{10.0, 60000.0, "ms"};
constexpr Range kChannel{1.0, 999.0, ""};  // each thermometer driver says which it has
constexpr Range kLimit{-1e6, 1e6, ""};

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string resolve(const std::string& base_dir, const std::string& spec) {
  if (spec.starts_with("builtin:") || spec.empty()) return spec;
  const std::filesystem::path p(spec);
  return p.is_absolute() ? spec : (std::filesystem::path(base_dir) / p).lexically_normal().string();
}

// Where a campaign's chamber limits come from, for messages.
std::string chamberSource(const toml::Table& root) {
  return root.optionalTable("chamber") ? "this campaign's [chamber]"
                                       : "the default [chamber] (docs/campaign.md)";
}

// "air_c, payload_c, ... or link_silent_s"
std::string safetyQuantityList() {
  std::string known;
  const auto& all = safetyQuantities();
  for (std::size_t i = 0; i < all.size(); ++i)
    known += std::string(i == 0                ? ""
                         : i + 1 == all.size() ? " or "
                                               : ", ") +
             std::string(all[i].name);
  return known;
}

void minMax(const toml::Table& t, std::optional<double>& min, std::optional<double>& max) {
  min = t.optionalNumber("min", kLimit);
  max = t.optionalNumber("max", kLimit);
  if (!min && !max) t.fail("max", "a limit needs min, max or both");
  if (min && max && *min > *max) t.fail("min", "is above max");
}

}  // namespace

bool isBenchId(const std::string& id) {
  if (id.empty()) return false;
  for (const char ch : id) {
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
      return false;
  }
  return true;
}

namespace {

// [lab] (docs/lab.md): addresses, never passwords.
LabSettings parseLab(const toml::Table& t, const std::string& base) {
  for (const char* key : {"password", "mqtt_password", "database_password"}) {
    if (t.has(key)) {
      t.fail(key,
             "passwords do not belong in a campaign file (it is recorded with every run); put "
             "it in the environment (TVAC_LAB_MQTT_PASSWORD, TVAC_LAB_DATABASE_PASSWORD) or in "
             "the owner-only file named by 'secrets' (docs/lab.md)");
    }
  }
  t.rejectUnknownKeys({"bench", "broker", "ca_file", "database", "secrets"});
  LabSettings lab;
  lab.bench = t.optionalString("bench").value_or("");
  if (!lab.bench.empty() && !isBenchId(lab.bench)) {
    t.fail("bench",
           "'" + lab.bench +
               "': a bench id is letters, digits, '-', '_' and '.' (it is an MQTT topic level)");
  }
  auto address = [&](const char* key, std::initializer_list<const char*> schemes) {
    const auto text = t.optionalString(key).value_or("");
    if (const auto problem = text.empty() ? "" : serverAddressProblem(text, schemes);
        !problem.empty())
      t.fail(key, problem);
    return text;
  };
  lab.broker = address("broker", {"mqtt", "mqtts"});
  lab.database = address("database", {"postgresql", "postgres"});
  if (const auto ca = t.optionalString("ca_file")) lab.ca_file = resolve(base, *ca);
  if (const auto sec = t.optionalString("secrets")) lab.secrets = resolve(base, *sec);
  return lab;
}

}  // namespace

namespace {

// ---- one parser per section ----

void parseHead(const toml::Table& root, const std::string& base, Campaign& c) {
  const auto head = root.table("campaign");
  head.rejectUnknownKeys({"name", "operator", "payload_serial", "chamber", "notes", "results"});
  c.name = head.string("name");
  c.operator_name = head.optionalString("operator").value_or("");
  c.payload_serial = head.optionalString("payload_serial").value_or("");
  c.chamber_name = head.optionalString("chamber").value_or("");
  c.notes = head.optionalString("notes").value_or("");
  c.results_path = resolve(base, head.optionalString("results").value_or("campaign.db"));
}

void parseInstruments(const toml::Table& root, const std::string& base, Campaign& c) {
  const auto inst = root.table("instruments");
  inst.rejectUnknownKeys({"chamber", "gauge", "reference", "payload"});
  const std::pair<const char*, drivers::Role> roles[] = {{"chamber", drivers::Role::kChamber},
                                                         {"gauge", drivers::Role::kPressureGauge},
                                                         {"reference", drivers::Role::kThermometer},
                                                         {"payload", drivers::Role::kPayload}};
  for (const auto& [name, role] : roles) {
    const auto t = inst.table(name);
    t.rejectUnknownKeys(
        {"driver", "connection", "channel", "stale_after_s", "reply_timeout_ms", "format"});
    InstrumentConfig ic;
    ic.driver = t.string("driver");
    ic.connection = t.string("connection");
    if (const auto why = drivers::driverProblem(ic.driver, role)) t.fail("driver", *why);
    if (const auto why = drivers::connectionProblem(ic.connection)) t.fail("connection", *why);
    if (role == drivers::Role::kThermometer && !t.has("channel"))
      ic.channel = drivers::findDriver(ic.driver, role).capabilities.first_channel;
    if (auto ch = t.optionalInteger("channel", kChannel)) {
      ic.channel = static_cast<int>(*ch);
      const auto& caps = drivers::findDriver(ic.driver, role).capabilities;
      if (role != drivers::Role::kThermometer)
        t.fail("channel",
               "is the reference thermometer's channel; the " + std::string(name) + " has none");
      if (ic.channel < caps.first_channel || ic.channel > caps.last_channel)
        t.fail("channel", "the " + ic.driver + " has channels " +
                              std::to_string(caps.first_channel) + " ... " +
                              std::to_string(caps.last_channel) + ", not " +
                              std::to_string(ic.channel));
    }
    if (auto v = t.optionalNumber("stale_after_s", kStaleAfter)) ic.stale_after_s = *v;
    if (auto v = t.optionalInteger("reply_timeout_ms", kReplyTimeout))
      ic.reply_timeout_ms = static_cast<int>(*v);
    if (auto spec = t.optionalString("format")) {
      if (role != drivers::Role::kPayload)
        t.fail("format", "is the payload's telemetry format; the other instruments have theirs");
      ic.payload_format = resolve(base, *spec);
      // Read now: a format file's own mistakes name that file, its line and field; a file that
      // cannot be read (or a built-in name that is none) is this line's mistake.
      try {
        ic.format = std::make_shared<const payload_format::Format>(
            payload_format::loadFormat(ic.payload_format));
      } catch (const InputError& e) {
        if (e.line() > 0) throw;
        t.fail("format", e.what());
      }
    }
    c.instruments[name] = ic;
  }
}

void parseRun(const toml::Table& root, Campaign& c) {
  const auto run = root.optionalTable("run");
  if (!run) return;
  run->rejectUnknownKeys({"tick_s", "payload_period_s", "settle_s", "ride_out_s", "uncommanded"});
  if (const auto u = run->optionalString("uncommanded")) {
    if (*u == "abort")
      c.uncommanded_abort = true;
    else if (*u != "warn")
      run->fail("uncommanded", "is 'warn' (an event) or 'abort' (the run ends in the safe state)");
  }
  c.tick_s = run->optionalNumber("tick_s", kTick).value_or(c.tick_s);
  c.payload_period_s =
      run->optionalNumber("payload_period_s", kPayloadPeriod).value_or(c.payload_period_s);
  c.ride_out_s = run->optionalNumber("ride_out_s", kRideOut).value_or(c.ride_out_s);
  c.settle_s = run->optionalNumber("settle_s", kSettle).value_or(c.settle_s);
}

/// One estimator's settings from [estimator] or a [[companion]] (which has no model of its own,
/// and a label): every key from the registry's settings (estimator/settings.h).
void readEstimatorTable(const toml::Table& t, estimator::EstimatorSettings& e, bool primary,
                        bool takes_soak) {
  std::vector<std::string_view> keys = {"name", "gain_w_per_k_s", "initial"};
  keys.push_back(primary ? "model" : "label");
  if (takes_soak) keys.push_back("soak_offsets");
  for (const auto& k : estimator::kalmanSettings()) keys.push_back(k.key);
  t.rejectUnknownKeys(keys);
  for (const auto& k : estimator::kalmanSettings()) {
    if (k.isNumber()) {
      if (auto v = t.optionalNumber(k.key, k.range)) e.kalman.*k.field = *v;
    } else if (t.has(k.key)) {
      std::vector<int> nodes;
      for (const double v : t.numberArray(k.key, k.range)) {
        if (v != std::floor(v)) t.fail(k.key, "a node is a whole number, got " + num(v));
        nodes.push_back(static_cast<int>(v));
      }
      e.kalman.*k.nodes = nodes;
    }
  }
  e.name = t.optionalString("name").value_or(e.name);
  if (takes_soak) e.soak_offsets = t.optionalBool("soak_offsets").value_or(e.soak_offsets);
  if (auto g = t.optionalNumber("gain_w_per_k_s", estimator::kGainRange)) {
    e.gain_w_per_k_s = Eigen::VectorXd::Constant(1, *g);
  }
  const auto init = t.optionalString("initial").value_or("measured");
  if (init == "zero")
    e.initial = estimator::InitialState::kZero;
  else if (init != "measured")
    t.fail("initial", "is 'measured' or 'zero'");
}

/// An estimator the live bench can run on this model at the payload's period, the field to blame
/// named by the registry (`t` null: the default [estimator], blamed on the file).
void checkEstimator(const toml::Table* t, const estimator::EstimatorSettings& e, const Campaign& c,
                    const std::string& file, bool primary) {
  auto fail = [&](std::string_view key, const std::string& message) {
    if (t) t->fail(key, message);
    throw InputError(file, 0, "estimator." + std::string(key), message);
  };
  if (const auto why = estimator::liveEstimatorProblem(e.name)) fail("name", *why);
  if (primary && e.name == estimator::kLaggedFilter && e.kalman.lag_s > 0.0) {
    // The primary's estimate is the sample's own, judged and shown as it comes; a lagged one is
    // a companion's (recorded at the frame it is for, lag_s later).
    fail("name",
         "'kalman-lag' gives each estimate lag_s after its sample: run it as a [[companion]] "
         "(recorded at the frame each estimate is for) beside a live primary, or over the record "
         "(tvac-bench replay FILE --lag 60; docs/estimator.md, section 9)");
  }
  const auto& kind = estimator::estimatorKind(e.name, true);
  if (const auto p = kind.problem(e, c.model.model, c.payload_period_s)) fail(p->key, p->message);
}

void parseModel(const toml::Table* est, const std::string& base, const RecordedTexts* recorded,
                const std::string& file, Campaign& c) {
  c.model_spec = "builtin:table3";
  if (est) c.model_spec = resolve(base, est->optionalString("model").value_or(c.model_spec));
  try {
    c.model = recorded && !recorded->model_text.empty()
                  ? estimator::parseModelFile(recorded->model_text, c.model_spec)
                  : estimator::loadModelFile(c.model_spec);
  } catch (const InputError& e) {
    if (est) est->fail("model", e.what());  // the model's own message, at the line that named it
    throw;
  }
  // A model with its own air law drives the filter with it: a pressure_exponent beside it would
  // be silently ignored.
  if (const auto& law = c.model.model.parameters().air_law;
      law && est && est->has("pressure_exponent")) {
    est->fail("pressure_exponent", "the model " + c.model_spec +
                                       " carries its own air law ([air_law]: exponent " +
                                       num(law->exponent) + ", floor " + num(law->floor) +
                                       "), which the filter uses; pressure_exponent is for models "
                                       "without one: remove it");
  }
  // The live path measures the payload driver's nodes, with its heater on its heater node: a
  // model of another shape cannot estimate from its frames.
  const auto& payload =
      drivers::findDriver(c.instruments.at("payload").driver, drivers::Role::kPayload);
  const auto& p = c.model.model.parameters();
  auto failModel = [&](const std::string& message) {
    if (est && est->has("model")) est->fail("model", message);
    throw InputError(file, est ? est->line() : 0, "estimator.model", message);
  };
  const auto nodes = static_cast<int>(p.node_names.size());
  if (nodes != payload.capabilities.nodes) {
    failModel(c.model_spec + " has " + std::to_string(nodes) + " node(s); the " + payload.name +
              " payload measures " + std::to_string(payload.capabilities.nodes) + " (T0-T" +
              std::to_string(payload.capabilities.nodes - 1) +
              "): use a model with one node per payload sensor");
  }
  if (p.heater_node != payload.capabilities.heater_node) {
    failModel(c.model_spec + " puts the heater on node '" + p.node_names[p.heater_node] +
              "'; the " + payload.name + " payload's heater heats node " +
              std::to_string(payload.capabilities.heater_node) + " ('" +
              p.node_names[payload.capabilities.heater_node] + "')");
  }
}

void parseEstimators(const toml::Table& root, const std::string& base,
                     const RecordedTexts* recorded, const std::string& file, Campaign& c) {
  const auto est = root.optionalTable("estimator");
  if (est) readEstimatorTable(*est, c.estimator, true, true);
  parseModel(est ? &*est : nullptr, base, recorded, file, c);
  checkEstimator(est ? &*est : nullptr, c.estimator, c, file, true);
  std::vector<std::string> labels = {c.estimator.name};
  for (const auto& t : root.tableArray("companion")) {
    Companion k;
    k.line = t.line();
    readEstimatorTable(t, k.settings, false, false);
    k.label = t.optionalString("label").value_or(k.settings.name);
    if (!t.has("name")) {
      t.fail("name",
             "is required: the companion's estimator (" + estimator::estimatorList(true) + ")");
    }
    if (std::find(labels.begin(), labels.end(), k.label) != labels.end()) {
      t.fail(t.has("label") ? "label" : "name",
             "'" + k.label + "' is already an estimator of this campaign (the primary is '" +
                 c.estimator.name + "'): give each companion a label of its own");
    }
    checkEstimator(&t, k.settings, c, file, false);
    labels.push_back(k.label);
    c.companions.push_back(std::move(k));
  }
}

/// No estimate beyond what the chamber can make, and a margin (estimator/envelope.h).
void applyEnvelope(Campaign& c) {
  auto envelope = [&](estimator::EstimatorSettings& e) {
    e.envelope_min_c = c.chamber.min_temperature_c - estimator::kEnvelopeMarginK;
    e.envelope_max_c = c.chamber.max_temperature_c + estimator::kEnvelopeMarginK;
  };
  envelope(c.estimator);
  for (auto& k : c.companions) envelope(k.settings);
}

/// [chamber] (what it can do) and [safe_state], which must lie within it.
void parseChamber(const toml::Table& root, Campaign& c) {
  const auto chamber = root.optionalTable("chamber");
  if (chamber) c.chamber = profiles::parseChamberCapability(*chamber);
  const auto safe = root.optionalTable("safe_state");
  if (safe) {
    safe->rejectUnknownKeys({"temperature_c", "pressure_kpa", "retry_s"});
    c.safe_state_retry_s =
        safe->optionalNumber("retry_s", kSafeRetry).value_or(c.safe_state_retry_s);
    c.safe_temperature_c =
        safe->optionalNumber("temperature_c", ranges::kTemperatureC).value_or(c.safe_temperature_c);
    c.safe_pressure_kpa =
        safe->optionalNumber("pressure_kpa", ranges::kPressureKpa).value_or(c.safe_pressure_kpa);
  }
  const auto& ch = c.chamber;
  const std::string source = chamberSource(root);
  auto failSafe = [&](std::string_view key, const std::string& message) {
    if (safe && safe->has(key)) safe->fail(key, message);
    root.fail(chamber ? "chamber" : "safe_state", message);
  };
  if (!(c.safe_temperature_c >= ch.min_temperature_c &&
        c.safe_temperature_c <= ch.max_temperature_c)) {
    failSafe("temperature_c", "the safe temperature " + num(c.safe_temperature_c) +
                                  " °C is outside " + num(ch.min_temperature_c) + " .. " +
                                  num(ch.max_temperature_c) + " °C, the limits of " + source +
                                  ": the chamber would refuse it on abort");
  }
  if (!(c.safe_pressure_kpa >= ch.min_pressure_kpa && c.safe_pressure_kpa <= ch.max_pressure_kpa)) {
    failSafe("pressure_kpa", "the safe pressure " + num(c.safe_pressure_kpa) + " kPa is outside " +
                                 num(ch.min_pressure_kpa) + " .. " + num(ch.max_pressure_kpa) +
                                 " kPa, the limits of " + source +
                                 ": the chamber would refuse it on abort");
  }
}

/// One [[test]]'s profile text: the file's, or the recorded one (a recorded campaign's files may
/// be gone); none when neither is there.
std::optional<std::string> profileTextOf(const std::string& spec, int index,
                                         const RecordedTexts* recorded) {
  if (!recorded) return profiles::profileText(spec);
  if (auto it = recorded->test_profiles.find(index); it != recorded->test_profiles.end())
    return it->second;
  if (std::filesystem::exists(spec) || spec.starts_with("builtin:"))
    return profiles::profileText(spec);
  return std::nullopt;
}

void parseTests(const toml::Table& root, const std::string& base, const RecordedTexts* recorded,
                Campaign& c) {
  const auto tests = root.tableArray("test");
  if (tests.empty()) root.fail("test", "a campaign needs at least one [[test]] with a profile");
  const std::string source = chamberSource(root);
  for (const auto& t : tests) {
    t.rejectUnknownKeys({"profile"});
    TestEntry e;
    e.profile_spec = resolve(base, t.string("profile"));
    try {
      const auto text = profileTextOf(e.profile_spec, static_cast<int>(c.tests.size()), recorded);
      if (!text) {
        e.profile.name = "(profile not recorded)";
        c.tests.push_back(std::move(e));
        continue;
      }
      e.profile_text = *text;
      e.profile = profiles::parseProfile(e.profile_text, e.profile_spec);
    } catch (const InputError& err) {
      // The profile's own message names its file and line; say which campaign line led there.
      t.fail("profile", err.what());
    }
    if (const auto why = profiles::outsideChamber(e.profile, c.chamber); !why.empty())
      t.fail("profile", e.profile_spec + ": " + why + ", the limits of " + source);
    const auto& payload = c.instruments.at("payload");
    if (!e.profile.disturbances.empty() && payload.format && !payload.format->tvc_commands) {
      t.fail("profile", e.profile_spec + " commands the payload (its [[disturbance]] at line " +
                            std::to_string(e.profile.disturbances.front().line) +
                            "), and the payload's format '" + payload.format->name + "' (" +
                            payload.payload_format +
                            ") takes no commands: use a profile without disturbances, or a "
                            "payload that takes $TVC commands");
    }
    for (const auto& d : e.profile.disturbances) {
      if (d.kind != profiles::DisturbanceKind::kHeatLoad) continue;
      const auto& names = c.model.model.parameters().node_names;
      if (std::find(names.begin(), names.end(), d.node) == names.end())
        t.fail("profile", "its heat_load names node '" + d.node + "', which the model lacks");
    }
    c.tests.push_back(std::move(e));
  }
}

void parseLimits(const toml::Table& root, Campaign& c) {
  std::string limit_metrics;  // the metric table's names a limit may use
  for (const auto& m : estimator::metricTable()) {
    if (m.limit) limit_metrics += (limit_metrics.empty() ? "" : ", ") + std::string(m.name);
  }
  for (const auto& t : root.tableArray("limit")) {
    t.rejectUnknownKeys({"estimator", "metric", "scope", "segment", "min", "max"});
    AcceptanceLimit l;
    l.line = t.line();
    l.estimator = t.optionalString("estimator").value_or("");
    if (!l.estimator.empty() && l.estimator != c.estimator.name) {
      const bool companion =
          std::any_of(c.companions.begin(), c.companions.end(),
                      [&](const Companion& k) { return k.label == l.estimator; });
      if (!companion) {
        std::string known;
        for (const auto& k : c.companions) known += ", " + k.label;
        t.fail("estimator", "'" + l.estimator + "' is not an estimator of this campaign; use " +
                                c.estimator.name + " (the primary)" + known);
      }
    }
    if (l.estimator == c.estimator.name) l.estimator.clear();  // the primary
    l.metric = t.string("metric");
    if (const auto* m = estimator::findMetric(l.metric); !m || !m->limit)
      t.fail("metric", "unknown metric '" + l.metric + "'; use one of: " + limit_metrics);
    l.scope = t.optionalString("scope").value_or("whole");
    if (l.scope == "segment") {
      l.segment = t.string("segment");
    } else if (l.scope != "whole" && l.scope != "settled") {
      t.fail("scope", "is whole, settled or segment");
    }
    minMax(t, l.min, l.max);
    c.limits.push_back(l);
  }
}

void parseSafety(const toml::Table& root, Campaign& c) {
  for (const auto& t : root.tableArray("safety")) {
    t.rejectUnknownKeys({"quantity", "device", "min", "max", "action"});
    SafetyLimit s;
    s.line = t.line();
    s.quantity = t.string("quantity");
    const auto* q = findSafetyQuantity(s.quantity);
    if (q == nullptr)
      t.fail("quantity", "unknown quantity '" + s.quantity + "'; use " + safetyQuantityList());
    s.kind = q->kind;
    if (q->needs_device) {
      s.device = t.string("device");
      if (!c.instruments.count(s.device))
        t.fail("device", "is chamber, gauge, reference or payload");
    }
    minMax(t, s.min, s.max);
    const auto action = t.optionalString("action").value_or("abort");
    if (action == "warn")
      s.action = SafetyAction::kWarn;
    else if (action == "pause")
      s.action = SafetyAction::kPause;
    else if (action != "abort")
      t.fail("action", "is warn, pause or abort");
    c.safety.push_back(s);
  }
}

}  // namespace

Campaign parseCampaign(const std::string& text, const std::string& file,
                       const RecordedTexts* recorded) {
  const auto doc = toml::Document::fromString(text, file);
  const auto root = doc.root();
  root.rejectUnknownKeys({"format", "campaign", "instruments", "estimator", "companion", "run",
                          "test", "limit", "safety", "safe_state", "chamber", "lab"});
  if (auto f = root.optionalString("format"); f && *f != kFormat) {
    root.fail("format",
              "unsupported format '" + *f + "'; this version reads '" + std::string(kFormat) + "'");
  }
  const std::string base = std::filesystem::path(file).parent_path().string();
  Campaign c;
  c.file = file;
  c.source_text = text;
  parseHead(root, base, c);
  parseInstruments(root, base, c);
  parseRun(root, c);  // before the estimators: they are checked at the payload's period
  parseEstimators(root, base, recorded, file, c);
  if (const auto lab = root.optionalTable("lab")) c.lab = parseLab(*lab, base);
  parseChamber(root, c);
  applyEnvelope(c);
  parseTests(root, base, recorded, c);
  parseLimits(root, c);
  parseSafety(root, c);
  return c;
}

double Campaign::replyTimeout_s(const std::string& role) const {
  const auto it = instruments.find(role);
  if (it == instruments.end()) return 0.0;
  if (it->second.reply_timeout_ms > 0) return it->second.reply_timeout_ms / 1000.0;
  for (const auto& d : drivers::registeredDrivers()) {
    if (d.name == it->second.driver) return std::chrono::duration<double>(d.reply_timeout).count();
  }
  return 0.0;
}

double Campaign::staleAfter(const std::string& role) const {
  if (auto it = instruments.find(role); it != instruments.end() && it->second.stale_after_s > 0.0)
    return it->second.stale_after_s;
  if (role == "payload") return std::max(3.0 * tick_s, 3.0 * payload_period_s);
  return std::max(3.0 * tick_s + 2.0 * replyTimeout_s(role), 3.0);
}

Campaign loadCampaign(const std::string& path) { return parseCampaign(readTextFile(path), path); }

namespace {

// The body of an [estimator] or [[companion]] table after its first lines: the start, and G for
// the observer (one value for every node) or every Kalman setting of the settings table (but the
// pressure exponent beside a model's own air law); numbers exact.
std::string estimatorBody(const estimator::EstimatorSettings& settings, bool model_has_air_law) {
  std::ostringstream out;
  out << "initial = "
      << toml::quote(settings.initial == estimator::InitialState::kZero ? "zero" : "measured")
      << "\n";
  if (!settings.soak_offsets) out << "soak_offsets = false\n";  // [estimator] only
  if (estimator::estimatorKind(settings.name).settings == estimator::SettingsKind::kKalman) {
    for (const auto& k : estimator::kalmanSettings()) {
      if (model_has_air_law && k.field == &estimator::KalmanSettings::pressure_exponent) continue;
      if (!k.isNumber()) {
        out << k.key << " = [" << estimator::nodeListText(settings.kalman.*k.nodes) << "]\n";
        continue;
      }
      out << k.key << " = " << exactText(settings.kalman.*k.field) << "\n";
    }
    return out.str();
  }
  if (settings.gain_w_per_k_s.size() != 1) {
    throw std::invalid_argument("a campaign's [estimator] takes one gain for every node, not " +
                                std::to_string(settings.gain_w_per_k_s.size()));
  }
  out << "gain_w_per_k_s = " << exactText(settings.gain_w_per_k_s[0]) << "\n";
  return out.str();
}

}  // namespace

std::string estimatorToml(const estimator::EstimatorSettings& settings,
                          const std::string& model_spec, bool model_has_air_law) {
  std::string out = "[estimator]\nname = " + toml::quote(settings.name) + "\n";
  if (!model_spec.empty()) out += "model = " + toml::quote(model_spec) + "\n";
  return out + estimatorBody(settings, model_has_air_law);
}

std::string runSettingsToml(const Campaign& c) {
  const bool own_law = c.model.model.parameters().air_law.has_value();
  std::ostringstream out;
  out << "format = " << toml::quote(kRunSettingsFormat) << "\ntests = " << c.tests.size()
      << "\nmodel = " << toml::quote(c.model.name) << "\n[run]\ntick_s = " << exactText(c.tick_s)
      << "\npayload_period_s = " << exactText(c.payload_period_s)
      << "\nsettle_s = " << exactText(c.settle_s)
      << "\n[chamber]  # its range bounds every estimate (docs/estimator.md 8.12)"
      << "\nmin_temperature_c = " << exactText(c.chamber.min_temperature_c)
      << "\nmax_temperature_c = " << exactText(c.chamber.max_temperature_c)
      << "\n[estimator]\nname = " << toml::quote(c.estimator.name) << "\n"
      << estimatorBody(c.estimator, own_law);
  for (const auto& k : c.companions) {
    out << "[[companion]]\nlabel = " << toml::quote(k.label)
        << "\nname = " << toml::quote(k.settings.name) << "\n"
        << estimatorBody(k.settings, own_law);
  }
  for (const auto& l : c.limits) {
    out << "[[limit]]\n";
    if (!l.estimator.empty()) out << "estimator = " << toml::quote(l.estimator) << "\n";
    out << "metric = " << toml::quote(l.metric) << "\nscope = " << toml::quote(l.scope) << "\n";
    if (!l.segment.empty()) out << "segment = " << toml::quote(l.segment) << "\n";
    if (l.min) out << "min = " << exactText(*l.min) << "\n";
    if (l.max) out << "max = " << exactText(*l.max) << "\n";
  }
  return out.str();
}

RunSettings parseRunSettings(const std::string& text, const std::string& where) {
  const auto doc = toml::Document::fromString(text, where);
  const auto root = doc.root();
  root.rejectUnknownKeys(
      {"format", "tests", "model", "run", "chamber", "estimator", "companion", "limit"});
  if (root.optionalString("format").value_or("") != kRunSettingsFormat)
    root.fail("format", "is not " + std::string(kRunSettingsFormat));
  Campaign c;  // the parts of one that the settings hold
  parseRun(root, c);
  readEstimatorTable(root.table("estimator"), c.estimator, false, true);
  for (const auto& t : root.tableArray("companion")) {
    Companion k;
    readEstimatorTable(t, k.settings, false, false);
    k.label = t.string("label");
    c.companions.push_back(std::move(k));
  }
  parseLimits(root, c);
  // Runs recorded before the envelope have no [chamber] here: they ran without one.
  if (const auto chamber = root.optionalTable("chamber")) {
    c.chamber = profiles::parseChamberCapability(*chamber);
    applyEnvelope(c);
  }
  RunSettings r;
  r.tests = static_cast<int>(root.optionalInteger("tests", Range{0, 1e6, ""}).value_or(0));
  r.model_name = root.optionalString("model").value_or("");
  r.tick_s = c.tick_s;
  r.payload_period_s = c.payload_period_s;
  r.settle_s = c.settle_s;
  r.estimator = c.estimator;
  r.companions = std::move(c.companions);
  r.limits = std::move(c.limits);
  return r;
}

}  // namespace tvac::campaign
