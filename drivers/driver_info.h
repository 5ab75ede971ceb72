#pragma once
/// One row per instrument (drivers/registry.cpp lists them): its name, role, what it can do, its
/// factory line settings, and how to make it. Each instrument's folder provides its row; adding
/// an instrument is its folder and one line in the registry (docs/architecture.md).

#include <functional>
#include <memory>
#include <string>

#include "drivers/instrument.h"
#include "drivers/transport/connection.h"

namespace tvac::payload_format {
struct Format;
}

namespace tvac::drivers {

/// The roles of a bench, as campaigns name them ([instruments.chamber], ...).
enum class Role { kChamber, kPressureGauge, kThermometer, kPayload };
const char* roleName(Role r);  ///< "chamber", "pressure gauge", ...

/// What a configuration may change of a driver's own settings.
struct DriverOptions {
  Millis reply_timeout{0};  ///< 0: the driver's default (F4T 500 ms, Espec 3 s, TPG and 1529 1 s)
  /// The payload's telemetry format (payload_formats/format.h); none: the bench's own $TVP.
  std::shared_ptr<const payload_format::Format> payload_format;
};

/// What an instrument can do beyond its role's interface.
struct Capabilities {
  bool pressure_loop = false;    ///< chamber: controls pressure as well as temperature
  bool stored_profiles = false;  ///< chamber: runs profiles of its own (and has an end action)
  int nodes = 0;                 ///< payload: temperatures per frame (T0..T(n-1))
  int heater_node = 0;           ///< payload: the node its heater heats
  int test_load_node = -1;       ///< payload: the node its test load (LOAD) heats; -1: none
  int first_channel = 1, last_channel = 4;  ///< thermometer: the channels a campaign may name
};

struct DriverInfo {
  std::string name;  ///< e.g. "watlow-f4t": what campaigns and tvac-sim name it by
  Role role;
  std::string description;
  SerialSettings defaults;  ///< the instrument's factory line settings
  Capabilities capabilities;
  /// The instrument on an unopened transport for `connection` (parsed with `defaults`).
  std::function<std::unique_ptr<Instrument>(const Connection&, const DriverOptions&)> make;
  /// How long it waits for a reply by default (DriverOptions::reply_timeout replaces it); a
  /// streaming instrument (the payload) asks nothing and waits for nothing.
  Millis reply_timeout{0};
};

}  // namespace tvac::drivers
