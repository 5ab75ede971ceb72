#pragma once
/// Numbers as text for tables, progress lines and help: fixed decimals with "-" for a value that
/// is not there (NaN), or the shortest form ("%g").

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

}  // namespace tvac
