#include "bench/safety.h"

#include <cmath>

#include "common/check.h"
#include "common/number_text.h"

namespace tvac::bench {
namespace {

// The stream a safety quantity needs fresh, by its name in the quantity table.
Role sourceRole(std::string_view source) {
  for (const Role r : kRoles)
    if (roleName(r) == source) return r;
  TVAC_CHECK(false, "safety quantity source '" + std::string(source) + "' is no role");
  return Role::kChamber;
}

}  // namespace

double SafetyMonitor::airRate(const SafetyInputs& in) {
  double rate = std::numeric_limits<double>::quiet_NaN();
  if (std::isfinite(prev_air_c_) && in.air_t_s > prev_air_t_s_)
    rate = (in.air_c - prev_air_c_) / (in.air_t_s - prev_air_t_s_) * 60.0;
  if (in.air_t_s > prev_air_t_s_) {
    prev_air_c_ = in.air_c;
    prev_air_t_s_ = in.air_t_s;
  }
  return rate;
}

SafetyMonitor::Verdict SafetyMonitor::check(const SafetyInputs& in, const Freshness& fresh,
                                            double t_s) {
  Verdict v;
  const double rate = airRate(in);
  for (const auto& l : limits_) {
    std::vector<double> values;
    switch (l.kind) {
      case campaign::SafetyKind::kAir:
        values = {in.air_c};
        break;
      case campaign::SafetyKind::kPressure:
        values = {in.pressure_kpa};
        break;
      case campaign::SafetyKind::kReference:
        values = {in.reference_c};
        break;
      case campaign::SafetyKind::kAirRate:
        values = {std::abs(rate)};
        break;
      case campaign::SafetyKind::kPayload:
        if (in.have_payload) values.assign(in.payload_c, in.payload_c + 4);
        break;
      case campaign::SafetyKind::kLinkSilent:
        values = {t_s - fresh.last(sourceRole(l.device))};
        break;
    }
    const auto* quantity = campaign::findSafetyQuantity(l.quantity);
    TVAC_CHECK(quantity != nullptr, "safety quantity '" + l.quantity + "' is not in the table");
    bool bad = false;
    std::string what;
    // A quantity with no fresh value cannot be judged: past its bound it counts as crossed.
    if (!quantity->source.empty()) {
      const Role source = sourceRole(quantity->source);
      if (fresh.stale(source)) {
        bad = true;
        what = "no fresh " + roleText(source) + " reading for " +
               fixedText(t_s - fresh.last(source), 1) + " s";
      }
    }
    for (double x : values) {
      if (bad || !std::isfinite(x)) continue;
      if ((l.min && x < *l.min) || (l.max && x > *l.max)) {
        bad = true;
        what = std::to_string(x);
      }
    }
    bool& tripped = tripped_[&l];
    if (bad && !tripped) {
      tripped = true;
      v.alarms.push_back("safety limit " + l.describe() + " crossed: " + what);
      if (l.action == campaign::SafetyAction::kAbort && v.abort.empty())
        v.abort = "safety limit " + l.describe() + " crossed (" + what + ")";
    }
    if (!bad && tripped) {
      tripped = false;
      v.alarms.push_back("safety limit " + l.describe() + " clear again");
    }
    if (bad && l.action == campaign::SafetyAction::kPause) v.pause = true;
  }
  return v;
}

}  // namespace tvac::bench
