#pragma once
/// A simulated instrument: bytes from the host in, the instrument's own reply bytes out, written
/// here independently of the drivers' codecs (a codec bug cannot cancel itself out; no sim file
/// includes a driver header). Each simulator reads and writes the shared World.

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "sim/world.h"

namespace tvac::payload_format {
struct Format;
}

namespace tvac::sim {

/// What a Watlow F4T does when its running profile is terminated (its Profile End Action).
enum class EndAction { kUser, kOff, kHold };

class DeviceSim {
 public:
  virtual ~DeviceSim() = default;
  /// Bytes from the host at simulated time t_s; returns the reply bytes (often empty until a
  /// whole request has arrived).
  virtual std::string onBytes(std::string_view in, double t_s) = 0;
  /// Unsolicited output due by t_s (telemetry frames, a gauge's power-up stream).
  virtual std::string poll(double /*t_s*/) { return {}; }
  /// When poll() next has output due (telemetry), simulated seconds; infinity when never.
  virtual double nextDue() const { return std::numeric_limits<double>::infinity(); }
  /// A host has (re)connected after a hang-up: e.g. a gauge powers up again.
  virtual void onReconnect(double /*t_s*/) {}
  /// The device restarts with its line still connected (a power cycle on a live line): what does
  /// not survive a restart goes back to its power-up value.
  virtual void powerCycle(double t_s) { onReconnect(t_s); }
  /// A line (for the F4T, a frame) that nobody asked for, of the device's own kind: a stale
  /// echo, a streamed reading, another channel's reading, another slave's reply.
  virtual std::string unsolicited(double /*t_s*/) { return {}; }
  /// Chamber controllers with stored profiles: what terminating one does.
  virtual void setEndAction(EndAction) {}
  /// A chamber controller's stored profile started at its panel, behind the bench's back.
  virtual void startStoredProfile(double /*t_s*/) {}
  /// How long the device refuses requests after a power cycle (a controller warming up).
  virtual void setWarmUp(double /*s*/) {}
  /// Served on a TCP socket rather than a serial line (the F4T: Modbus TCP instead of RTU).
  virtual void setTcp(bool /*tcp*/) {}
  /// The device's own clock against the plant's: drift (+0.01: 1 % fast) and jitter (a fraction
  /// of a period, drawn from `seed`); only a device that stamps what it sends has one.
  virtual void setClock(double /*drift*/, double /*jitter*/, std::uint64_t /*seed*/) {}
  /// The device's own way of refusing a request (an exception reply, NAK, NA:...), used by the
  /// error fault; empty when the device has none.
  virtual std::string errorReply(std::string_view request) = 0;
  /// Freezes (or releases) the device's measured value: a stuck sensor. `channel` picks one
  /// value of a device that measures several (a payload node); -1 freezes every one.
  void setStuck(bool stuck, int channel = -1) {
    stuck_ = stuck;
    stuck_channel_ = channel;
  }
  /// The next reading of `channel` is off by `kelvin`, once (a glitch the device's checksum
  /// does not catch); devices with one value ignore the channel.
  void setSpike(int channel, double kelvin) {
    spike_channel_ = channel;
    spike_c_ = kelvin;
  }

 protected:
  bool stuck_ = false;
  int stuck_channel_ = -1;
  int spike_channel_ = -1;
  double spike_c_ = 0.0;
};

struct SimOptions;

/// One simulator, found by the name of the driver it stands in for (sim/registry.cpp): the
/// device it plays (chamber, gauge, reference, payload) and how to make it on the shared world.
struct SimInfo {
  std::string driver;  ///< "watlow-f4t", as drivers/registry.cpp names the real one
  std::string device;  ///< chamber, gauge, reference or payload
  std::unique_ptr<DeviceSim> (*make)(World& world, const SimOptions& options);
  std::string plays;  ///< what it speaks, for help: "Watlow F4T, Modbus RTU"
  std::string alias;  ///< a short name tvac-sim takes too ("f4t"); may be empty
};

const std::vector<SimInfo>& registeredSimulators();
/// The simulator of that driver (or its alias) for that device; throws std::invalid_argument
/// listing the ones there are.
const SimInfo& findSimulator(const std::string& driver, const std::string& device);
/// The simulators of a device for help: "watlow-f4t (f4t; Watlow F4T, Modbus RTU), espec (...)".
std::string simulatorList(const std::string& device);

// The simulators themselves (each file's own).
std::unique_ptr<DeviceSim> makeF4tSim(World& world, const SimOptions& options);
std::unique_ptr<DeviceSim> makeEspecSim(World& world, const SimOptions& options);
std::unique_ptr<DeviceSim> makeTpgSim(World& world, const SimOptions& options);
std::unique_ptr<DeviceSim> makeFluke1529Sim(World& world, const SimOptions& options);
std::unique_ptr<DeviceSim> makeDaq970aSim(World& world, const SimOptions& options);
/// Telemetry frames at SimOptions::payload_rate_hz frames per simulated second.
std::unique_ptr<DeviceSim> makePayloadSim(World& world, const SimOptions& options);

/// What one payload frame says, in the bench's units (°C, W, ms, the bench's status bits).
struct PayloadValues {
  std::uint32_t sequence = 0;
  std::uint64_t time_ms = 0;
  double node_c[4] = {0, 0, 0, 0};
  double heater_w = 0.0;
  std::uint16_t status = 0;
};
/// The frame's bytes in a declared format, as the simulated payload writes them (its own
/// encoder; the driver's decoder is not used).
std::string encodePayloadFrame(const payload_format::Format& format, const PayloadValues& values);

}  // namespace tvac::sim
