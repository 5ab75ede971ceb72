#include "drivers/registry.h"

#include <stdexcept>

#include "common/check.h"
#include "drivers/espec/instrument.h"
#include "drivers/fluke_1529/instrument.h"
#include "drivers/keysight_daq970a/instrument.h"
#include "drivers/payload/instrument.h"
#include "drivers/pfeiffer_tpg/instrument.h"
#include "drivers/watlow_f4t/instrument.h"

namespace tvac::drivers {

const char* roleName(Role r) {
  switch (r) {
    case Role::kChamber:
      return "chamber";
    case Role::kPressureGauge:
      return "pressure gauge";
    case Role::kThermometer:
      return "reference thermometer";
    case Role::kPayload:
      return "payload";
  }
  return "?";
}

// Every instrument, one row each, from its own folder.
const std::vector<DriverInfo>& registeredDrivers() {
  static const std::vector<DriverInfo> kDrivers = {
      watlowF4tDriver(), especDriver(),   tpgDriver(),
      fluke1529Driver(), daq970aDriver(), payloadDriver(),
  };
  return kDrivers;
}

std::optional<std::string> driverProblem(const std::string& name, Role role) {
  std::string known;
  for (const auto& d : registeredDrivers()) {
    if (d.role != role) continue;
    if (d.name == name) return std::nullopt;
    known += (known.empty() ? "" : ", ") + d.name;
  }
  return "no " + std::string(roleName(role)) + " driver named '" + name + "'; known: " + known;
}

const DriverInfo& findDriver(const std::string& name, Role role) {
  if (const auto why = driverProblem(name, role)) throw std::invalid_argument(*why);
  for (const auto& d : registeredDrivers()) {
    if (d.role == role && d.name == name) return d;
  }
  TVAC_CHECK(false, "driver '" + name + "' found and not found");
  std::abort();
}

namespace {

template <typename T>
std::unique_ptr<T> make(Role role, const std::string& driver, const std::string& connection,
                        const DriverOptions& options) {
  const auto& d = findDriver(driver, role);
  auto instrument = d.make(parseConnection(connection, d.defaults), options);
  // A row's maker makes its role's kind: anything else is a broken row, not a user's mistake.
  auto* typed = dynamic_cast<T*>(instrument.get());
  TVAC_CHECK(typed != nullptr, "driver '" + d.name + "' did not make a " + roleName(role));
  instrument.release();
  return std::unique_ptr<T>(typed);
}

}  // namespace

std::unique_ptr<Chamber> makeChamber(const std::string& driver, const std::string& connection,
                                     const DriverOptions& options) {
  return make<Chamber>(Role::kChamber, driver, connection, options);
}

std::unique_ptr<PressureGauge> makePressureGauge(const std::string& driver,
                                                 const std::string& connection,
                                                 const DriverOptions& options) {
  return make<PressureGauge>(Role::kPressureGauge, driver, connection, options);
}

std::unique_ptr<Thermometer> makeThermometer(const std::string& driver,
                                             const std::string& connection,
                                             const DriverOptions& options) {
  return make<Thermometer>(Role::kThermometer, driver, connection, options);
}

std::unique_ptr<PayloadLink> makePayloadLink(const std::string& driver,
                                             const std::string& connection,
                                             const DriverOptions& options) {
  return make<PayloadLink>(Role::kPayload, driver, connection, options);
}

}  // namespace tvac::drivers
