#include "common/event_kinds.h"

namespace tvac {

const std::vector<EventKind>& eventKinds() {
  static const std::vector<EventKind> kKinds = {
      {"start", EventStyle::kNone, "a test run begins"},
      {"identified", EventStyle::kNone, "an instrument identified itself"},
      {"precheck", EventStyle::kNone, "every instrument answers and reads plausibly"},
      {"segment", EventStyle::kSegment, "the profile enters a segment"},
      {"disturbance", EventStyle::kSegment,
       "a profile disturbance commanded to the payload (heater override, test load)"},
      {"alarm", EventStyle::kAlarm, "a safety limit crossed or clear again, a pause for safety"},
      {"operator", EventStyle::kOperator, "pause, resume or abort by the operator"},
      {"fault", EventStyle::kAlarm, "an instrument failed a request, frames missing"},
      {"link", EventStyle::kAlarm, "an instrument is back, or its driver restored its settings"},
      {"stale", EventStyle::kAlarm, "an instrument has had no fresh reading within its bound"},
      {"fresh", EventStyle::kAlarm, "a stale instrument reads fresh again"},
      {"estimator", EventStyle::kAlarm,
       "what the estimator detected: a stuck sensor, a heater that does not deliver, unknown "
       "heat"},
      {"suspect", EventStyle::kAlarm,
       "a reading dropped as implausible (a jump no chamber makes: a late or stray reply), or "
       "two readings after an upset that disagree"},
      {"uncommanded", EventStyle::kAlarm,
       "the chamber follows a set point the bench did not write (a controller profile, the "
       "panel), or the bench's again"},
      {"safe_state", EventStyle::kAlarm,
       "the safe state: why it was entered, then what the chamber reads back"},
      {"error", EventStyle::kAlarm,
       "the safe state could not be written or confirmed (each try, then SAFE STATE NOT "
       "CONFIRMED when the retries are over)"},
      {"lab", EventStyle::kNone,
       "the lab's broker or database lost or back (docs/lab.md): how long, what was dropped"},
      {"verdict", EventStyle::kNone, "an acceptance limit judged at the end"},
      {"end", EventStyle::kNone, "the profile is complete"},
  };
  return kKinds;
}

EventStyle eventStyle(std::string_view kind) {
  for (const auto& k : eventKinds()) {
    if (k.name == kind) return k.style;
  }
  return EventStyle::kNone;
}

}  // namespace tvac
