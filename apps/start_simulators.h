#pragma once
/// The instrument simulators of a campaign, served from a thread of this process on real
/// pseudo-terminals in a private folder ($TMPDIR/tvac-bench-sim-XXXXXX, removed again when they
/// are released, and by a watcher process the moment this one dies however it dies, kill -9
/// included; the next bench removes any a watcher missed): `run --simulate` and the GUI's
/// "simulate" switch. Each instrument is simulated as the driver the campaign names. The
/// simulated payload is tvac-sim's default (Table 3 off by up to 20 %, drawn from the seed)
/// whatever model the campaign's estimator uses.

#include <cstdint>

#include "bench/simulators.h"
#include "campaign/campaign.h"

namespace tvac::apps {

/// A bench::StartSimulators; throws std::invalid_argument for a driver with no simulator and
/// std::runtime_error if the folder or a pty cannot be made.
bench::Simulators startSimulators(const campaign::Campaign& c, const bench::SimulatorTiming& timing,
                                  std::uint64_t seed);

}  // namespace tvac::apps
