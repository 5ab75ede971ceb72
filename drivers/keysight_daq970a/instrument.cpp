#include "drivers/keysight_daq970a/instrument.h"

#include <cmath>

#include "drivers/keysight_daq970a/protocol.h"

namespace tvac::drivers {

Result<Identity> Daq970a::onConfigure() {
  lines_.clear();
  configured_ = 0;
  auto idn = retryOnce([&] {
    return query(
        lines_, "*IDN?\n", s_.reply_timeout, [](std::string_view) { return true; }, "*IDN?");
  });
  if (!idn) return idn.error();
  const auto parsed = daq970a::parseIdentity(*idn);
  if (!parsed) {
    return makeError(ErrorCode::kBadFrame, connection() + ": *IDN? answered " + quoted(*idn) +
                                               ", not a Keysight DAQ970A/DAQ973A or 34970A/34972A");
  }
  if (auto r = send("*CLS\n", s_.reply_timeout); !r) return r.error();
  return Identity{parsed->maker, parsed->model, parsed->serial, parsed->firmware};
}

Result<void> Daq970a::configureChannel(int channel) {
  configured_ = 0;  // until the instrument has taken all of it, the scan list is not known
  // An empty error queue first (a refusal before leaves its errors there), then the commands.
  if (auto r = send("*CLS\n", s_.reply_timeout); !r) return r;
  for (const auto& command : daq970a::configureCommands(channel, s_.thermocouple)) {
    if (auto r = send(command + "\n", s_.reply_timeout); !r) return r;
  }
  // The error queue says whether the instrument took all of it (a channel without a module, a
  // module that cannot measure temperature).
  auto err = query(
      lines_, "SYST:ERR?\n", s_.reply_timeout,
      [](std::string_view l) { return daq970a::parseSystemError(l).has_value(); }, "SYST:ERR?");
  if (!err) return err.error();
  const auto e = daq970a::parseSystemError(*err);
  if (e->code != 0) {
    Error refused =
        makeError(ErrorCode::kDevice,
                  connection() + ": configuring channel " + std::to_string(channel) +
                      " as a thermocouple: " + std::to_string(e->code) + " " + e->message);
    noteError(refused);
    return refused;
  }
  configured_ = channel;
  return {};
}

Result<ThermometerReading> Daq970a::read(int channel) {
  if (!daq970a::validChannel(channel)) {
    return makeError(ErrorCode::kDevice, connection() + ": channel " + std::to_string(channel) +
                                             " does not exist (slot 1-3, channel 1-40: 101 ... "
                                             "340)");
  }
  if (configured_ != channel) {
    if (auto r = configureChannel(channel); !r) return r.error();
  }
  // Two scans a moment apart agree within what the air does in a moment.
  return confirmed<ThermometerReading>(
      [&] { return readOnce(channel); },
      [](const ThermometerReading& a, const ThermometerReading& b) {
        return std::abs(a.temperature_c - b.temperature_c) <= 1.5;
      },
      "reference", Millis(30));
}

Result<ThermometerReading> Daq970a::readOnce(int channel) {
  auto shape = [&](std::string_view l) {
    const auto scan = daq970a::parseScan(l);
    return scan && scan->size() == 1 && scan->front().channel == channel;
  };
  auto line = query(lines_, "READ?\n", s_.reply_timeout, shape, "READ?");
  if (!line) {
    // A scan that does not answer may be one the instrument no longer has (a restart clears
    // its configuration and scan list: READ? then answers nothing, an error is queued). A slow
    // reply and a restart look the same from here, and configuring is harmless: the next read
    // configures the channel again either way.
    if (line.error().code == ErrorCode::kTimeout) configured_ = 0;
    return line.error();
  }
  const auto r = daq970a::parseScan(*line)->front();
  if (daq970a::overload(r.value)) {
    Error e = makeError(ErrorCode::kDevice, connection() + ": channel " + std::to_string(channel) +
                                                " reads an overload (+9.9E+37): is the "
                                                "thermocouple open or unplugged?");
    noteError(e);
    return e;
  }
  ThermometerReading t;
  t.channel = channel;
  t.temperature_c = r.value;
  t.fresh = true;  // READ? starts a scan: a new measurement every time
  return t;
}

DriverInfo daq970aDriver() {
  Capabilities caps;
  caps.first_channel = daq970a::kFirstChannel;
  caps.last_channel = daq970a::kLastChannel;
  return {"keysight-daq970a",
          Role::kThermometer,
          "Keysight DAQ970A / 34970A thermocouple scanner, SCPI (LAN port 5025 or RS-232)",
          {57600, 8, 'N', 1},
          caps,
          [](const Connection& c, const DriverOptions& o) -> std::unique_ptr<Instrument> {
            Daq970aSettings s;
            if (o.reply_timeout.count() > 0) s.reply_timeout = o.reply_timeout;
            return std::make_unique<Daq970a>(makeTransport(c), s);
          },
          Daq970aSettings{}.reply_timeout};
}

}  // namespace tvac::drivers
