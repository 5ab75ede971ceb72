#pragma once
/// The chamber's safe state (docs/campaign.md, "The safe state"): written in its controller's
/// order (drivers::Chamber::enterSafeState), read back, and judged; a chamber that does not
/// confirm it (it does not answer, refuses while it warms up after a power cycle, reads back
/// another set point or a loop not under control) is tried again with a growing back-off for as
/// long as the campaign allows ([safe_state] retry_s), or until the operator gives up.

#include <atomic>
#include <functional>
#include <string>

#include "bench/clock.h"
#include "bench/link.h"
#include "campaign/campaign.h"

namespace tvac::bench {

struct SafeStateResult {
  bool confirmed = false;
  int tries = 0;
  std::string readback;  ///< what the chamber read back last ("" if it never answered)
};

class SafeState {
 public:
  using Event = std::function<void(const std::string& kind, const std::string& message)>;
  /// `now` reads bench time; `give_up` (may be null) ends the retries early.
  SafeState(const campaign::Campaign& c, Link& chamber, drivers::Chamber& device, Clock& clock,
            std::function<double()> now, const std::atomic<bool>* give_up, Event event);

  /// Writes the safe state for `why` and retries until it is confirmed or the retry time is up.
  SafeStateResult enter(const std::string& why);

 private:
  /// One try: "" when confirmed, else what went wrong; `readback` gets what was read back.
  std::string attempt(std::string& readback);

  const campaign::Campaign& c_;
  Link& link_;
  drivers::Chamber& device_;
  Clock& clock_;
  std::function<double()> now_;
  const std::atomic<bool>* give_up_;
  Event event_;
};

}  // namespace tvac::bench
