#pragma once
/// The current time as the record and the reports write it: ISO 8601 in UTC, to the second
/// ("2026-12-15T19:34:26Z").

#include <ctime>
#include <string>

namespace tvac {

inline std::string utcNowText() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace tvac
