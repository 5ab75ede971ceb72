#include "drivers/pfeiffer_tpg/protocol.h"

#include <charconv>

namespace tvac::drivers::tpg {

std::string command(std::string_view mnemonic) { return std::string(mnemonic) + "\r\n"; }

Handshake parseHandshake(std::string_view line) {
  if (line.size() == 1 && line[0] == kAck) return Handshake::kAcknowledged;
  if (line.size() == 1 && line[0] == kNak) return Handshake::kRefused;
  return Handshake::kOther;
}

const char* gaugeStatusText(GaugeStatus s) {
  switch (s) {
    case GaugeStatus::kOk:
      return "ok";
    case GaugeStatus::kUnderrange:
      return "underrange";
    case GaugeStatus::kOverrange:
      return "overrange";
    case GaugeStatus::kSensorError:
      return "sensor error";
    case GaugeStatus::kSensorOff:
      return "sensor off";
    case GaugeStatus::kNoSensor:
      return "no sensor";
    case GaugeStatus::kIdentificationError:
      return "identification error";
  }
  return "?";
}

std::optional<Reading> parseReading(std::string_view line) {
  if (line.size() < 3 || line[1] != ',' || line[0] < '0' || line[0] > '6') return std::nullopt;
  Reading r;
  r.status = static_cast<GaugeStatus>(line[0] - '0');
  auto v = line.substr(2);
  if (!v.empty() && v[0] == '+') v.remove_prefix(1);  // from_chars takes no leading '+'
  const auto res = std::from_chars(v.data(), v.data() + v.size(), r.value);
  if (res.ec != std::errc() || res.ptr != v.data() + v.size()) return std::nullopt;
  return r;
}

std::optional<Unit> parseUnit(std::string_view line) {
  if (line == "0") return Unit::kMbar;
  if (line == "1") return Unit::kTorr;
  if (line == "2") return Unit::kPa;
  return std::nullopt;
}

double toKpa(double value, Unit unit) {
  switch (unit) {
    case Unit::kMbar:
      return value * 0.1;
    case Unit::kTorr:
      return value * 0.133322368;
    case Unit::kPa:
      return value * 0.001;
  }
  return value;
}

std::optional<std::string> parseErrorWord(std::string_view line) {
  if (line.size() != 4) return std::nullopt;
  static constexpr const char* kText[] = {"controller error", "no hardware", "bad parameter",
                                          "syntax error"};
  std::string out;
  for (int i = 0; i < 4; ++i) {
    if (line[i] != '0' && line[i] != '1') return std::nullopt;
    if (line[i] == '1') out += (out.empty() ? "" : ", ") + std::string(kText[i]);
  }
  return out;
}

}  // namespace tvac::drivers::tpg
