#pragma once
/// Simulated instruments for a campaign, as a program starts them: the bench itself never starts
/// any (it does not link the simulators); a program that offers --simulate passes a
/// StartSimulators (apps/start_simulators.h) and the bench points every instrument at their links.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace tvac::campaign {
struct Campaign;
}

namespace tvac::bench {

/// How the simulators' clock moves (DESIGN.md, "Time").
struct SimulatorTiming {
  /// Lockstep: simulated time moves only when the bench's clock does (Simulators::advance), as
  /// fast as the machine allows and reproducibly. Otherwise real time at `speed`.
  bool lockstep = true;
  /// Real time: simulated seconds per real second. Lockstep: at most that many (to watch a run;
  /// the record is the same), 0 for as fast as the machine allows.
  double speed = 0.0;
};

struct Simulators {
  std::string dir;                ///< a link per role: <dir>/chamber, <dir>/gauge, ...
  std::shared_ptr<void> running;  ///< they serve until this is released
  /// Lockstep only: moves simulated time to t_s and returns once the simulators have served it;
  /// throws std::runtime_error if they stopped. Empty in real time.
  std::function<void(double t_s)> advance;
};

/// Starts the campaign's instruments simulated.
using StartSimulators = std::function<Simulators(
    const campaign::Campaign& c, const SimulatorTiming& timing, std::uint64_t seed)>;

}  // namespace tvac::bench
