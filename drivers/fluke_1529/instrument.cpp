#include "drivers/fluke_1529/instrument.h"

namespace tvac::drivers {

Result<Identity> Fluke1529::onConfigure() {
  if (auto f = transport().flush(); !f) return f.error();
  lines_.clear();
  auto idn = exchangeLine(lines_, fluke1529::kIdentify, s_.reply_timeout);
  if (!idn) return idn.error();
  const auto parsed = fluke1529::parseIdentity(*idn);
  if (!parsed) {
    return makeError(ErrorCode::kBadFrame,
                     connection() + ": *IDN? answered '" + *idn + "', not a Hart/Fluke identity");
  }
  if (auto r = send(fluke1529::kStampOn, s_.reply_timeout); !r) return r.error();
  return Identity{parsed->maker, parsed->model, parsed->serial, parsed->firmware};
}

Result<ThermometerReading> Fluke1529::read(int channel) {
  if (channel < 1 || channel > fluke1529::kChannels) {
    return makeError(ErrorCode::kDevice, connection() + ": channel " + std::to_string(channel) +
                                             " does not exist (1-4)");
  }
  auto line = exchangeLine(lines_, fluke1529::fetchCommand(channel), s_.reply_timeout);
  if (!line) return line.error();
  const auto r = fluke1529::parseStamped(*line);
  if (!r || r->channel != channel) {
    Error e =
        makeError(ErrorCode::kBadFrame, connection() + ": unreadable reading '" + *line + "'");
    noteError(e);
    return e;
  }
  ThermometerReading t;
  t.channel = channel;
  t.temperature_c = *fluke1529::toCelsius(r->value, r->unit);
  t.fresh = r->fresh;
  return t;
}

}  // namespace tvac::drivers
