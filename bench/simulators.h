#pragma once
/// Simulated instruments for a campaign, as a program starts them: the bench itself never starts
/// any (it does not link the simulators); a program that offers --simulate passes a
/// StartSimulators (apps/simulators.h) and the bench points every instrument at their links.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace tvac::bench {

struct Campaign;

struct Simulators {
  std::string dir;                ///< a link per role: <dir>/chamber, <dir>/gauge, ...
  std::shared_ptr<void> running;  ///< they serve until this is released
};

/// Starts the campaign's instruments simulated, at `speed` simulated seconds per real second.
using StartSimulators =
    std::function<Simulators(const Campaign& campaign, double speed, std::uint64_t seed)>;

}  // namespace tvac::bench
