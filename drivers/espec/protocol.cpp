#include "drivers/espec/protocol.h"

#include <charconv>
#include <cstdio>

namespace tvac::drivers::espec {

std::string command(std::string_view text, int address) {
  std::string s = address > 0 ? std::to_string(address) + "," : "";
  return s + std::string(text) + "\r\n";
}

std::string setTemperature(double celsius) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "TEMP, S%.1f", celsius);
  return buf;
}

std::optional<TempStatus> parseTemp(std::string_view line) {
  double v[4];
  std::size_t pos = 0;
  for (int i = 0; i < 4; ++i) {
    const auto comma = line.find(',', pos);
    if ((i < 3) != (comma != std::string_view::npos)) return std::nullopt;
    auto field =
        line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
    if (!field.empty() && field.front() == '+') field.remove_prefix(1);
    const auto r = std::from_chars(field.data(), field.data() + field.size(), v[i]);
    if (field.empty() || r.ec != std::errc() || r.ptr != field.data() + field.size())
      return std::nullopt;
    pos = comma + 1;
  }
  return TempStatus{v[0], v[1], v[2], v[3]};
}

std::optional<Mode> parseMode(std::string_view line) {
  if (line == "OFF") return Mode::kOff;
  if (line == "STANDBY") return Mode::kStandby;
  if (line == "CONSTANT") return Mode::kConstant;
  if (line == "RUN") return Mode::kRun;
  return std::nullopt;
}

const char* modeName(Mode m) {
  switch (m) {
    case Mode::kOff:
      return "OFF";
    case Mode::kStandby:
      return "STANDBY";
    case Mode::kConstant:
      return "CONSTANT";
    case Mode::kRun:
      return "RUN";
  }
  return "?";
}

std::optional<Ack> parseAck(std::string_view line) {
  if (line.starts_with("OK:")) return Ack{true, std::string(line.substr(3))};
  if (line.starts_with("NA:")) return Ack{false, std::string(line.substr(3))};
  return std::nullopt;
}

}  // namespace tvac::drivers::espec
