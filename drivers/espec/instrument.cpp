#include "drivers/espec/instrument.h"

namespace tvac::drivers {

Result<void> EspecChamber::setting(const std::string& text) {
  auto line = exchangeLine(lines_, espec::command(text, s_.address), s_.reply_timeout);
  if (!line) return line.error();
  const auto ack = espec::parseAck(*line);
  if (!ack) {
    Error e =
        makeError(ErrorCode::kBadFrame, connection() + ": '" + text + "' answered '" + *line + "'");
    noteError(e);
    return e;
  }
  if (!ack->ok) {
    Error e = makeError(ErrorCode::kDevice,
                        connection() + ": the chamber refused '" + text + "': " + ack->text);
    noteError(e);
    return e;
  }
  return {};
}

Result<Identity> EspecChamber::onConfigure() {
  if (auto f = transport().flush(); !f) return f.error();
  lines_.clear();
  auto mode = exchangeLine(lines_, espec::command("MODE?", s_.address), s_.reply_timeout);
  if (!mode) return mode.error();
  if (!espec::parseMode(*mode)) {
    return makeError(ErrorCode::kBadFrame,
                     connection() + ": MODE? answered '" + *mode + "', not an Espec mode");
  }
  auto temp = exchangeLine(lines_, espec::command("TEMP?", s_.address), s_.reply_timeout);
  if (!temp) return temp.error();
  const auto t = espec::parseTemp(*temp);
  if (!t) return makeError(ErrorCode::kBadFrame, connection() + ": TEMP? answered '" + *temp + "'");
  return Identity{"Espec", "P-300/SCP-220", "",
                  "mode " + *mode + ", limits " + std::to_string(t->low_limit_c) + " .. " +
                      std::to_string(t->high_limit_c) + " °C"};
}

Result<void> EspecChamber::onActivate() { return setting("MODE, CONSTANT"); }
Result<void> EspecChamber::onDeactivate() { return setting("MODE, STANDBY"); }

Result<ChamberReading> EspecChamber::read() {
  auto line = exchangeLine(lines_, espec::command("TEMP?", s_.address), s_.reply_timeout);
  if (!line) return line.error();
  const auto t = espec::parseTemp(*line);
  if (!t) {
    Error e = makeError(ErrorCode::kBadFrame, connection() + ": TEMP? answered '" + *line + "'");
    noteError(e);
    return e;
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

Result<void> EspecChamber::profile(ProfileAction) {
  return makeError(ErrorCode::kDevice,
                   connection() + ": stored programs are not supported on the Espec dialect");
}

}  // namespace tvac::drivers
