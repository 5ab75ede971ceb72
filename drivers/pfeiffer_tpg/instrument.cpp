#include "drivers/pfeiffer_tpg/instrument.h"

#include <algorithm>
#include <cmath>

namespace tvac::drivers {
namespace {

bool isHandshake(std::string_view line) {
  return tpg::parseHandshake(line) != tpg::Handshake::kOther;
}

}  // namespace

Result<std::string> PfeifferTpg::request(std::string_view mnemonic, const ReplyShape& shape) {
  const std::string name(mnemonic);
  const auto foreign_before = counters_.foreign_lines;
  auto ack = query(lines_, tpg::command(mnemonic), s_.reply_timeout, isHandshake, name);
  if (counters_.foreign_lines != foreign_before) stream_seen_ = true;
  if (!ack) return ack;
  if (tpg::parseHandshake(*ack) == tpg::Handshake::kRefused) {
    // Ask why; a failure to ask leaves the plain NAK.
    std::string why = "NAK";
    auto err_ack = query(lines_, tpg::command("ERR"), s_.reply_timeout, isHandshake, "ERR");
    if (err_ack && tpg::parseHandshake(*err_ack) == tpg::Handshake::kAcknowledged) {
      auto word = query(
          lines_, std::string(1, tpg::kEnq), s_.reply_timeout,
          [](std::string_view l) { return tpg::parseErrorWord(l).has_value(); }, "ERR");
      if (word) {
        if (auto text = tpg::parseErrorWord(*word); text && !text->empty())
          why += " (" + *text + ")";
      }
    }
    Error e =
        makeError(ErrorCode::kDevice, connection() + ": the TPG refused '" + name + "': " + why);
    noteError(e);
    return e;
  }
  // The data: of the mnemonic's shape. A handshake here (a NAK: the controller lost the request,
  // as after a restart between the mnemonic and ENQ) is a reply too, and an error.
  ++counters_.requests;
  if (auto w = writeText(transport(), std::string(1, tpg::kEnq), s_.reply_timeout); !w) {
    noteError(w.error());
    return w.error();
  }
  auto data = query(
      lines_, "", s_.reply_timeout, [&](std::string_view l) { return shape(l) || isHandshake(l); },
      name);
  if (!data) return data;
  if (isHandshake(*data)) {
    Error e = makeError(ErrorCode::kDevice, connection() + ": the TPG answered ENQ after '" + name +
                                                "' with a handshake, not data (did it restart?)");
    noteError(e);
    return e;
  }
  return data;
}

Result<void> PfeifferTpg::readUnit() {
  auto unit = request("UNI", [](std::string_view l) { return tpg::parseUnit(l).has_value(); });
  if (!unit) return unit.error();
  unit_ = *tpg::parseUnit(*unit);
  return {};
}

Result<Identity> PfeifferTpg::onConfigure() {
  // At power-up the controller streams readings until it hears a character: ETX clears its
  // input (and ends the stream); a reading already on its way is skipped as not a handshake.
  if (auto r = send(std::string(1, tpg::kEtx), s_.reply_timeout); !r) return r.error();
  lines_.clear();
  auto types = retryOnce([&] {
    return request("TID", [](std::string_view l) { return !tpg::parseReading(l).has_value(); });
  });
  if (!types) return types.error();
  if (auto u = retryOnce([&] { return readUnit(); }); !u) return u.error();
  stream_seen_ = false;
  Identity id;
  id.vendor = "Pfeiffer";
  id.model = "TPG 26x";
  id.serial = "gauges " + *types;
  return id;
}

Result<GaugeReading> PfeifferTpg::read() {
  // Two readings agree within 2 % (and 0.05 kPa): the gauge's noise and a pump-down's change in
  // the moment between them, far below what a reading of another instant is off by.
  return confirmed<GaugeReading>(
      [&] { return readOnce(); },
      [](const GaugeReading& a, const GaugeReading& b) {
        if (a.status != b.status) return false;
        if (!std::isfinite(a.pressure_kpa) || !std::isfinite(b.pressure_kpa)) return true;
        return std::abs(a.pressure_kpa - b.pressure_kpa) <=
               0.05 + 0.02 * std::max(std::abs(a.pressure_kpa), std::abs(b.pressure_kpa));
      },
      "pressure", Millis(30));
}

Result<GaugeReading> PfeifferTpg::readOnce() {
  const char* mnemonic = s_.gauge == 2 ? "PR2" : "PR1";
  auto isReading = [](std::string_view l) { return tpg::parseReading(l).has_value(); };
  auto line = request(mnemonic, isReading);
  if (!line) return line.error();
  if (stream_seen_) {
    // A controller that streams without being asked has restarted: its unit may have changed
    // under the reading just taken. Read the unit again, and the reading after it.
    stream_seen_ = false;
    ++counters_.reasserted;
    if (auto u = readUnit(); !u) return u.error();
    line = request(mnemonic, isReading);
    if (!line) return line.error();
  }
  const auto r = tpg::parseReading(*line);
  GaugeReading g;
  g.status = static_cast<int>(r->status);
  g.status_text = tpg::gaugeStatusText(r->status);
  if (r->status == tpg::GaugeStatus::kOk) g.pressure_kpa = tpg::toKpa(r->value, unit_);
  return g;
}

DriverInfo tpgDriver() {
  return {"pfeiffer-tpg",
          Role::kPressureGauge,
          "Pfeiffer TPG 261/262 (361/362) gauge controller",
          {9600, 8, 'N', 1},
          {},
          [](const Connection& c, const DriverOptions& o) -> std::unique_ptr<Instrument> {
            TpgSettings s;
            if (o.reply_timeout.count() > 0) s.reply_timeout = o.reply_timeout;
            return std::make_unique<PfeifferTpg>(makeTransport(c), s);
          },
          TpgSettings{}.reply_timeout};
}

}  // namespace tvac::drivers
