#pragma once
/// The instrument simulators of a campaign, served from a thread of this process on real
/// pseudo-terminals in a private folder ($TMPDIR/tvac-bench-sim-XXXXXX, removed again when this
/// object goes, and by the next bench if this one was killed): `run --simulate`
/// and the GUI's "simulate" switch point every instrument at <dir()>/<role>. The simulated payload
/// is tvac-sim's default (Table 3 off by up to 20 %, drawn from the seed) whatever model the
/// campaign's estimator uses.

#include <cstdint>
#include <memory>
#include <string>

#include "bench/campaign.h"

namespace tvac::sim {
class BackgroundSim;
}

namespace tvac::bench {

class EmbeddedSim {
 public:
  /// `speed`: simulated seconds per real second.
  EmbeddedSim(const Campaign& c, double speed, std::uint64_t seed);
  ~EmbeddedSim();
  EmbeddedSim(const EmbeddedSim&) = delete;
  EmbeddedSim& operator=(const EmbeddedSim&) = delete;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::unique_ptr<sim::BackgroundSim> sim_;
};

}  // namespace tvac::bench
