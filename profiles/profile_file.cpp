#include "profiles/profile_file.h"

#include <cmath>
#include <sstream>

#include "common/input_error.h"
#include "common/text_file.h"
#include "common/toml_reader.h"
#include "profiles_embedded.h"

namespace tvac::profiles {
namespace {

constexpr std::string_view kFormat = "tvac-profile/1";
constexpr std::string_view kBuiltinPrefix = "builtin:";

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The ranges of a profile's numbers (docs/formats.md).
constexpr Range kTemperatureRate{0.0, 1000.0, "°C/min", true};
constexpr Range kPressureRate{0.0, 1000.0, "kPa/min", true};
constexpr Range kBand{0.0, 100.0, "°C", true};
constexpr Range kStart{0.0, 7.0 * 86400.0, "s"};
constexpr Range kHeatPower{-100.0, 100.0, "W"};

}  // namespace

ChamberCapability parseChamberCapability(const toml::Table& t) {
  t.rejectUnknownKeys({"min_temperature_c", "max_temperature_c", "min_pressure_kpa",
                       "max_pressure_kpa", "max_temperature_rate_c_per_min",
                       "max_pressure_rate_kpa_per_min"});
  ChamberCapability c;
  c.min_temperature_c =
      t.optionalNumber("min_temperature_c", ranges::kTemperatureC).value_or(c.min_temperature_c);
  c.max_temperature_c =
      t.optionalNumber("max_temperature_c", ranges::kTemperatureC).value_or(c.max_temperature_c);
  c.min_pressure_kpa =
      t.optionalNumber("min_pressure_kpa", ranges::kPressureKpa).value_or(c.min_pressure_kpa);
  c.max_pressure_kpa =
      t.optionalNumber("max_pressure_kpa", ranges::kPressureKpa).value_or(c.max_pressure_kpa);
  c.max_temperature_rate_c_per_min =
      t.optionalNumber("max_temperature_rate_c_per_min", kTemperatureRate)
          .value_or(c.max_temperature_rate_c_per_min);
  c.max_pressure_rate_kpa_per_min = t.optionalNumber("max_pressure_rate_kpa_per_min", kPressureRate)
                                        .value_or(c.max_pressure_rate_kpa_per_min);
  if (!(c.min_temperature_c < c.max_temperature_c)) {
    t.fail("min_temperature_c", "must be below max_temperature_c");
  }
  if (!(c.min_pressure_kpa >= 0.0 && c.min_pressure_kpa < c.max_pressure_kpa)) {
    t.fail("min_pressure_kpa", "must be at least 0 and below max_pressure_kpa");
  }
  return c;
}

std::string outsideChamber(const Profile& p, const ChamberCapability& c) {
  auto out = [](double v, double lo, double hi) { return !(v >= lo && v <= hi); };
  auto range = [](double lo, double hi, const char* unit) {
    return "[" + num(lo) + ", " + num(hi) + "] " + unit;
  };
  if (out(p.start_temperature_c, c.min_temperature_c, c.max_temperature_c))
    return "starts at " + num(p.start_temperature_c) + " °C, outside " +
           range(c.min_temperature_c, c.max_temperature_c, "°C");
  if (out(p.start_pressure_kpa, c.min_pressure_kpa, c.max_pressure_kpa))
    return "starts at " + num(p.start_pressure_kpa) + " kPa, outside " +
           range(c.min_pressure_kpa, c.max_pressure_kpa, "kPa");
  for (const auto& s : p.segments) {
    const std::string where =
        "segment '" + s.name + "'" + (s.line > 0 ? " (line " + std::to_string(s.line) + ")" : "");
    if (out(s.temperature_c, c.min_temperature_c, c.max_temperature_c))
      return where + " asks " + num(s.temperature_c) + " °C, outside " +
             range(c.min_temperature_c, c.max_temperature_c, "°C");
    if (out(s.pressure_kpa, c.min_pressure_kpa, c.max_pressure_kpa))
      return where + " asks " + num(s.pressure_kpa) + " kPa, outside " +
             range(c.min_pressure_kpa, c.max_pressure_kpa, "kPa");
  }
  return "";
}

namespace {

SegmentKind parseKind(const toml::Table& t) {
  const auto type = t.string("type");
  if (type == "ramp") return SegmentKind::kRamp;
  if (type == "soak") return SegmentKind::kSoak;
  if (type == "guaranteed_soak") return SegmentKind::kGuaranteedSoak;
  if (type == "hold") return SegmentKind::kHold;
  t.fail("type",
         "unknown segment type '" + type + "'; use one of: ramp, soak, guaranteed_soak, hold");
}

Segment parseSegment(const toml::Table& t, double prev_t_c, double prev_p_kpa,
                     const ChamberCapability& chamber) {
  Segment s;
  s.kind = parseKind(t);
  s.line = t.line();
  s.name = t.optionalString("name").value_or(segmentKindName(s.kind));
  s.temperature_c = prev_t_c;
  s.pressure_kpa = prev_p_kpa;
  switch (s.kind) {
    case SegmentKind::kRamp: {
      t.rejectUnknownKeys({"type", "name", "temperature_c", "pressure_kpa", "duration_s",
                           "temperature_rate_c_per_min", "pressure_rate_kpa_per_min"});
      s.temperature_c = t.optionalNumber("temperature_c", ranges::kTemperatureC).value_or(prev_t_c);
      s.pressure_kpa = t.optionalNumber("pressure_kpa", ranges::kPressureKpa).value_or(prev_p_kpa);
      const double dt_c = std::abs(s.temperature_c - prev_t_c);
      const double dp_kpa = std::abs(s.pressure_kpa - prev_p_kpa);
      if (dt_c == 0.0 && dp_kpa == 0.0) {
        t.fail("", "this ramp changes neither temperature_c nor pressure_kpa; use a soak");
      }
      const bool by_time = t.has("duration_s");
      const bool by_rate =
          t.has("temperature_rate_c_per_min") || t.has("pressure_rate_kpa_per_min");
      if (by_time == by_rate) {
        t.fail("duration_s",
               "a ramp takes either duration_s or a rate (temperature_rate_c_per_min, "
               "pressure_rate_kpa_per_min), not both and not neither");
      }
      if (by_time) {
        s.duration_s = t.number("duration_s", ranges::kDurationS);
      } else {
        if (t.has("temperature_rate_c_per_min")) {
          const double r = t.number("temperature_rate_c_per_min", kTemperatureRate);
          s.duration_s = std::max(s.duration_s, dt_c / r * 60.0);
        } else if (dt_c > 0.0) {
          t.fail("temperature_rate_c_per_min",
                 "is needed: this ramp changes the temperature but gives only a pressure rate");
        }
        if (t.has("pressure_rate_kpa_per_min")) {
          const double r = t.number("pressure_rate_kpa_per_min", kPressureRate);
          s.duration_s = std::max(s.duration_s, dp_kpa / r * 60.0);
        } else if (dp_kpa > 0.0) {
          t.fail("pressure_rate_kpa_per_min",
                 "is needed: this ramp changes the pressure but gives only a temperature rate");
        }
      }
      const double rate_t = dt_c / s.duration_s * 60.0;
      const double rate_p = dp_kpa / s.duration_s * 60.0;
      if (rate_t > chamber.max_temperature_rate_c_per_min * (1 + 1e-12)) {
        t.fail(by_time ? "duration_s" : "temperature_rate_c_per_min",
               "asks " + num(rate_t) + " °C/min; the chamber manages at most " +
                   num(chamber.max_temperature_rate_c_per_min) +
                   " °C/min (lengthen the ramp or raise [chamber].max_temperature_rate_c_per_min)");
      }
      if (rate_p > chamber.max_pressure_rate_kpa_per_min * (1 + 1e-12)) {
        t.fail(by_time ? "duration_s" : "pressure_rate_kpa_per_min",
               "asks " + num(rate_p) + " kPa/min; the chamber manages at most " +
                   num(chamber.max_pressure_rate_kpa_per_min) +
                   " kPa/min (lengthen the ramp or raise [chamber].max_pressure_rate_kpa_per_min)");
      }
      break;
    }
    case SegmentKind::kSoak:
      t.rejectUnknownKeys({"type", "name", "duration_s"});
      s.duration_s = t.number("duration_s", ranges::kDurationS);
      break;
    case SegmentKind::kGuaranteedSoak:
      t.rejectUnknownKeys({"type", "name", "duration_s", "band_c"});
      s.duration_s = t.number("duration_s", ranges::kDurationS);
      s.band_c = t.number("band_c", kBand);
      break;
    case SegmentKind::kHold:
      t.rejectUnknownKeys({"type", "name"});
      break;
  }
  auto checkRange = [&](std::string_view key, double v, double lo, double hi, const char* unit) {
    if (v < lo || v > hi) {
      t.fail(key, num(v) + " " + unit + " is outside the chamber's range [" + num(lo) + ", " +
                      num(hi) + "] " + unit);
    }
  };
  checkRange("temperature_c", s.temperature_c, chamber.min_temperature_c, chamber.max_temperature_c,
             "°C");
  checkRange("pressure_kpa", s.pressure_kpa, chamber.min_pressure_kpa, chamber.max_pressure_kpa,
             "kPa");
  return s;
}

Disturbance parseDisturbance(const toml::Table& t) {
  Disturbance d;
  d.line = t.line();
  const auto type = t.string("type");
  if (type == "heater_power") {
    d.kind = DisturbanceKind::kHeaterPower;
    t.rejectUnknownKeys({"type", "start_s", "duration_s", "power_w"});
  } else if (type == "heat_load") {
    d.kind = DisturbanceKind::kHeatLoad;
    t.rejectUnknownKeys({"type", "node", "start_s", "duration_s", "power_w"});
    d.node = t.string("node");
  } else {
    t.fail("type", "unknown disturbance type '" + type + "'; use heater_power or heat_load");
  }
  d.start_s = t.number("start_s", kStart);
  d.duration_s = t.number("duration_s", ranges::kDurationS);
  d.power_w = t.number("power_w", kHeatPower);
  if (d.kind == DisturbanceKind::kHeaterPower && d.power_w < 0.0) {
    t.fail("power_w", "a heater cannot draw negative power");
  }
  return d;
}

}  // namespace

Profile parseProfile(std::string_view text, const std::string& file) {
  const auto doc = toml::Document::fromString(text, file);
  const auto root = doc.root();
  root.rejectUnknownKeys({"format", "profile", "chamber", "segment", "disturbance"});
  if (auto f = root.optionalString("format"); f && *f != kFormat) {
    root.fail("format",
              "unsupported format '" + *f + "'; this version reads '" + std::string(kFormat) + "'");
  }
  Profile p;
  const auto head = root.table("profile");
  head.rejectUnknownKeys({"name", "description", "start_temperature_c", "start_pressure_kpa"});
  p.name = head.string("name");
  p.description = head.optionalString("description").value_or("");
  p.start_temperature_c = head.number("start_temperature_c", ranges::kTemperatureC);
  p.start_pressure_kpa = head.number("start_pressure_kpa", ranges::kPressureKpa);
  if (auto chamber = root.optionalTable("chamber")) p.chamber = parseChamberCapability(*chamber);
  const auto& c = p.chamber;
  if (p.start_temperature_c < c.min_temperature_c || p.start_temperature_c > c.max_temperature_c) {
    head.fail("start_temperature_c", "is outside the chamber's temperature range");
  }
  if (p.start_pressure_kpa < c.min_pressure_kpa || p.start_pressure_kpa > c.max_pressure_kpa) {
    head.fail("start_pressure_kpa", "is outside the chamber's pressure range");
  }

  const auto segments = root.tableArray("segment");
  if (segments.empty()) root.fail("segment", "a profile needs at least one [[segment]]");
  double t_c = p.start_temperature_c;
  double p_kpa = p.start_pressure_kpa;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    p.segments.push_back(parseSegment(segments[i], t_c, p_kpa, c));
    if (p.segments.back().kind == SegmentKind::kHold && i + 1 != segments.size()) {
      segments[i].fail("type", "a hold waits for the operator and must be the last segment");
    }
    t_c = p.segments.back().temperature_c;
    p_kpa = p.segments.back().pressure_kpa;
  }
  for (const auto& t : root.tableArray("disturbance"))
    p.disturbances.push_back(parseDisturbance(t));
  return p;
}

std::string profileText(const std::string& spec) {
  return readSpec(spec, {embedded::profiles::find, embedded::profiles::names, "profile"});
}

Profile loadProfile(const std::string& spec) { return parseProfile(profileText(spec), spec); }

std::vector<std::string> builtinProfiles() {
  std::vector<std::string> out;
  for (auto n : embedded::profiles::names())
    out.push_back(std::string(kBuiltinPrefix) + std::string(n));
  return out;
}

}  // namespace tvac::profiles
