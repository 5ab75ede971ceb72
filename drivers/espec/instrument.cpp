#include "drivers/espec/instrument.h"

#include <cmath>

namespace tvac::drivers {

template <typename T, typename Parse>
Result<T> EspecChamber::ask(const std::string& text, Parse parse) {
  auto line = query(
      lines_, espec::command(text, s_.address), s_.reply_timeout,
      [&](std::string_view l) { return parse(l).has_value() || l.starts_with("NA:"); }, text);
  if (!line) return line.error();
  if (line->starts_with("NA:")) {
    Error e = makeError(ErrorCode::kDevice,
                        connection() + ": the chamber refused '" + text + "': " + line->substr(3));
    noteError(e);
    return e;
  }
  return *parse(*line);
}

Result<void> EspecChamber::setting(const std::string& text) {
  auto line = query(
      lines_, espec::command(text, s_.address), s_.reply_timeout,
      [&](std::string_view l) {
        const auto ack = espec::parseAck(l);
        return ack && (!ack->ok || espec::echoes(ack->text, text));
      },
      text);
  if (!line) return line.error();
  const auto ack = espec::parseAck(*line);
  if (!ack->ok) {
    Error e = makeError(ErrorCode::kDevice,
                        connection() + ": the chamber refused '" + text + "': " + ack->text);
    noteError(e);
    return e;
  }
  return {};
}

Result<Identity> EspecChamber::onConfigure() {
  lines_.clear();
  auto mode = retryOnce([&] { return ask<espec::Mode>("MODE?", espec::parseMode); });
  if (!mode) return mode.error();
  auto temp = retryOnce([&] { return ask<espec::TempStatus>("TEMP?", espec::parseTemp); });
  if (!temp) return temp.error();
  return Identity{"Espec", "P-300/SCP-220", "",
                  std::string("mode ") + espec::modeName(*mode) + ", limits " +
                      std::to_string(temp->low_limit_c) + " .. " +
                      std::to_string(temp->high_limit_c) + " °C"};
}

Result<void> EspecChamber::onActivate() {
  return retryOnce([&] { return setting("MODE, CONSTANT"); });
}
Result<void> EspecChamber::onDeactivate() { return setting("MODE, STANDBY"); }

Result<ChamberReading> EspecChamber::read() {
  // Two readings agree when the set point is the same and the air within what it can do in the
  // moment between them (and the display's 0.1 K).
  return confirmed<ChamberReading>([&] { return readOnce(); },
                                   [](const ChamberReading& a, const ChamberReading& b) {
                                     return a.air_setpoint_c == b.air_setpoint_c &&
                                            std::abs(a.air_c - b.air_c) <= 0.5;
                                   },
                                   "TEMP?", Millis(30));
}

Result<ChamberReading> EspecChamber::readOnce() {
  auto t = ask<espec::TempStatus>("TEMP?", espec::parseTemp);
  if (!t) return t.error();
  if (state() == LifecycleState::kActive) {
    // An active chamber controls at its set point. One that restarted on a live line comes up
    // in STANDBY: put it back in CONSTANT, as activate() did.
    auto mon = ask<espec::Monitor>("MON?", espec::parseMonitor);
    if (!mon) return mon.error();
    if (mon->mode != espec::Mode::kConstant) {
      ++counters_.reasserted;
      if (auto r = setting("MODE, CONSTANT"); !r) return r.error();
    }
  }
  ChamberReading c;
  c.air_c = t->process_c;
  c.air_setpoint_c = t->setpoint_c;
  return c;
}

Result<void> EspecChamber::setTemperature(double setpoint_c) {
  return setting(espec::setTemperature(setpoint_c));
}

Result<void> EspecChamber::setPressure(double) {
  return makeError(ErrorCode::kDevice, connection() + ": the Espec dialect has no pressure loop");
}

Result<void> EspecChamber::profile(ProfileAction, int, int) {
  return makeError(ErrorCode::kDevice,
                   connection() + ": stored programs are not supported on the Espec dialect");
}

Result<SafeStateReadback> EspecChamber::enterSafeState(double temperature_c, double) {
  // CONSTANT first: it ends a running program, whose end would otherwise move the set point.
  if (auto r = retryOnce([&] { return setting("MODE, CONSTANT"); }); !r) return r.error();
  if (auto r = retryOnce([&] { return setTemperature(temperature_c); }); !r) return r.error();
  auto temp = retryOnce([&] { return ask<espec::TempStatus>("TEMP?", espec::parseTemp); });
  if (!temp) return temp.error();
  auto mode = retryOnce([&] { return ask<espec::Mode>("MODE?", espec::parseMode); });
  if (!mode) return mode.error();
  SafeStateReadback b;
  b.air_setpoint_c = temp->setpoint_c;
  b.mode = espec::modeName(*mode);
  b.controlling = *mode == espec::Mode::kConstant;
  return b;
}

DriverInfo especDriver() {
  return {"espec",
          Role::kChamber,
          "Espec P-300 / SCP-220 ASCII dialect (temperature only)",
          {9600, 8, 'N', 1},
          {},
          [](const Connection& c, const DriverOptions& o) -> std::unique_ptr<Instrument> {
            EspecSettings s;
            if (o.reply_timeout.count() > 0) s.reply_timeout = o.reply_timeout;
            return std::make_unique<EspecChamber>(makeTransport(c), s);
          },
          EspecSettings{}.reply_timeout};
}

}  // namespace tvac::drivers
