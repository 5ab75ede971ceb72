#pragma once
/// A test profile's disturbances, commanded to the payload when they are due (docs/profiles.md):
/// the heater held at a power the payload reports (HEAT, a known input) and heat on its test load
/// the payload does not report (LOAD, unknown heat). A command the payload does not take is tried
/// again on the next tick, three times in all; one whose time passed while the payload was away
/// is not sent late.

#include <functional>
#include <string>
#include <vector>

#include "bench/link.h"
#include "campaign/campaign.h"

namespace tvac::bench {

class Disturbances {
 public:
  using Event = std::function<void(const std::string& kind, const std::string& message)>;
  Disturbances(const campaign::Campaign& c, const profiles::Profile& profile, Link& payload,
               drivers::PayloadLink& device, Event event);

  /// At `t_s` seconds since the profile started: sends what is due (not while the payload is
  /// lost: it would not hear it).
  void tick(double t_s, bool payload_lost);

 private:
  enum class State { kWaiting, kSent, kDone };
  struct Entry {
    State state = State::kWaiting;
    int tries = 0;
  };
  /// The model node the payload driver's test load heats ("" if it has none).
  std::string testLoadNode() const;

  const campaign::Campaign& c_;
  const profiles::Profile& profile_;
  Link& link_;
  drivers::PayloadLink& device_;
  Event event_;
  std::vector<Entry> entries_;
};

}  // namespace tvac::bench
