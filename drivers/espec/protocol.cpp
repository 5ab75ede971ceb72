#include "drivers/espec/protocol.h"

#include <cctype>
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

std::optional<Monitor> parseMonitor(std::string_view line) {
  std::string_view f[4];
  std::size_t pos = 0;
  for (int i = 0; i < 4; ++i) {
    const auto comma = line.find(',', pos);
    if ((i < 3) != (comma != std::string_view::npos)) return std::nullopt;
    f[i] = line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
    pos = comma + 1;
  }
  Monitor m;
  auto t = f[0];
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  const auto r = std::from_chars(t.data(), t.data() + t.size(), m.process_c);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) return std::nullopt;
  const auto mode = parseMode(f[2]);
  if (!mode) return std::nullopt;
  m.mode = *mode;
  const auto a = std::from_chars(f[3].data(), f[3].data() + f[3].size(), m.alarms);
  if (f[3].empty() || a.ec != std::errc() || a.ptr != f[3].data() + f[3].size() || m.alarms < 0)
    return std::nullopt;
  return m;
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

bool echoes(std::string_view echo, std::string_view command) {
  auto normal = [](std::string_view v) {
    std::string out;
    for (const char c : v) {
      if (c == ' ') continue;
      out.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
    }
    return out;
  };
  return !echo.empty() && normal(echo) == normal(command);
}

}  // namespace tvac::drivers::espec
