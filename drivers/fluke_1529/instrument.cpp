#include "drivers/fluke_1529/instrument.h"

#include <cmath>

namespace tvac::drivers {

Result<void> Fluke1529::sendSettings() {
  if (auto r = send(fluke1529::kStampOn, s_.reply_timeout); !r) return r;
  return send(fluke1529::kUnitCelsius, s_.reply_timeout);
}

Result<Identity> Fluke1529::onConfigure() {
  lines_.clear();
  auto idn = retryOnce([&] {
    return query(
        lines_, fluke1529::kIdentify, s_.reply_timeout, [](std::string_view) { return true; },
        "*IDN?");
  });
  if (!idn) return idn.error();
  const auto parsed = fluke1529::parseIdentity(*idn);
  if (!parsed) {
    return makeError(ErrorCode::kBadFrame, connection() + ": *IDN? answered " + quoted(*idn) +
                                               ", not a Hart/Fluke identity");
  }
  if (auto r = sendSettings(); !r) return r.error();
  for (long& s : last_stamp_) s = -1;
  return Identity{parsed->maker, parsed->model, parsed->serial, parsed->firmware};
}

Result<ThermometerReading> Fluke1529::read(int channel) {
  if (channel < 1 || channel > fluke1529::kChannels) {
    return makeError(ErrorCode::kDevice, connection() + ": channel " + std::to_string(channel) +
                                             " does not exist (1-4)");
  }
  // The readout measures each channel once a second: two readings a moment apart are the same
  // one (the second no longer flagged new) or, across a second, one second apart and within
  // what the air does in a second.
  return confirmed<ThermometerReading>(
      [&] { return readOnce(channel); },
      [](const ThermometerReading& a, const ThermometerReading& b) {
        if (a.device_time_s == b.device_time_s) return a.temperature_c == b.temperature_c;
        return b.device_time_s - a.device_time_s <= 1.0 &&
               std::abs(a.temperature_c - b.temperature_c) <= 1.5;
      },
      "reference", Millis(30));
}

Result<ThermometerReading> Fluke1529::readOnce(int channel) {
  long& last = last_stamp_[channel - 1];
  // A reply to this request: stamped, this channel, not older than the last one taken (a late
  // reply to an earlier request is); or a bare number, from a readout that lost its settings.
  auto shape = [&](std::string_view l) {
    if (fluke1529::parseNumber(l)) return true;
    const auto r = fluke1529::parseStamped(l);
    return r && r->channel == channel && fluke1529::stampSeconds(*r) >= last;
  };
  const std::string what = "FETC? " + std::to_string(channel);
  auto line = query(lines_, fluke1529::fetchCommand(channel), s_.reply_timeout, shape, what);
  if (!line) return line.error();
  if (fluke1529::parseNumber(*line)) {
    // Powered up again on a live line: FORM:STAM (and perhaps the unit) went back to defaults.
    ++counters_.reasserted;
    if (auto r = sendSettings(); !r) return r.error();
    line = query(lines_, fluke1529::fetchCommand(channel), s_.reply_timeout, shape, what);
    if (!line) return line.error();
    if (fluke1529::parseNumber(*line)) {
      Error e =
          makeError(ErrorCode::kBadFrame, connection() + ": FETC? still answers " + quoted(*line) +
                                              " without its stamp after FORM:STAM ON");
      noteError(e);
      return e;
    }
  }
  const auto r = fluke1529::parseStamped(*line);
  last = fluke1529::stampSeconds(*r);
  ThermometerReading t;
  t.channel = channel;
  t.temperature_c = *fluke1529::toCelsius(r->value, r->unit);
  t.fresh = r->fresh;
  t.device_time_s = static_cast<double>(last);
  return t;
}

DriverInfo fluke1529Driver() {
  return {"fluke-1529",
          Role::kThermometer,
          "Fluke/Hart 1529 Chub-E4 thermometer readout",
          {9600, 8, 'N', 1},
          {},
          [](const Connection& c, const DriverOptions& o) -> std::unique_ptr<Instrument> {
            Fluke1529Settings s;
            if (o.reply_timeout.count() > 0) s.reply_timeout = o.reply_timeout;
            return std::make_unique<Fluke1529>(makeTransport(c), s);
          },
          Fluke1529Settings{}.reply_timeout};
}

}  // namespace tvac::drivers
