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

}  // namespace tvac
