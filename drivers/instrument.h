#pragma once
/// The instruments' lifecycle and their role interfaces (after ros2_control's hardware
/// lifecycle, STYLE.md): configure (open the transport, identify) -> activate -> read / write
/// ... -> deactivate, with an error path: any hang-up or I/O failure leaves the instrument in
/// kError with its transport closed, and reconnect() configures it again when the device is
/// back. Errors are values (Result); nothing here throws after construction.
///
/// Thread contract: an instrument is used by one thread at a time (the bench's I/O thread).

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drivers/payload/protocol.h"
#include "drivers/transport/line_reader.h"
#include "drivers/transport/transport.h"

namespace tvac::drivers {

struct Identity {
  std::string vendor, model, serial, firmware;
  std::string text() const;
};

enum class LifecycleState { kUnconfigured, kInactive, kActive, kError };
const char* lifecycleName(LifecycleState s);

/// Counters every instrument keeps, for the operator's window and the record.
struct LinkCounters {
  std::uint64_t requests = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t bad_replies = 0;
  std::uint64_t device_errors = 0;
  std::uint64_t hangups = 0;
  std::uint64_t reconnects = 0;
};

class Instrument {
 public:
  explicit Instrument(std::unique_ptr<Transport> transport) : transport_(std::move(transport)) {}
  virtual ~Instrument() = default;

  /// Opens the transport and identifies the device. kInactive on success.
  Result<Identity> configure();
  /// Ready for read/write (e.g. a chamber switched to automatic control). kActive on success.
  Result<void> activate();
  /// Leaves the device in a quiet state; the transport stays open. kInactive.
  Result<void> deactivate();
  /// Closes the transport and configures (and, if it was active, activates) again.
  Result<Identity> reconnect();

  LifecycleState state() const { return state_; }
  const Identity& identity() const { return identity_; }
  const LinkCounters& counters() const { return counters_; }
  const std::string& connection() const { return transport_->name(); }

 protected:
  virtual Result<Identity> onConfigure() = 0;
  virtual Result<void> onActivate() { return {}; }
  virtual Result<void> onDeactivate() { return {}; }

  /// Every failed transaction of a driver passes through here once: counts it, and on a hang-up
  /// or I/O error closes the transport and moves to kError.
  void noteError(const Error& e);

  /// For line protocols: writes `command` (if not empty) and reads one reply line, counting the
  /// request and noting any failure.
  Result<std::string> exchangeLine(LineReader& lines, std::string_view command, Millis timeout);
  /// Writes a command that has no reply.
  Result<void> send(std::string_view command, Millis timeout);

  Transport& transport() { return *transport_; }
  LinkCounters counters_;

 private:
  std::unique_ptr<Transport> transport_;
  LifecycleState state_ = LifecycleState::kUnconfigured;
  bool was_active_ = false;
  Identity identity_;
};

// ---- roles ----

struct ChamberReading {
  double air_c = std::numeric_limits<double>::quiet_NaN();           ///< loop 1 process value
  double air_setpoint_c = std::numeric_limits<double>::quiet_NaN();  ///< working set point
  double pressure_kpa = std::numeric_limits<double>::quiet_NaN();    ///< loop 2, if any
  double pressure_setpoint_kpa = std::numeric_limits<double>::quiet_NaN();
};

enum class ProfileAction { kStart, kPause, kResume, kTerminate };

class Chamber : public Instrument {
 public:
  using Instrument::Instrument;
  virtual bool controlsPressure() const = 0;
  virtual Result<ChamberReading> read() = 0;
  virtual Result<void> setTemperature(double setpoint_c) = 0;
  /// kDevice if the chamber has no pressure loop (controlsPressure() is false).
  virtual Result<void> setPressure(double setpoint_kpa) = 0;
  /// The controller's own stored profile; kDevice where the dialect has none.
  virtual Result<void> profile(ProfileAction action) = 0;
};

struct GaugeReading {
  double pressure_kpa = std::numeric_limits<double>::quiet_NaN();  ///< NaN unless status ok
  int status = 0;           ///< the controller's status code (0 ok)
  std::string status_text;  ///< "ok", "underrange", "sensor off", ...
};

class PressureGauge : public Instrument {
 public:
  using Instrument::Instrument;
  virtual Result<GaugeReading> read() = 0;
};

struct ThermometerReading {
  int channel = 1;
  double temperature_c = std::numeric_limits<double>::quiet_NaN();
  bool fresh = false;  ///< a reading not seen before; stale repeats must not be used
};

class Thermometer : public Instrument {
 public:
  using Instrument::Instrument;
  virtual Result<ThermometerReading> read(int channel) = 0;
};

class PayloadLink : public Instrument {
 public:
  using Instrument::Instrument;
  /// Every frame that has arrived since the last call (waits at most `timeout` for the first
  /// byte when none is pending); an empty vector when the link is quiet.
  virtual Result<std::vector<payload::Frame>> read(Millis timeout) = 0;
  virtual const payload::ParserStats& stats() const = 0;
};

}  // namespace tvac::drivers
