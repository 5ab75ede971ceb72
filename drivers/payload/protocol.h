#pragma once
/// The payload's telemetry frames, decoded by the payload's declared format
/// (payload_formats/format.h; docs/payload-formats.md). The bench's own, `builtin:tvp`
/// (docs/protocols.md):
///
///     $TVP,<seq>,<t_ms>,<T0>,<T1>,<T2>,<T3>,<heater_w>,<status>*<crc>\r\n
///     $TVP,1042,4168000,31.250,4.875,2.188,-12.625,1.500,0000*D9F1\r\n
///
/// ASCII so that it reads in a terminal; one frame a line. seq counts frames (mod 2^32, to count
/// dropouts), t_ms is the payload's own clock, temperatures in °C, heater power in W, status four
/// hex digits (bits below), crc the CRC-16/CCITT-FALSE of every byte between '$' and '*', four
/// upper-case hex digits. Another format says the same in its own words and units; whatever it
/// is, a frame reaches the bench as a Frame. Pure: bytes in, frames and counters out.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace tvac::payload_format {
struct Format;
}

namespace tvac::drivers::payload {

/// Status word bits.
enum StatusBit : std::uint16_t {
  kSensor0Fault = 1u << 0,  ///< T0 reading invalid (bits 0-3: T0-T3)
  kSensor1Fault = 1u << 1,
  kSensor2Fault = 1u << 2,
  kSensor3Fault = 1u << 3,
  kHeaterFault = 1u << 4,      ///< heater commanded but no current drawn
  kHeaterSaturated = 1u << 5,  ///< controller output at its limit
  kHeaterCommanded = 1u << 6,  ///< the heater runs at the bench's HEAT command, not its own loop
  kTestLoadOn = 1u << 7,       ///< the test load (a resistor on the mainboard) runs (LOAD)
  kRebooted = 1u << 8,         ///< first frame after a payload reset
};

/// Temperatures in a frame: heater T0, mainboard T1, enclosed air T2, surface T3.
inline constexpr int kNodes = 4;

struct Frame {
  std::uint32_t sequence = 0;
  std::uint64_t payload_time_ms = 0;
  std::array<double, kNodes> node_c{};
  double heater_w = 0.0;
  std::uint16_t status = 0;
};

/// Counters of everything the parser has seen.
struct ParserStats {
  std::uint64_t frames = 0;         ///< good frames delivered
  std::uint64_t bad_crc = 0;        ///< well-formed frames whose checksum did not match
  std::uint64_t malformed = 0;      ///< lines or frames that do not decode
  std::uint64_t oversized = 0;      ///< lines or frames longer than the format's max_bytes
  std::uint64_t missing = 0;        ///< frames lost, from gaps in the sequence numbers
  std::uint64_t restarts = 0;       ///< sequence went backwards (payload reset)
  std::uint64_t garbage_bytes = 0;  ///< bytes outside any frame
};

/// CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xFFFF, no reflection, no final xor);
/// the check value of "123456789" is 0x29B1.
std::uint16_t crc16CcittFalse(std::span<const std::uint8_t> bytes);

/// Streaming parser: feed it whatever bytes arrive; it delivers each good frame once, resyncs
/// after garbage (on a line's prefix, on a binary frame's sync bytes), keeps a partial frame for
/// the next feed (never waits for one), and holds at most the format's max_bytes, whatever
/// arrives. Counts as the format sees them: a line or frame that does not decode is malformed,
/// one whose checksum fails is bad_crc (a binary frame's bytes are searched again for a sync).
class Parser {
 public:
  using Sink = std::function<void(const Frame&)>;

  /// The bench's own $TVP.
  Parser();
  explicit Parser(std::shared_ptr<const payload_format::Format> format);
  ~Parser();
  Parser(Parser&&) noexcept;
  Parser& operator=(Parser&&) noexcept;

  void feed(std::span<const std::uint8_t> bytes, const Sink& sink);
  const ParserStats& stats() const { return stats_; }
  /// Forgets a partial frame (after a reconnect) but keeps the counters and the last sequence.
  void resetLine() {
    buffer_.clear(), in_frame_ = false, overflow_ = false;
    seen_.assign(seen_.size(), false);  // MAVLink: a frame after it is made of new packets only
  }
  const payload_format::Format& format() const { return *format_; }

 private:
  void feedLine(const std::uint8_t* p, const std::uint8_t* end, const Sink& sink);
  void feedBinary(const std::uint8_t* p, const std::uint8_t* end, const Sink& sink);
  void scanBinary(const Sink& sink);
  void scanMavlink(const Sink& sink);
  void finishLine(const Sink& sink);
  /// The frame's mapped values into a Frame, counted and delivered; false: malformed.
  bool deliver(const std::vector<double>& raw, const Sink& sink);

  std::shared_ptr<const payload_format::Format> format_;
  std::vector<std::uint8_t> buffer_;  // the frame so far; at most the format's max_bytes
  std::vector<double> raw_;           // the fields' values of the frame in hand
  std::vector<bool> seen_;            // MAVLink: which fields have arrived (raw_ their latest)
  bool in_frame_ = false;
  bool overflow_ = false;
  bool have_last_ = false;
  std::uint32_t last_seq_ = 0;
  std::uint32_t counted_ = 0;  // the sequence of a format that sends none
  ParserStats stats_;
};

/// A command from the bench to the payload (docs/protocols.md, "Commands"):
///     $TVC,<seq>,HEAT,<power_w>,<duration_s>*<crc>\r\n   the heater at power_w for duration_s
///     $TVC,<seq>,LOAD,<power_w>,<duration_s>*<crc>\r\n   the test load at power_w for duration_s
/// The heater's commanded power is reported in the frames (a known input, status bit 6); the
/// test load's is not (heat the estimator does not know, status bit 7). Duration 0 ends one.
struct Command {
  enum class Kind { kHeat, kLoad } kind = Kind::kHeat;
  double power_w = 0.0;
  double duration_s = 0.0;
};
inline constexpr double kMaxCommandPowerW = 10.0;
inline constexpr double kMaxCommandDurationS = 86400.0;

/// The command's line, CRC and CR LF included. Throws std::invalid_argument for a power outside
/// [0, kMaxCommandPowerW] W or a duration outside [0, kMaxCommandDurationS] s.
std::string encodeCommand(std::uint32_t sequence, const Command& command);

}  // namespace tvac::drivers::payload
