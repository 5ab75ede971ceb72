#pragma once
/// Espec P-300 / SCP-220 ASCII dialect (PROTOCOLS.md): one command line, one reply line, CR LF
/// both ways; settings answer "OK:<echo>" or "NA:<reason>". RS-485 prefixes an address ("1,").

#include <optional>
#include <string>
#include <string_view>

namespace tvac::drivers::espec {

/// "TEMP?\r\n", or "1,TEMP?\r\n" with an RS-485 address (0 for none).
std::string command(std::string_view text, int address = 0);
/// "TEMP, S-40.0": the set-point command for a temperature, one decimal.
std::string setTemperature(double celsius);

struct TempStatus {
  double process_c = 0.0, setpoint_c = 0.0, high_limit_c = 0.0, low_limit_c = 0.0;
};
/// "23.5,25.0,100.0,-40.0" (TEMP?).
std::optional<TempStatus> parseTemp(std::string_view line);

enum class Mode { kOff, kStandby, kConstant, kRun };
std::optional<Mode> parseMode(std::string_view line);
const char* modeName(Mode m);

struct Monitor {
  double process_c = 0.0;
  Mode mode = Mode::kOff;
  int alarms = 0;
};
/// "25.0,,CONSTANT,0" (MON?: temperature, humidity (empty without), mode, alarm count).
std::optional<Monitor> parseMonitor(std::string_view line);

/// A reply to a setting: ok with the echo, or refused with the device's reason.
struct Ack {
  bool ok = false;
  std::string text;  ///< the echo after "OK:" or the reason after "NA:"
};
std::optional<Ack> parseAck(std::string_view line);
/// True if an OK: echo names `command` (spaces and letter case aside): "TEMP,S25.0" echoes
/// "TEMP, S25.0"; an echo of another command or value does not.
bool echoes(std::string_view echo, std::string_view command);

}  // namespace tvac::drivers::espec
