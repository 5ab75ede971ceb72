#include "drivers/registry.h"

#include <stdexcept>

#include "drivers/espec/instrument.h"
#include "drivers/fluke_1529/instrument.h"
#include "drivers/payload/instrument.h"
#include "drivers/pfeiffer_tpg/instrument.h"
#include "drivers/transport/rtu_silence.h"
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

const std::vector<DriverInfo>& registeredDrivers() {
  static const std::vector<DriverInfo> kDrivers = {
      {"watlow-f4t",
       Role::kChamber,
       "Watlow F4T, Modbus RTU (loop 1 air °C, loop 2 pressure kPa)",
       {9600, 8, 'N', 1}},
      {"espec",
       Role::kChamber,
       "Espec P-300 / SCP-220 ASCII dialect (temperature only)",
       {9600, 8, 'N', 1}},
      {"pfeiffer-tpg",
       Role::kPressureGauge,
       "Pfeiffer TPG 261/262 (361/362) gauge controller",
       {9600, 8, 'N', 1}},
      {"fluke-1529",
       Role::kThermometer,
       "Fluke/Hart 1529 Chub-E4 thermometer readout",
       {9600, 8, 'N', 1}},
      {"tvac-payload",
       Role::kPayload,
       "the payload's $TVP telemetry frames",
       {115200, 8, 'N', 1},
       payload::kNodes,
       0},
  };
  return kDrivers;
}

const DriverInfo& findDriver(const std::string& name, Role role) {
  std::string known;
  for (const auto& d : registeredDrivers()) {
    if (d.role != role) continue;
    if (d.name == name) return d;
    known += (known.empty() ? "" : ", ") + d.name;
  }
  throw std::invalid_argument("no " + std::string(roleName(role)) + " driver named '" + name +
                              "'; known: " + known);
}

namespace {
std::unique_ptr<Transport> transportFor(const DriverInfo& d, const std::string& connection) {
  return makeTransport(parseConnection(connection, d.defaults));
}
}  // namespace

std::unique_ptr<Chamber> makeChamber(const std::string& driver, const std::string& connection,
                                     const DriverOptions& options) {
  const auto& d = findDriver(driver, Role::kChamber);
  const bool custom = options.reply_timeout.count() > 0;
  if (d.name == "espec") {
    EspecSettings s;
    if (custom) s.reply_timeout = options.reply_timeout;
    return std::make_unique<EspecChamber>(transportFor(d, connection), s);
  }
  F4tSettings s;
  if (custom) s.reply_timeout = options.reply_timeout;
  // Modbus RTU frames need their silent interval between them, from the line's baud rate. A
  // pseudo-terminal has no line rate: it gets the interval only when its string names one (a
  // bridge to a real line, or a peer that frames by silence).
  const auto c = parseConnection(connection, d.defaults);
  if (c.kind == TransportKind::kPty && !c.baud_given)
    return std::make_unique<WatlowF4t>(makeTransport(c), s);
  return std::make_unique<WatlowF4t>(
      std::make_unique<RtuSilenceTransport>(makeTransport(c), c.settings.baud), s);
}

std::unique_ptr<PressureGauge> makePressureGauge(const std::string& driver,
                                                 const std::string& connection,
                                                 const DriverOptions& options) {
  const auto& d = findDriver(driver, Role::kPressureGauge);
  TpgSettings s;
  if (options.reply_timeout.count() > 0) s.reply_timeout = options.reply_timeout;
  return std::make_unique<PfeifferTpg>(transportFor(d, connection), s);
}

std::unique_ptr<Thermometer> makeThermometer(const std::string& driver,
                                             const std::string& connection,
                                             const DriverOptions& options) {
  const auto& d = findDriver(driver, Role::kThermometer);
  Fluke1529Settings s;
  if (options.reply_timeout.count() > 0) s.reply_timeout = options.reply_timeout;
  return std::make_unique<Fluke1529>(transportFor(d, connection), s);
}

std::unique_ptr<PayloadLink> makePayloadLink(const std::string& driver,
                                             const std::string& connection) {
  const auto& d = findDriver(driver, Role::kPayload);
  return std::make_unique<PayloadTelemetry>(transportFor(d, connection));
}

}  // namespace tvac::drivers
