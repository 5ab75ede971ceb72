#include "drivers/pfeiffer_tpg/instrument.h"

namespace tvac::drivers {

Result<std::string> PfeifferTpg::request(std::string_view mnemonic, int stale_lines) {
  auto ack = exchangeLine(lines_, tpg::command(mnemonic), s_.reply_timeout);
  if (!ack) return ack;
  for (; stale_lines > 0 && tpg::parseHandshake(*ack) == tpg::Handshake::kOther; --stale_lines) {
    ack = exchangeLine(lines_, "", s_.reply_timeout);
    if (!ack) return ack;
  }
  const auto hs = tpg::parseHandshake(*ack);
  if (hs == tpg::Handshake::kRefused) {
    // Ask why; a failure to ask leaves the plain NAK.
    std::string why = "NAK";
    auto err_ack = exchangeLine(lines_, tpg::command("ERR"), s_.reply_timeout);
    if (err_ack && tpg::parseHandshake(*err_ack) == tpg::Handshake::kAcknowledged) {
      if (auto word = exchangeLine(lines_, std::string(1, tpg::kEnq), s_.reply_timeout)) {
        if (auto text = tpg::parseErrorWord(*word); text && !text->empty())
          why += " (" + *text + ")";
      }
    }
    Error e = makeError(ErrorCode::kDevice,
                        connection() + ": the TPG refused '" + std::string(mnemonic) + "': " + why);
    noteError(e);
    return e;
  }
  if (hs != tpg::Handshake::kAcknowledged) {
    Error e = makeError(ErrorCode::kBadFrame, connection() + ": expected ACK or NAK to '" +
                                                  std::string(mnemonic) + "', got '" + *ack + "'");
    noteError(e);
    return e;
  }
  return exchangeLine(lines_, std::string(1, tpg::kEnq), s_.reply_timeout);
}

Result<Identity> PfeifferTpg::onConfigure() {
  // At power-up the controller streams readings until it hears a character: ETX clears its
  // input, then both sides drop what is in flight.
  if (auto r = send(std::string(1, tpg::kEtx), s_.reply_timeout); !r) return r.error();
  if (auto f = transport().flush(); !f) return f.error();
  lines_.clear();
  // A reading already on its way when ETX arrived may still come in ahead of the ACK.
  auto types = request("TID", 3);
  if (!types) return types.error();
  auto unit = request("UNI");
  if (!unit) return unit.error();
  const auto u = tpg::parseUnit(*unit);
  if (!u) return makeError(ErrorCode::kBadFrame, connection() + ": UNI answered '" + *unit + "'");
  unit_ = *u;
  Identity id;
  id.vendor = "Pfeiffer";
  id.model = "TPG 26x";
  id.serial = "gauges " + *types;
  return id;
}

Result<GaugeReading> PfeifferTpg::read() {
  auto line = request(s_.gauge == 2 ? "PR2" : "PR1");
  if (!line) return line.error();
  const auto r = tpg::parseReading(*line);
  if (!r) {
    Error e =
        makeError(ErrorCode::kBadFrame, connection() + ": unreadable pressure '" + *line + "'");
    noteError(e);
    return e;
  }
  GaugeReading g;
  g.status = static_cast<int>(r->status);
  g.status_text = tpg::gaugeStatusText(r->status);
  if (r->status == tpg::GaugeStatus::kOk) g.pressure_kpa = tpg::toKpa(r->value, unit_);
  return g;
}

}  // namespace tvac::drivers
