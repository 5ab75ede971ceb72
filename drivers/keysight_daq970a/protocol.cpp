#include "drivers/keysight_daq970a/protocol.h"

#include <charconv>
#include <cmath>

#include "common/split.h"

namespace tvac::drivers::daq970a {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\r' || s.front() == '\n'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\r' || s.back() == '\n'))
    s.remove_suffix(1);
  return s;
}

bool number(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

bool whole(std::string_view s, int& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

bool validChannel(int channel) {
  const int slot = channel / 100, ch = channel % 100;
  return slot >= 1 && slot <= 3 && ch >= 1 && ch <= 40;
}

std::optional<IdentityFields> parseIdentity(std::string_view line) {
  const auto f = splitView(trim(line), ",");
  if (f.size() != 4) return std::nullopt;
  const std::string maker(trim(f[0])), model(trim(f[1]));
  const bool known =
      model == "DAQ970A" || model == "DAQ973A" || model == "34970A" || model == "34972A";
  if (!known ||
      (maker.find("Keysight") == std::string::npos && maker.find("Agilent") == std::string::npos &&
       maker.find("HEWLETT") == std::string::npos))
    return std::nullopt;
  return IdentityFields{maker, model, std::string(trim(f[2])), std::string(trim(f[3]))};
}

std::vector<std::string> configureCommands(int channel, char tc) {
  const std::string at = "(@" + std::to_string(channel) + ")";
  return {"CONF:TEMP TC," + std::string(1, tc) + "," + at,
          "SENS:TEMP:TRAN:TC:RJUN:TYPE INT," + at,
          "SENS:TEMP:NPLC 1," + at,
          "UNIT:TEMP C," + at,
          "ROUT:SCAN " + at,
          "FORM:READ:CHAN ON",
          "FORM:READ:TIME ON",
          "FORM:READ:TIME:TYPE REL",
          "FORM:READ:UNIT OFF",
          "FORM:READ:ALAR OFF"};
}

std::optional<std::vector<ScanReading>> parseScan(std::string_view line) {
  const auto f = splitView(trim(line), ",");
  if (f.empty() || f.size() % 3 != 0) return std::nullopt;
  std::vector<ScanReading> out;
  for (std::size_t i = 0; i < f.size(); i += 3) {
    ScanReading r;
    if (!number(trim(f[i]), r.value)) return std::nullopt;
    // The channel is the whole number of the two; the time has its decimal point.
    const auto a = trim(f[i + 1]), b = trim(f[i + 2]);
    int ch = 0;
    double t = 0.0;
    if (whole(a, ch) && number(b, t)) {
      r.channel = ch;
      r.time_s = t;
    } else if (whole(b, ch) && number(a, t)) {
      r.channel = ch;
      r.time_s = t;
    } else {
      return std::nullopt;
    }
    if (!validChannel(r.channel)) return std::nullopt;
    out.push_back(r);
  }
  return out;
}

bool overload(double value) { return std::abs(value) >= 9.0e37; }

std::optional<SystemError> parseSystemError(std::string_view line) {
  const auto l = trim(line);
  const auto comma = l.find(',');
  if (comma == std::string_view::npos) return std::nullopt;
  SystemError e;
  if (!whole(trim(l.substr(0, comma)), e.code)) return std::nullopt;
  auto m = trim(l.substr(comma + 1));
  if (m.size() >= 2 && m.front() == '"' && m.back() == '"') m = m.substr(1, m.size() - 2);
  e.message = std::string(m);
  return e;
}

}  // namespace tvac::drivers::daq970a
