#pragma once
/// Numbers as text for tables, progress lines and help: fixed decimals with "-" for a value that
/// is not there (NaN), or the shortest form ("%g"); and for files, the shortest text that reads
/// back as the same double.

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

namespace tvac {

inline std::string fixedText(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

inline std::string shortText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// The shortest text that reads back as exactly `v`, always with a '.' or an exponent so that
/// TOML reads it as a float ("2.0", "1e-07").
inline std::string exactText(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

/// Pads `s` to `width` code points, on the left (right-aligned) or on the right: "R²" lines up.
inline std::string padLeft(const std::string& s, std::size_t width) {
  std::size_t cps = 0;
  for (unsigned char c : s) cps += (c & 0xC0) != 0x80;
  return cps >= width ? s : std::string(width - cps, ' ') + s;
}

inline std::string padRight(const std::string& s, std::size_t width) {
  std::size_t cps = 0;
  for (unsigned char c : s) cps += (c & 0xC0) != 0x80;
  return cps >= width ? s : s + std::string(width - cps, ' ');
}

}  // namespace tvac
