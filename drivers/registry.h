#pragma once
/// Drivers by name: one row per instrument (drivers/driver_info.h), listed in registry.cpp. A
/// configuration names the driver and the connection string; the registry makes the transport
/// from the string (with the driver's factory line settings as defaults) and the instrument on
/// it. Unknown names and bad strings throw std::invalid_argument at configuration time, before
/// anything is opened.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drivers/driver_info.h"
#include "drivers/instrument.h"
#include "drivers/transport/connection.h"

namespace tvac::drivers {

const std::vector<DriverInfo>& registeredDrivers();

/// The registered driver of that name for that role; throws listing the known names.
const DriverInfo& findDriver(const std::string& name, Role role);
/// Why there is no driver `name` for `role` (with the ones there are); none when there is.
std::optional<std::string> driverProblem(const std::string& name, Role role);

std::unique_ptr<Chamber> makeChamber(const std::string& driver, const std::string& connection,
                                     const DriverOptions& options = {});
std::unique_ptr<PressureGauge> makePressureGauge(const std::string& driver,
                                                 const std::string& connection,
                                                 const DriverOptions& options = {});
std::unique_ptr<Thermometer> makeThermometer(const std::string& driver,
                                             const std::string& connection,
                                             const DriverOptions& options = {});
std::unique_ptr<PayloadLink> makePayloadLink(const std::string& driver,
                                             const std::string& connection,
                                             const DriverOptions& options = {});

}  // namespace tvac::drivers
