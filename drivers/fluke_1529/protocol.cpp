#include "drivers/fluke_1529/protocol.h"

#include <charconv>
#include <vector>

namespace tvac::drivers::fluke1529 {
namespace {

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const auto at = s.find(sep, start);
    out.push_back(
        s.substr(start, at == std::string_view::npos ? std::string_view::npos : at - start));
    if (at == std::string_view::npos) return out;
    start = at + 1;
  }
}

template <typename T>
bool number(std::string_view s, T& out) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

std::string fetchCommand(int channel) { return "FETC? " + std::to_string(channel) + "\n"; }

std::optional<StampedReading> parseStamped(std::string_view line) {
  const auto f = split(line, ',');
  if (f.size() != 10) return std::nullopt;
  StampedReading r;
  int fresh = 0;
  if (!number(f[0], fresh) || (fresh != 0 && fresh != 1)) return std::nullopt;
  r.fresh = fresh == 1;
  if (!number(f[1], r.channel) || r.channel < 1 || r.channel > kChannels) return std::nullopt;
  if (!number(f[2], r.value)) return std::nullopt;
  if (f[3].size() != 1) return std::nullopt;
  r.unit = f[3][0];
  if (!toCelsius(0.0, r.unit)) return std::nullopt;
  int* fields[] = {&r.hour, &r.minute, &r.second, &r.year, &r.month, &r.day};
  for (int i = 0; i < 6; ++i) {
    if (!number(f[4 + i], *fields[i])) return std::nullopt;
  }
  return r;
}

long stampSeconds(const StampedReading& r) {
  // Days from civil (Howard Hinnant's algorithm), so that a month or year end orders correctly.
  const long y = r.year - (r.month <= 2 ? 1 : 0);
  const long era = (y >= 0 ? y : y - 399) / 400;
  const long yoe = y - era * 400;
  const long mp = (r.month + 9) % 12;
  const long doy = (153 * mp + 2) / 5 + r.day - 1;
  const long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const long days = era * 146097 + doe - 719468;  // since 1970-01-01
  return days * 86400L + r.hour * 3600L + r.minute * 60L + r.second;
}

std::optional<double> parseNumber(std::string_view line) {
  double v = 0.0;
  if (line.find(',') != std::string_view::npos || !number(line, v)) return std::nullopt;
  return v;
}

std::optional<double> toCelsius(double value, char unit) {
  switch (unit) {
    case 'C':
      return value;
    case 'F':
      return (value - 32.0) * 5.0 / 9.0;
    case 'K':
      return value - 273.15;
    default:
      return std::nullopt;
  }
}

std::optional<Identity> parseIdentity(std::string_view line) {
  const auto f = split(line, ',');
  if (f.size() != 4) return std::nullopt;
  return Identity{std::string(f[0]), std::string(f[1]), std::string(f[2]), std::string(f[3])};
}

}  // namespace tvac::drivers::fluke1529
