#include "campaign/limits.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace tvac::campaign {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

double metricValue(const AcceptanceLimit& l, const estimator::ErrorMetrics& m) {
  const auto* def = estimator::findMetric(l.metric);
  return def ? def->value(m) : kNaN;  // the campaign parser admits only the table's names
}

}  // namespace

std::string AcceptanceLimit::describe() const {
  std::string s = (estimator.empty() ? "" : estimator + ": ") + metric + " (" +
                  (scope == "segment" ? "segment '" + segment + "'" : scope) + ")";
  if (min) s += " >= " + num(*min);
  if (min && max) s += " and";
  if (max) s += " <= " + num(*max);
  return s;
}

const std::vector<SafetyQuantity>& safetyQuantities() {
  static const std::vector<SafetyQuantity> kQuantities = {
      {"air_c", SafetyKind::kAir, "chamber", false, "the chamber's air, °C"},
      {"payload_c", SafetyKind::kPayload, "payload", false, "every payload node, °C"},
      {"pressure_kpa", SafetyKind::kPressure, "gauge", false, "the gauge's pressure, kPa"},
      {"reference_c", SafetyKind::kReference, "reference", false, "the reference thermometer, °C"},
      {"air_rate_c_per_min", SafetyKind::kAirRate, "chamber", false,
       "the air's rate of change, magnitude, °C/min"},
      {"link_silent_s", SafetyKind::kLinkSilent, "", true,
       "seconds since the device's last good reading"},
  };
  return kQuantities;
}

const SafetyQuantity* findSafetyQuantity(std::string_view name) {
  for (const auto& q : safetyQuantities())
    if (q.name == name) return &q;
  return nullptr;
}

const char* safetyActionName(SafetyAction a) {
  switch (a) {
    case SafetyAction::kWarn:
      return "warn";
    case SafetyAction::kPause:
      return "pause";
    case SafetyAction::kAbort:
      return "abort";
  }
  return "?";
}

std::string SafetyLimit::describe() const {
  std::string s = quantity + (device.empty() ? "" : " of " + device);
  if (min) s += " >= " + num(*min);
  if (max) s += " <= " + num(*max);
  return s + " (" + safetyActionName(action) + ")";
}

std::vector<LimitResult> evaluateLimits(
    const std::vector<AcceptanceLimit>& limits, const profiles::Profile& profile,
    const estimator::TestMetrics& primary,
    const std::map<std::string, estimator::TestMetrics>& companions) {
  std::vector<LimitResult> out;
  const estimator::TestMetrics absent;
  for (const auto& l : limits) {
    LimitResult r;
    r.limit = l;
    const estimator::TestMetrics* judged = &primary;
    if (!l.estimator.empty()) {
      const auto it = companions.find(l.estimator);
      judged = it == companions.end() ? &absent : &it->second;
    }
    const estimator::TestMetrics& est = *judged;
    const estimator::ErrorMetrics* m = &est.whole;
    estimator::ErrorMetrics none;
    if (l.scope == "settled") m = &est.settled;
    if (l.scope == "segment") {
      m = &none;
      for (std::size_t i = 0; i < profile.segments.size(); ++i) {
        if (profile.segments[i].name != l.segment) continue;
        if (auto it = est.per_segment.find(static_cast<int>(i)); it != est.per_segment.end()) {
          m = &it->second;
        }
      }
    }
    r.value = metricValue(l, *m);
    r.passed =
        std::isfinite(r.value) && (!l.min || r.value >= *l.min) && (!l.max || r.value <= *l.max);
    out.push_back(r);
  }
  return out;
}

}  // namespace tvac::campaign
