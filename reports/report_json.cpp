#include "reports/report_json.h"

#include <nlohmann/json.hpp>

namespace tvac::reports {
namespace {

using nlohmann::ordered_json;

ordered_json number(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(); }

// Every metric the table shows, "count" first (as tvac-report/1 has always had it).
ordered_json metrics(const estimator::ErrorMetrics& m) {
  ordered_json o = {{"count", m.count}};
  for (const auto& def : estimator::metricTable()) {
    if (def.shown && def.name != "count") o[std::string(def.name)] = number(def.value(m));
  }
  return o;
}

ordered_json pair(const estimator::ErrorMetrics& raw, const estimator::ErrorMetrics& estimate) {
  return {{"raw", metrics(raw)}, {"estimate", metrics(estimate)}};
}

ordered_json campaign(const RunHeader& h) {
  return {{"name", h.campaign},
          {"operator", h.operator_name},
          {"payload_serial", h.payload_serial},
          {"chamber", h.chamber},
          {"notes", h.notes}};
}

ordered_json optional(const std::optional<double>& v) {
  return v ? ordered_json(*v) : ordered_json();
}

ordered_json comparison(const TestReport& r) {
  ordered_json rows = ordered_json::array();
  for (const auto& c : r.comparison) {
    rows.push_back({{"estimator", c.estimator},
                    {"mode", c.mode},
                    {"whole", metrics(c.whole)},
                    {"settled", metrics(c.settled)}});
  }
  return {{"estimators", rows}, {"note", r.comparison_note}};
}

}  // namespace

std::string toJson(const TestReport& r) {
  const auto& h = r.header;
  ordered_json gain = ordered_json::array();
  for (Eigen::Index i = 0; i < h.estimator.gain_w_per_k_s.size(); ++i)
    gain.push_back(number(h.estimator.gain_w_per_k_s[i]));
  ordered_json limits = ordered_json::array();
  for (const auto& l : r.limits) {
    limits.push_back({{"metric", l.limit.metric},
                      {"scope", l.limit.scope},
                      {"segment", l.limit.segment},
                      {"min", optional(l.limit.min)},
                      {"max", optional(l.limit.max)},
                      {"value", number(l.value)},
                      {"passed", l.passed},
                      {"description", l.limit.describe()}});
  }
  ordered_json segments = ordered_json::array();
  for (const auto& s : r.segments) {
    segments.push_back({{"index", s.index},
                        {"name", s.name},
                        {"raw", metrics(s.raw)},
                        {"estimate", metrics(s.estimate)}});
  }
  ordered_json events = ordered_json::array();
  for (const auto& e : r.events) {
    events.push_back({{"t_s", number(e.t_s)}, {"kind", e.kind}, {"message", e.message}});
  }
  ordered_json j = {
      {"format", "tvac-report/1"},
      {"error_definition", "e = T4_ref - value"},
      {"campaign", campaign(h)},
      {"run",
       {{"id", h.run_id},
        {"uuid", h.run_uuid},
        {"bench", h.bench},
        {"record", h.record},
        {"test_index", h.test_index},
        {"test_count", h.test_count},
        {"test", h.test_name},
        {"profile_spec", h.profile_spec},
        {"state", h.state},
        {"reason", h.reason},
        {"counts", h.counts},
        {"started_utc", h.started_utc},
        {"ended_utc", h.ended_utc},
        {"software_version", h.software_version},
        {"config_sha256", h.config_sha256},
        {"model_sha256", h.model_sha256},
        {"profile_sha256", h.profile_sha256},
        {"model", h.model_name},
        {"estimator",
         {{"name", h.estimator.name},
          {"gain_w_per_k_s", gain},
          {"initial",
           h.estimator.initial == estimator::InitialState::kZero ? "zero" : "measured"}}},
        {"settle_s", number(h.settle_s)}}},
      {"samples",
       {{"count", r.samples},
        {"with_reference", r.with_reference},
        {"first_t_s", number(r.first_t_s)},
        {"last_t_s", number(r.last_t_s)}}},
      {"verdict",
       {{"result", verdictName(r.verdict)}, {"reason", r.verdict_reason}, {"limits", limits}}},
      {"metrics",
       {{"whole", pair(r.raw_whole, r.estimate_whole)},
        {"settled", pair(r.raw_settled, r.estimate_settled)},
        {"segments", segments}}},
      {"recorded_metrics", r.recorded_metrics},
      {"limits_source", r.limits_source},
      {"comparison", comparison(r)},
      {"events", events}};
  return j.dump(2) + "\n";
}

std::string toJson(const CampaignSummary& s) {
  ordered_json tests = ordered_json::array();
  for (const auto& t : s.tests) {
    tests.push_back({{"run_id", t.run_id},
                     {"test_index", t.test_index},
                     {"test", t.test_name},
                     {"state", t.state},
                     {"verdict", verdictName(t.verdict)},
                     {"raw", metrics(t.raw)},
                     {"estimate", metrics(t.estimate)}});
  }
  ordered_json j = {{"format", "tvac-campaign-report/1"},
                    {"error_definition", "e = T4_ref - value"},
                    {"campaign", campaign(s.header)},
                    {"record", s.header.record},
                    {"software_version", s.header.software_version},
                    {"tests_in_campaign", s.tests_in_campaign},
                    {"verdict", verdictName(s.verdict)},
                    {"tests", tests},
                    {"average", pair(s.raw_average, s.estimate_average)}};
  return j.dump(2) + "\n";
}

}  // namespace tvac::reports
