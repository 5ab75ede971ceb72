#pragma once
/// The campaign's safety limits, watched every tick (docs/campaign.md, [[safety]]): a limit whose
/// quantity's stream is stale counts as crossed, never judged on an old value; crossing raises an
/// alarm once (and its clearing once), and the limit's action (warn, pause, abort) follows.

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "bench/freshness.h"
#include "campaign/limits.h"

namespace tvac::bench {

/// The values the limits watch, as the tick knows them (NaN where nothing is known).
struct SafetyInputs {
  double air_c, air_t_s, pressure_kpa, reference_c;
  bool have_payload = false;
  double payload_c[4] = {0, 0, 0, 0};
};

class SafetyMonitor {
 public:
  explicit SafetyMonitor(const std::vector<campaign::SafetyLimit>& limits) : limits_(limits) {}

  struct Verdict {
    std::string abort;                ///< why to abort, or ""
    bool pause = false;               ///< a limit with action pause is crossed now
    std::vector<std::string> alarms;  ///< crossings and clearings, for the record's events
  };
  Verdict check(const SafetyInputs& in, const Freshness& fresh, double t_s);

 private:
  double airRate(const SafetyInputs& in);  // °C/min from the last two air readings, NaN at first
  const std::vector<campaign::SafetyLimit>& limits_;
  std::map<const campaign::SafetyLimit*, bool> tripped_;
  double prev_air_c_ = std::numeric_limits<double>::quiet_NaN(), prev_air_t_s_ = 0.0;
};

}  // namespace tvac::bench
