#pragma once
/// Fluke/Hart 1529 "Chub-E4" thermometer readout, SCPI-style ASCII (PROTOCOLS.md). Commands end
/// in CR or LF; with FORM:STAM ON a FETC? reply carries a "new reading" flag, the channel, the
/// value, its unit and a time stamp; FETC? repeats stale readings, so only new ones are used.

#include <optional>
#include <string>
#include <string_view>

namespace tvac::drivers::fluke1529 {

inline constexpr int kChannels = 4;

/// "FETC? 1\n"; channel 1-4.
std::string fetchCommand(int channel);
inline constexpr std::string_view kStampOn = "FORM:STAM ON\n";
inline constexpr std::string_view kIdentify = "*IDN?\n";
inline constexpr std::string_view kUnitCelsius = "UNIT:TEMP C\n";

struct StampedReading {
  bool fresh = false;  ///< the 'new' flag: not read before
  int channel = 0;
  double value = 0.0;
  char unit = 'C';  ///< C, F or K
  int hour = 0, minute = 0, second = 0, year = 0, month = 0, day = 0;
};

/// "1,1,-39.8712,C,14,5,35,2026,12,13".
std::optional<StampedReading> parseStamped(std::string_view line);

/// The reading's time stamp as seconds since 1970-01-01 (for ordering readings; no time zones).
long stampSeconds(const StampedReading& r);

/// A bare reading, as FETC? answers with FORM:STAM OFF: "10.5573".
std::optional<double> parseNumber(std::string_view line);

/// The value in °C for a unit letter (C, F, K); nullopt for another letter.
std::optional<double> toCelsius(double value, char unit);

struct Identity {
  std::string maker, model, serial, firmware;
};
/// "HART,1529,A1B2C3,1.20" (*IDN? reply).
std::optional<Identity> parseIdentity(std::string_view line);

}  // namespace tvac::drivers::fluke1529
