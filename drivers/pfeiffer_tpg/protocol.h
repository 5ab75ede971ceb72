#pragma once
/// Pfeiffer TPG 261/262 (TPG 361/362 compatible) gauge controller protocol (PROTOCOLS.md).
/// The host sends "MNEMONIC[,params]\r\n"; the device answers ACK or NAK ("\x06\r\n" /
/// "\x15\r\n"); the host then sends ENQ (0x05) and the device answers "data\r\n". ETX (0x03)
/// clears the device's input buffer. Pure: strings in, values out.

#include <optional>
#include <string>
#include <string_view>

namespace tvac::drivers::tpg {

inline constexpr char kAck = 0x06;
inline constexpr char kNak = 0x15;
inline constexpr char kEnq = 0x05;
inline constexpr char kEtx = 0x03;

/// "PR1\r\n", "UNI,2\r\n".
std::string command(std::string_view mnemonic);

enum class Handshake { kAcknowledged, kRefused, kOther };
/// One line without its CR LF.
Handshake parseHandshake(std::string_view line);

/// Gauge status codes of PR1/PR2/PRX.
enum class GaugeStatus {
  kOk = 0,
  kUnderrange = 1,
  kOverrange = 2,
  kSensorError = 3,
  kSensorOff = 4,
  kNoSensor = 5,
  kIdentificationError = 6,
};
const char* gaugeStatusText(GaugeStatus s);

struct Reading {
  GaugeStatus status = GaugeStatus::kOk;
  double value = 0.0;  ///< in the controller's current unit
};
/// "0,+1.0000E+03" (PR1/PR2).
std::optional<Reading> parseReading(std::string_view line);

enum class Unit { kMbar = 0, kTorr = 1, kPa = 2 };
/// "0", "1", "2" (UNI).
std::optional<Unit> parseUnit(std::string_view line);
double toKpa(double value, Unit unit);

/// ERR reply "0000" .. : bits 1000 controller error, 0100 no hardware, 0010 bad parameter,
/// 0001 syntax error. Returns the text of every bit set, "" for "0000"; nullopt if malformed.
std::optional<std::string> parseErrorWord(std::string_view line);

}  // namespace tvac::drivers::tpg
