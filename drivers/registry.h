#pragma once
/// Drivers by name. A configuration names the driver and the connection string; the registry
/// makes the transport from the string (with the driver's factory line settings as defaults) and
/// the instrument on it. Unknown names and bad strings throw std::invalid_argument at
/// configuration time, before anything is opened.

#include <memory>
#include <string>
#include <vector>

#include "drivers/instrument.h"
#include "drivers/transport/connection.h"

namespace tvac::drivers {

enum class Role { kChamber, kPressureGauge, kThermometer, kPayload };
const char* roleName(Role r);

struct DriverInfo {
  std::string name;  ///< e.g. "watlow-f4t"
  Role role;
  std::string description;
  SerialSettings defaults;  ///< the instrument's factory line settings
  int nodes = 0;            ///< payload: temperatures per frame (T0..T(n-1))
  int heater_node = 0;      ///< payload: the node its heater heats
};

const std::vector<DriverInfo>& registeredDrivers();

/// What a configuration may change of a driver's own settings.
struct DriverOptions {
  Millis reply_timeout{0};  ///< 0: the driver's default (F4T 500 ms, Espec 3 s, TPG and 1529 1 s)
};

/// The registered driver of that name for that role; throws listing the known names.
const DriverInfo& findDriver(const std::string& name, Role role);

std::unique_ptr<Chamber> makeChamber(const std::string& driver, const std::string& connection,
                                     const DriverOptions& options = {});
std::unique_ptr<PressureGauge> makePressureGauge(const std::string& driver,
                                                 const std::string& connection,
                                                 const DriverOptions& options = {});
std::unique_ptr<Thermometer> makeThermometer(const std::string& driver,
                                             const std::string& connection,
                                             const DriverOptions& options = {});
std::unique_ptr<PayloadLink> makePayloadLink(const std::string& driver,
                                             const std::string& connection);

}  // namespace tvac::drivers
