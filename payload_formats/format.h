#pragma once
/// A payload's telemetry format, declared in a file rather than coded (docs/payload-formats.md):
/// how its frames are cut from the byte stream (lines or binary frames behind sync bytes), what
/// checks them (none, XOR, CRC-16, CRC-32), how a frame's fields are read (delimited, key=value,
/// JSON lines, a packed struct) and which field is which of the estimator's inputs, in which
/// unit. The bench's driver decodes by it (drivers/payload), the simulator encodes by it
/// (sim/payload_sim.cpp); each has its own codec, this is only the declaration and its checks.
/// `$TVP`, the bench's own format, ships as `builtin:tvp`.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace tvac::payload_format {

namespace mavlink {
struct Message;
struct MessageField;
}  // namespace mavlink

enum class Framing { kLine, kBinary, kMavlink2 };
enum class Checksum { kNone, kXor8, kCrc16CcittFalse, kCrc16Modbus, kCrc32 };
enum class Decoder { kDelimited, kKeyValue, kJson, kStruct, kMavlink };
enum class ByteOrder { kLittle, kBig };
/// A field's type: text (number, integer, hex digits) or binary (fixed-width, byte order).
enum class FieldType {
  kNumber,
  kInteger,
  kHex,
  kU8,
  kI8,
  kU16,
  kI16,
  kU32,
  kI32,
  kU64,
  kF32,
  kF64
};
/// The unit a mapped value arrives in (after its scale and offset).
enum class Unit { kNone, kCelsius, kKelvin, kWatt, kDuty, kPercent, kMillisecond, kSecond };

struct Field {
  std::string name;  ///< delimited: the position's name; key=value: the key; JSON: a dotted path
  FieldType type = FieldType::kNumber;
  std::size_t offset = 0;  ///< struct: the byte offset from the frame's first (sync) byte
  int digits = 0;          ///< hex: the digits written (the simulator); read: any up to 16
  int decimals = 3;        ///< number: the decimals the simulator writes
  std::optional<std::string> literal;  ///< text: the field must read exactly this (a tag)
  /// MAVLink: the message and its member the value is in; `key`: a NAMED_VALUE_FLOAT's name.
  const mavlink::Message* message = nullptr;
  const mavlink::MessageField* member = nullptr;
  std::optional<std::string> key;
  int line = 0;  ///< of its declaration, for messages
};

/// The bench's status bits a payload's status word can be mapped onto (drivers/payload).
inline constexpr std::array<std::string_view, 9> kStatusBitNames = {
    "sensor0_fault",    "sensor1_fault",    "sensor2_fault", "sensor3_fault", "heater_fault",
    "heater_saturated", "heater_commanded", "test_load_on",  "rebooted"};

/// One of the estimator's inputs read from a field: value = raw * scale + offset, in `unit`.
struct Mapping {
  int field = -1;  ///< index into Format::fields; -1: not mapped
  double scale = 1.0;
  double offset = 0.0;
  Unit unit = Unit::kNone;
  double rated_w = 0.0;  ///< heater as a duty cycle or percent: the heater's rated power
  /// status: bench bit (index into kStatusBitNames) of each of the payload's bits, -1 for none;
  /// empty: the word is the bench's own bits.
  std::vector<int> bits;
  bool mapped() const { return field >= 0; }
};

struct Format {
  std::string name, description;
  std::string source;  ///< "builtin:tvp" or the file's path, for messages
  /// The payload takes the bench's `$TVC` heater and load commands (docs/protocols.md).
  bool tvc_commands = false;

  Framing framing = Framing::kLine;
  std::size_t max_bytes = 128;  ///< a longer line or frame is discarded as oversized
  // Lines: each starts with `prefix` (when set; its first byte resyncs a torn line) and ends in
  // LF (a CR before it is dropped); the simulator ends them with `terminator`.
  std::string prefix, terminator = "\r\n";
  // Binary: a frame opens with `sync` and is `length` bytes long, or as long as its length
  // field says plus `length_adds`.
  std::vector<std::uint8_t> sync;
  std::size_t length = 0;
  std::optional<Field> length_field;
  long length_adds = 0;
  // MAVLink 2: a frame is complete when the packet carrying field `frame_on` arrives (the other
  // fields at their latest values); packets of other systems or components are skipped.
  int frame_on = -1;
  int system_id = -1, component_id = -1;  ///< -1: any

  Checksum checksum = Checksum::kNone;
  // Lines: the checksum in hex after the last `separator`, over the line's bytes from `skip` up
  // to that separator. Binary: at `checksum_offset` (none: the frame's last bytes), over the
  // bytes from `checksum_from` up to it.
  std::string separator = "*";
  std::size_t skip = 0;
  std::optional<std::size_t> checksum_offset;
  std::size_t checksum_from = 0;
  ByteOrder checksum_order = ByteOrder::kLittle;

  Decoder decoder = Decoder::kDelimited;
  std::string delimiter = ",";                ///< delimited, key=value: between fields (pairs)
  std::string pair_separator = "=";           ///< key=value: between a key and its value
  ByteOrder byte_order = ByteOrder::kLittle;  ///< struct
  std::vector<Field> fields;

  Mapping sequence, time, heater, status;
  std::array<Mapping, 4> nodes;  ///< T0..T3: heater, mainboard, enclosed air, surface

  /// A binary frame's length from its first `have` bytes: 0 while they do not tell yet,
  /// kNoFrame when they say a length too short for the fields, kTooLong above max_bytes.
  std::size_t frameLength(std::span<const std::uint8_t> have) const;
  static constexpr std::size_t kNoFrame = static_cast<std::size_t>(-1);
  static constexpr std::size_t kTooLong = static_cast<std::size_t>(-2);  ///< over max_bytes
  /// Where a binary frame of `length` bytes keeps its checksum.
  std::size_t checksumAt(std::size_t length) const;
  /// The bytes a binary frame must have for its fields (and its checksum at a fixed offset).
  std::size_t minimumLength() const;
};

/// Parses a format file's text; `source` names it in messages. Throws InputError naming the
/// file, line and field.
Format parseFormat(std::string_view text, const std::string& source);
/// "builtin:NAME" (a shipped format) or a file's path.
Format loadFormat(const std::string& spec);
/// The text of a format: the shipped one, or the file's.
std::string formatText(const std::string& spec);
/// The shipped formats' names (builtin:<name>).
std::vector<std::string> builtinFormatNames();
/// The bench's own, `builtin:tvp`.
const Format& tvpFormat();

/// Bytes a checksum takes (binary) or twice the hex digits it is written in (lines).
std::size_t checksumBytes(Checksum kind);
/// The checksum of `bytes`: XOR of every byte; CRC-16/CCITT-FALSE (check value 0x29B1);
/// CRC-16/MODBUS (0x4B37); CRC-32/ISO-HDLC (0xCBF43926).
std::uint32_t computeChecksum(Checksum kind, std::span<const std::uint8_t> bytes);

/// A binary type's width in bytes (0 for the text types).
std::size_t typeBytes(FieldType type);
/// Reads a binary field at `at` (typeBytes(type) bytes available) as a double.
double readBinary(FieldType type, ByteOrder order, const std::uint8_t* at);

/// The unit's value in the estimator's (°C, W, ms) from a mapped value; NaN when it cannot be.
double toBench(const Mapping& m, double raw);
/// The mapped field's raw value for a bench value (the simulator's inverse of toBench).
double fromBench(const Mapping& m, double value);

}  // namespace tvac::payload_format
