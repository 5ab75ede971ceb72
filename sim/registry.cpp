#include <stdexcept>

#include "sim/device.h"
#include "sim/server.h"

namespace tvac::sim {

// Every simulator, by the driver it stands in for: a new instrument's simulator is one row.
const std::vector<SimInfo>& registeredSimulators() {
  static const std::vector<SimInfo> kSims = {
      {"watlow-f4t", "chamber", &makeF4tSim, "Watlow F4T, Modbus RTU", "f4t"},
      {"espec", "chamber", &makeEspecSim, "Espec P-300/SCP-220, ASCII", ""},
      {"pfeiffer-tpg", "gauge", &makeTpgSim, "Pfeiffer TPG 26x, ASCII", ""},
      {"fluke-1529", "reference", &makeFluke1529Sim, "Fluke/Hart 1529, ASCII", ""},
      {"keysight-daq970a", "reference", &makeDaq970aSim, "Keysight DAQ970A scanner, SCPI",
       "daq970a"},
      {"tvac-payload", "payload", &makePayloadSim, "the payload's $TVT telemetry", ""},
  };
  return kSims;
}

const SimInfo& findSimulator(const std::string& driver, const std::string& device) {
  std::string known;
  for (const auto& s : registeredSimulators()) {
    if (s.device != device) continue;
    if (s.driver == driver || (!s.alias.empty() && s.alias == driver)) return s;
    known += (known.empty() ? "" : ", ") + s.driver;
  }
  throw std::invalid_argument("no simulated " + device + " for the driver '" + driver +
                              "'; simulated: " + known);
}

std::string simulatorList(const std::string& device) {
  std::string out;
  for (const auto& s : registeredSimulators()) {
    if (s.device != device) continue;
    out += (out.empty() ? "" : ", ") + s.driver + " (" + (s.alias.empty() ? "" : s.alias + "; ") +
           s.plays + ")";
  }
  return out;
}

}  // namespace tvac::sim
