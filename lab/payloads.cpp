#include "lab/payloads.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace tvac::lab {

std::string jsonString(const std::string& s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '"';
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
  return out;
}

std::string jsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

namespace {

/// One JSON object, written as it goes.
class Object {
 public:
  Object& num(const char* key, double v) { return raw(key, jsonNumber(v)); }
  Object& integer(const char* key, long long v) { return raw(key, std::to_string(v)); }
  Object& str(const char* key, const std::string& v) { return raw(key, jsonString(v)); }
  Object& boolean(const char* key, bool v) { return raw(key, v ? "true" : "false"); }
  Object& raw(const char* key, const std::string& json) {
    out_ += out_.size() > 1 ? "," : "";
    out_ += '"';
    out_ += key;
    out_ += "\":";
    out_ += json;
    return *this;
  }
  std::string done() { return out_ + "}"; }

 private:
  std::string out_ = "{";
};

}  // namespace

std::string statusJson(const std::string& bench, const StatusInfo& s) {
  Object o;
  o.str("bench", bench).str("state", s.state);
  if (!s.campaign.empty()) o.str("campaign", s.campaign);
  if (!s.payload_serial.empty()) o.str("payload_serial", s.payload_serial);
  if (s.test_index >= 0) o.integer("test_index", s.test_index).str("test", s.test);
  if (s.test_count > 0) o.integer("test_count", s.test_count);
  if (s.tests_done >= 0) o.integer("tests_done", s.tests_done);
  if (!s.segment.empty()) o.str("segment", s.segment);
  if (!s.run_uuid.empty()) o.str("run", s.run_uuid);
  if (!s.campaign_verdict.empty()) o.str("campaign_verdict", s.campaign_verdict);
  if (s.tests_passed >= 0) o.integer("tests_passed", s.tests_passed);
  return o.done();
}

std::string sampleJson(const record::Sample& s, const std::string& segment_name,
                       const std::string& primary_label,
                       const std::vector<std::pair<std::string, double>>& companions) {
  Object o;
  o.num("t_s", s.t_s).str("segment", segment_name).integer("payload_seq", s.payload_seq);
  std::string nodes = "[";
  for (int i = 0; i < 4; ++i) nodes += (i ? "," : "") + jsonNumber(s.node_c[i]);
  o.raw("node_c", nodes + "]");
  o.num("heater_w", s.heater_w).integer("status", s.status);
  o.num("reference_c", s.reference_c).num("pressure_kpa", s.pressure_kpa).num("air_c", s.air_c);
  o.num("air_setpoint_c", s.air_setpoint_c).num("pressure_setpoint_kpa", s.pressure_setpoint_kpa);
  o.num("estimate_c", s.estimate_c).num("estimate_sd_c", s.estimate_sd_c);
  Object est;
  est.num(primary_label.c_str(), s.estimate_c);
  for (const auto& [label, v] : companions) est.num(label.c_str(), v);
  o.raw("estimates", est.done());
  return o.done();
}

std::string eventJson(int test_index, double t_s, const std::string& kind,
                      const std::string& message) {
  return Object()
      .integer("test_index", test_index)
      .num("t_s", t_s)
      .str("kind", kind)
      .str("message", message)
      .done();
}

std::string progressJson(const ProgressInfo& p) {
  return Object()
      .integer("test_index", p.test_index)
      .str("test", p.test)
      .str("segment", p.segment)
      .str("state", p.state)
      .num("elapsed_s", p.elapsed_s)
      .num("remaining_s", p.remaining_s)
      .num("reference_c", p.reference_c)
      .num("estimate_c", p.estimate_c)
      .num("rmse_c", p.rmse_c)
      .integer("samples", static_cast<long long>(p.samples))
      .done();
}

std::string verdictJson(const VerdictInfo& v) {
  std::string limits = "[";
  for (std::size_t i = 0; i < v.limits.size(); ++i) {
    limits += (i ? "," : "") + Object()
                                   .str("description", v.limits[i].description)
                                   .num("value", v.limits[i].value)
                                   .boolean("passed", v.limits[i].passed)
                                   .done();
  }
  return Object()
      .str("run", v.run_uuid)
      .integer("test_index", v.test_index)
      .str("test", v.test)
      .str("state", v.state)
      .str("reason", v.reason)
      .integer("samples", static_cast<long long>(v.samples))
      .num("rmse_c", v.rmse_c)
      .num("settled_rmse_c", v.settled_rmse_c)
      .raw("limits", limits + "]")
      .done();
}

}  // namespace tvac::lab
