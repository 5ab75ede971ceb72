#pragma once
/// Keysight DAQ970A / DAQ973A data acquisition system (and the 34970A / 34972A before it) as a
/// thermocouple scanner, SCPI (PROTOCOLS.md; Keysight DAQ970A/DAQ973A Programming Guide):
///
///     CONF:TEMP TC,T,(@101)                      a type-T thermocouple on channel 101
///     SENS:TEMP:TRAN:TC:RJUN:TYPE INT,(@101)     the module's own reference junction
///     SENS:TEMP:NPLC 1,(@101)                    one power-line cycle of integration
///     UNIT:TEMP C,(@101)
///     ROUT:SCAN (@101)
///     FORM:READ:CHAN ON / FORM:READ:TIME ON / FORM:READ:TIME:TYPE REL / FORM:READ:UNIT OFF
///     SYST:ERR?   -> +0,"No error"               after configuring (CONF resets the format)
///     READ?       -> +2.01234560E+01,101,+1.700E-02   a scan: value, channel, time per channel
///
/// The order of the channel and the time within each reading is the DAQ970A guide's (value,
/// channel, time); the 34970A guide shows value, time, channel: both are read (the channel is
/// the field written as a whole number). An open thermocouple reads +9.9E+37 (overload).
/// Pure: text in, values out.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tvac::drivers::daq970a {

/// Channels are slot * 100 + channel: slots 1-3, channels 1-40 (a DAQM901A has 20 two-wire).
inline constexpr int kFirstChannel = 101;
inline constexpr int kLastChannel = 340;
bool validChannel(int channel);

struct IdentityFields {
  std::string maker, model, serial, firmware;
};
/// "Keysight Technologies,DAQ970A,MY58000123,A.03.02-..." (or Agilent's 34970A, 34972A).
std::optional<IdentityFields> parseIdentity(std::string_view line);

/// The commands that make `channel` a type-`tc` thermocouple in °C and the scan list, with the
/// reading format the driver reads (in order; none has a reply).
std::vector<std::string> configureCommands(int channel, char tc);

struct ScanReading {
  double value = 0.0;
  int channel = 0;
  double time_s = 0.0;  ///< since the start of the scan
};
/// A READ? or FETC? reply: readings of three fields each, in either order of channel and time.
std::optional<std::vector<ScanReading>> parseScan(std::string_view line);
/// An overload (an open thermocouple, a reading out of range): +9.9E+37.
bool overload(double value);

struct SystemError {
  int code = 0;
  std::string message;
};
/// `+0,"No error"`, `-113,"Undefined header"`.
std::optional<SystemError> parseSystemError(std::string_view line);

}  // namespace tvac::drivers::daq970a
