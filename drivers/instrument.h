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
#include <functional>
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

/// Bytes as a message can show them: in single quotes, non-printable bytes as \xNN, at most 80.
std::string quoted(std::string_view bytes);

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
  std::uint64_t late_replies = 0;   ///< replies that came after their request timed out, discarded
  std::uint64_t foreign_lines = 0;  ///< lines that were not the reply asked for, skipped
  std::uint64_t reasserted = 0;     ///< times the device had lost a setting the driver made
  /// After an upset (docs/protocols.md, "Confirmed reads"): readings taken only once a second
  /// request agreed, and pairs that disagreed (neither taken).
  std::uint64_t confirmed = 0;
  std::uint64_t unconfirmed = 0;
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
  /// After an upset on the line (a timeout, a late reply, a line or frame nobody asked for, a
  /// garbled reply, a second reply right behind one) nothing in the next reply proves which
  /// request it answers: the link is suspect until a reading is confirmed by a second request
  /// that agrees with it (docs/protocols.md, "Confirmed reads").
  bool suspect() const { return suspect_; }
  /// The bench found a reading implausible (a jump no chamber makes): confirm the next one.
  void markSuspect() { suspect_ = true; }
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

  /// What a reply to a request must look like: true for the reply, false for a line that belongs
  /// to something else (an unsolicited line, a late reply to an earlier request).
  using ReplyShape = std::function<bool(std::string_view line)>;
  /// A line protocol's request with its reply matched (PROTOCOLS.md, "How the instruments
  /// misbehave"): what is waiting is discarded first (after a timeout, the late reply is
  /// awaited and discarded too), then `command` is written and lines are read until one has
  /// the reply's shape. Up to kMaxForeignLines other lines are skipped and counted; past that,
  /// or if the time runs out after such lines, the request fails as a bad frame quoting the
  /// last one. `command` empty: nothing is written (a second step of the same request).
  Result<std::string> query(LineReader& lines, std::string_view command, Millis timeout,
                            const ReplyShape& shape, std::string_view what);
  static constexpr int kMaxForeignLines = 3;

  /// Discards what is waiting on the line before a request, and returns what it discarded
  /// besides a late reply (up to 4 KiB). After a timeout (expectLateReply()) it first waits up
  /// to `window` for the late reply to be complete (`complete` on the bytes so far; for a line
  /// protocol, a line end) and throws it away, so that it can never be taken for the reply to
  /// the next request. Failures are returned, not noted: the caller notes them once.
  Result<std::string> clearLine(Millis window,
                                const std::function<bool(std::string_view bytes)>& complete);
  void expectLateReply() { late_reply_pending_ = true; }
  /// Runs `step` (a configure step) once more if it timed out or was garbled: one dropped reply
  /// must not fail a pre-check.
  template <typename F>
  auto retryOnce(F&& step) -> decltype(step()) {
    auto r = step();
    if (r || (r.error().code != ErrorCode::kTimeout && r.error().code != ErrorCode::kBadFrame) ||
        state_ == LifecycleState::kError) {
      return r;
    }
    return step();
  }
  /// Writes a command that has no reply.
  Result<void> send(std::string_view command, Millis timeout);

  /// A role's reading through `read`. On a suspect link (or one `read` itself finds upset) the
  /// line is first drained until it has been quiet for `quiet`, then the reading is taken twice;
  /// only a pair that `agree(first, second)` counts, and then the first is returned and the link
  /// is trusted again. A pair that disagrees is a bad frame (neither is taken; still suspect).
  template <typename T, typename Read, typename Agree>
  Result<T> confirmed(Read read, Agree agree, std::string_view what, Millis quiet);
  /// Reads and discards until nothing has come for `quiet`, for at most `limit`.
  Result<void> drainUntilQuiet(Millis quiet, Millis limit);

  Transport& transport() { return *transport_; }
  LinkCounters counters_;

 private:
  std::unique_ptr<Transport> transport_;
  LifecycleState state_ = LifecycleState::kUnconfigured;
  bool was_active_ = false;
  bool late_reply_pending_ = false;
  bool suspect_ = false;
  Identity identity_;
};

template <typename T, typename Read, typename Agree>
Result<T> Instrument::confirmed(Read read, Agree agree, std::string_view what, Millis quiet) {
  if (!suspect_) {
    auto r = read();
    if (!r || !suspect_) return r;  // a clean reading on a clean line, or a failure
  }
  if (auto d = drainUntilQuiet(quiet, Millis(20) * 50); !d) return d.error();
  auto first = read();
  if (!first) return first;
  auto second = read();
  if (!second) return second;
  if (!agree(*first, *second)) {
    ++counters_.unconfirmed;
    suspect_ = true;
    Error e = makeError(ErrorCode::kBadFrame, connection() + ": after an upset on the line two " +
                                                  std::string(what) +
                                                  " readings disagree: neither is taken");
    noteError(e);
    return e;
  }
  ++counters_.confirmed;
  suspect_ = false;
  return first;
}

// ---- roles ----

struct ChamberReading {
  double air_c = std::numeric_limits<double>::quiet_NaN();           ///< loop 1 process value
  double air_setpoint_c = std::numeric_limits<double>::quiet_NaN();  ///< working set point
  double pressure_kpa = std::numeric_limits<double>::quiet_NaN();    ///< loop 2, if any
  double pressure_setpoint_kpa = std::numeric_limits<double>::quiet_NaN();
};

enum class ProfileAction { kStart, kPause, kResume, kTerminate };

/// What a chamber reports after the safe state was written: read back from the controller, not
/// what was sent.
struct SafeStateReadback {
  double air_setpoint_c = std::numeric_limits<double>::quiet_NaN();
  double pressure_setpoint_kpa = std::numeric_limits<double>::quiet_NaN();  ///< NaN: no loop
  std::string mode;          ///< the control mode as the controller names it ("auto", "CONSTANT")
  bool controlling = false;  ///< the loop(s) control to the set points (not off, not a program)
  std::vector<std::string> notes;  ///< steps that failed but did not prevent the safe state
};

class Chamber : public Instrument {
 public:
  using Instrument::Instrument;
  virtual bool controlsPressure() const = 0;
  virtual Result<ChamberReading> read() = 0;
  virtual Result<void> setTemperature(double setpoint_c) = 0;
  /// kDevice if the chamber has no pressure loop (controlsPressure() is false).
  virtual Result<void> setPressure(double setpoint_kpa) = 0;
  /// The controller's own stored profile; kDevice where the dialect has none. kStart runs
  /// `number` from `step` (1-based).
  virtual Result<void> profile(ProfileAction action, int number = 1, int step = 1) = 0;
  /// Puts the chamber in its safe state in the order its controller needs (any stored program
  /// ended first, so that its end action cannot override what follows; control on; the safe set
  /// points written) and reads back what the controller now holds. The caller judges the
  /// readback; a failure here means the safe state could not be written at all.
  virtual Result<SafeStateReadback> enterSafeState(double temperature_c, double pressure_kpa) = 0;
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
  /// The reading's own time stamp as the readout's clock has it (seconds since 1970, no time
  /// zone); NaN if the readout gives none.
  double device_time_s = std::numeric_limits<double>::quiet_NaN();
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
  /// Sends a command to the payload (drivers/payload/protocol.h); the payload confirms it in its
  /// frames' status bits, which the caller watches.
  virtual Result<void> command(const payload::Command& command) = 0;
};

}  // namespace tvac::drivers
