#include <stdexcept>

#include "sim/device.h"
#include "sim/server.h"

namespace tvac::sim {

// Every simulator, by the driver it stands in for: a new instrument's simulator is one row.
const std::vector<SimInfo>& registeredSimulators() {
  static const std::vector<SimInfo> kSims = {
      {"watlow-f4t", "chamber", &makeF4tSim},       {"espec", "chamber", &makeEspecSim},
      {"pfeiffer-tpg", "gauge", &makeTpgSim},       {"fluke-1529", "reference", &makeFluke1529Sim},
      {"tvac-payload", "payload", &makePayloadSim},
  };
  return kSims;
}

const SimInfo& findSimulator(const std::string& driver, const std::string& device) {
  std::string known;
  for (const auto& s : registeredSimulators()) {
    if (s.device != device) continue;
    if (s.driver == driver) return s;
    known += (known.empty() ? "" : ", ") + s.driver;
  }
  throw std::invalid_argument("no simulated " + device + " for the driver '" + driver +
                              "'; simulated: " + known);
}

}  // namespace tvac::sim
