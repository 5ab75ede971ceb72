#pragma once
/// A campaign's limits (docs/campaign.md): acceptance limits on the estimate's error metrics,
/// judged as a test ends, and safety limits on what the instruments read, watched every tick;
/// and the judging of acceptance limits, shared by the live run and the reports.

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/metrics.h"
#include "profiles/chamber_profile.h"

namespace tvac::campaign {

/// An acceptance limit on the estimate's error metrics.
struct AcceptanceLimit {
  /// The estimator it judges: "" for the primary ([estimator]), else a companion's label.
  std::string estimator;
  std::string metric;   ///< a metric of estimator::metricTable() that limits may use
  std::string scope;    ///< whole, settled, or segment
  std::string segment;  ///< for scope = segment: the segment's name
  std::optional<double> min, max;
  int line = 0;
  std::string describe() const;  ///< "RMSE (whole test) <= 20"
};

enum class SafetyAction { kWarn, kPause, kAbort };
const char* safetyActionName(SafetyAction a);

/// What a safety limit may watch (docs/campaign.md, [[safety]]): one row each, read by the
/// campaign parser (names, messages) and the sequencer (the stream a value comes from; a switch
/// on `kind` takes the value, so a new row without its value does not compile quietly).
enum class SafetyKind { kAir, kPayload, kPressure, kReference, kAirRate, kLinkSilent };
struct SafetyQuantity {
  std::string_view name;  ///< "air_c"
  SafetyKind kind;
  std::string_view source;  ///< the instrument whose fresh reading it needs; "" for link_silent_s
  bool needs_device;        ///< link_silent_s: which instrument's link
  std::string_view help;
};
const std::vector<SafetyQuantity>& safetyQuantities();
const SafetyQuantity* findSafetyQuantity(std::string_view name);

/// A safety limit watched every tick.
struct SafetyLimit {
  std::string quantity;  ///< a name of safetyQuantities()
  SafetyKind kind = SafetyKind::kAir;
  std::string device;  ///< link_silent_s: chamber, gauge, reference or payload
  std::optional<double> min, max;
  SafetyAction action = SafetyAction::kAbort;
  int line = 0;
  std::string describe() const;
};

struct LimitResult {
  AcceptanceLimit limit;
  double value = 0.0;
  bool passed = false;
};

/// Checks a test's metrics against the acceptance limits: the primary estimate's, or, for a limit
/// that names a companion, that companion's (a companion without metrics fails its limits).
std::vector<LimitResult> evaluateLimits(
    const std::vector<AcceptanceLimit>& limits, const profiles::Profile& profile,
    const estimator::TestMetrics& estimate,
    const std::map<std::string, estimator::TestMetrics>& companions = {});

}  // namespace tvac::campaign
