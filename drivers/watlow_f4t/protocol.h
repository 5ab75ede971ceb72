#pragma once
/// Watlow F4T over Modbus RTU, native map ("Data Map 1"; PROTOCOLS.md). Pure framing: requests
/// out as bytes, replies in as bytes. RTU framing is written here on our own transport with
/// Boost.CRC rather than through libmodbus: libmodbus opens and owns the serial port itself, so it
/// could not run over the transport seam (and libserialport) that every driver shares; the frames
/// are few and fixed. libmodbus stays in the test suite as an independent peer.
///
/// Frame: address, function, data, CRC-16/MODBUS (reflected 0xA001, init 0xFFFF, low byte first).
/// Floats are IEEE-754 in two registers, low word first.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace tvac::drivers::f4t {

/// Register numbers are PDU addresses; loop n adds 160 * (n - 1).
inline constexpr std::uint16_t kLoopStride = 160;
inline constexpr std::uint16_t kSetPoint = 2782;         ///< float, RW
inline constexpr std::uint16_t kWorkingSetPoint = 2810;  ///< float, R (closed-loop, during ramps)
inline constexpr std::uint16_t kProcessValue = 2820;     ///< float, R
inline constexpr std::uint16_t kRangeLow = 2774;         ///< float
inline constexpr std::uint16_t kRangeHigh = 2776;        ///< float
inline constexpr std::uint16_t kLoopMode = 2730;         ///< u16: 10 auto, 54 manual, 62 off
inline constexpr std::uint16_t kRampAction = 2794;       ///< u16: 62 off, 85 set point
inline constexpr std::uint16_t kRampScale = 2796;        ///< u16: 57 per minute, 39 per hour
inline constexpr std::uint16_t kRampRate = 2798;         ///< float, units per scale
inline constexpr std::uint16_t kProfileToStart = 16558;
inline constexpr std::uint16_t kProfileStartStep = 16560;
inline constexpr std::uint16_t kProfileStartAction = 16562;  ///< write 1782 to start
inline constexpr std::uint16_t kProfileAction = 16566;       ///< 146 pause, 147 resume, 148 stop
inline constexpr std::uint16_t kProfileState = 16568;        ///< 149 running, 146 paused

enum Enum : std::uint16_t {
  kOff = 62,
  kOn = 63,
  kAuto = 10,
  kManual = 54,
  kStart = 1782,
  kPause = 146,
  kResume = 147,
  kTerminate = 148,
  kRunning = 149,
  kRampSetPoint = 85,
  kPerMinute = 57,
  kPerHour = 39,
};

constexpr std::uint16_t loopRegister(std::uint16_t loop1_register, int loop) {
  return static_cast<std::uint16_t>(loop1_register + kLoopStride * (loop - 1));
}

inline constexpr std::uint8_t kReadHolding = 0x03;
inline constexpr std::uint8_t kWriteSingle = 0x06;
inline constexpr std::uint8_t kWriteMultiple = 0x10;

std::uint16_t crc16Modbus(std::span<const std::uint8_t> bytes);

std::vector<std::uint8_t> readHoldingRequest(std::uint8_t address, std::uint16_t reg,
                                             std::uint16_t count);
std::vector<std::uint8_t> writeSingleRequest(std::uint8_t address, std::uint16_t reg,
                                             std::uint16_t value);
std::vector<std::uint8_t> writeMultipleRequest(std::uint8_t address, std::uint16_t reg,
                                               std::span<const std::uint16_t> values);
std::vector<std::uint8_t> writeFloatRequest(std::uint8_t address, std::uint16_t reg, float value);

/// Two registers, low word first.
std::array<std::uint16_t, 2> floatToRegisters(float value);
float registersToFloat(std::uint16_t low, std::uint16_t high);

/// How a reply to `function` is framed: bytes needed before its length is known (3), and the
/// whole length once `head` (at least 3 bytes) is in. Exceptions are 5 bytes.
std::size_t replyLength(std::uint8_t function, std::span<const std::uint8_t> head);

struct Reply {
  std::uint8_t address = 0;
  std::uint8_t function = 0;
  std::optional<std::uint8_t> exception;  ///< set for an exception reply (function | 0x80)
  std::vector<std::uint16_t> registers;   ///< for reads
  std::uint16_t echo_register = 0;        ///< for writes
  std::uint16_t echo_value = 0;           ///< write single: value; write multiple: count
};

/// Parses one complete reply; an error string names what is wrong (CRC, length, address).
std::optional<Reply> parseReply(std::span<const std::uint8_t> frame, std::uint8_t address,
                                std::uint8_t function, std::string& error);

/// Modbus TCP (Modbus Messaging on TCP/IP, V1.0b): the same PDU behind the 7-byte MBAP header
/// (transaction id, protocol id 0, the length of what follows, unit id), no CRC.
inline constexpr std::size_t kMbapBytes = 7;
/// An RTU request (address, PDU, CRC) as a Modbus TCP request with `transaction`.
std::vector<std::uint8_t> rtuToTcp(std::span<const std::uint8_t> rtu, std::uint16_t transaction);
/// How many bytes follow a complete MBAP header (the PDU); 0 for a header that is not Modbus
/// (protocol id not 0, a length outside 2 ... 254).
std::size_t tcpPduLength(std::span<const std::uint8_t> header);
/// A Modbus TCP reply (header and PDU) as the RTU frame parseReply reads (its CRC computed).
std::vector<std::uint8_t> tcpToRtu(std::span<const std::uint8_t> adu);

/// The standard meaning of a Modbus exception code.
std::string exceptionText(std::uint8_t code);

}  // namespace tvac::drivers::f4t
