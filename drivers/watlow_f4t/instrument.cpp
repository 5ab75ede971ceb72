#include "drivers/watlow_f4t/instrument.h"

#include <cmath>

#include "drivers/transport/rtu_silence.h"

namespace tvac::drivers {
namespace {

bool isWholeFrame(std::span<const std::uint8_t> f) {
  if (f.size() < 5) return false;
  const auto crc = static_cast<std::uint16_t>(f[f.size() - 2] | (f[f.size() - 1] << 8));
  return f4t::crc16Modbus(f.first(f.size() - 2)) == crc;
}

}  // namespace

Result<std::vector<std::uint8_t>> WatlowF4t::exchangeTcp(const std::vector<std::uint8_t>& rtu,
                                                         std::uint16_t reg) {
  auto& t = transport();
  const std::uint16_t id = ++transaction_;
  ++counters_.requests;
  if (auto w = t.write(f4t::rtuToTcp(rtu, id), s_.reply_timeout); !w) return w.error();
  // Replies are matched by their transaction id: a late reply to an earlier request carries
  // that request's id and is dropped, so it can never be taken for this one's.
  const auto deadline = std::chrono::steady_clock::now() + s_.reply_timeout;
  std::vector<std::uint8_t> adu;
  std::size_t need = f4t::kMbapBytes;
  while (true) {
    while (adu.size() < need) {
      const auto left =
          std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return noAnswer(reg);
      std::uint8_t buf[300];
      auto r = t.read(std::span(buf, std::min(sizeof buf, need - adu.size())), left);
      if (!r) {
        if (r.error().code == ErrorCode::kTimeout) continue;  // the deadline check reports it
        return r.error();
      }
      adu.insert(adu.end(), buf, buf + *r);
      if (adu.size() == f4t::kMbapBytes) {
        const auto pdu = f4t::tcpPduLength(adu);
        if (pdu == 0) {
          // Not a Modbus header: the stream has no framing left to trust; start it again.
          (void)t.flush();
          return makeError(ErrorCode::kBadFrame,
                           t.name() + ": not a Modbus TCP reply (protocol id or length)");
        }
        need = f4t::kMbapBytes + pdu;
      }
    }
    const std::uint16_t got = static_cast<std::uint16_t>(adu[0] << 8 | adu[1]);
    if (got == id && adu[6] == s_.address) return f4t::tcpToRtu(adu);
    if (adu[6] == s_.address)
      ++counters_.late_replies;  // an earlier transaction's, after its request timed out
    else
      ++counters_.foreign_lines;  // another unit's
    adu.clear();
    need = f4t::kMbapBytes;
  }
}

Result<f4t::Reply> WatlowF4t::transactOnce(const std::vector<std::uint8_t>& request,
                                           std::uint8_t function, std::uint16_t reg) {
  if (s_.modbus_tcp) {
    auto reply = exchangeTcp(request, reg);
    if (!reply) return reply.error();
    return parsed(*reply, function, reg);
  }
  auto& t = transport();
  // A reply to a request that timed out can still come, with a valid CRC: wait for it (framed
  // by the length its function gives) and drop it, with whatever else is waiting.
  const std::uint8_t late_fn = late_function_;
  auto cleared = clearLine(s_.reply_timeout, [late_fn](std::string_view b) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(b.data());
    return b.size() >= 3 && b.size() >= f4t::replyLength(late_fn, std::span(p, b.size()));
  });
  if (!cleared) return cleared.error();
  ++counters_.requests;
  if (auto w = t.write(request, s_.reply_timeout); !w) return w.error();
  // RTU replies are framed by length, never by silence: a pty delivers bytes in bursts.
  std::vector<std::uint8_t> reply;
  const auto deadline = std::chrono::steady_clock::now() + s_.reply_timeout;
  std::size_t need = 3;
  while (reply.size() < need) {
    const auto left =
        std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      expectLateReply();
      late_function_ = function;
      return noAnswer(reg);
    }
    std::uint8_t buf[64];
    auto r = t.read(std::span(buf, std::min(sizeof buf, need - reply.size())), left);
    if (!r) {
      if (r.error().code == ErrorCode::kTimeout) continue;  // the deadline check reports it
      return r.error();
    }
    reply.insert(reply.end(), buf, buf + *r);
    if (reply.size() >= 3) need = f4t::replyLength(function, reply);
    if (need > 256) return makeError(ErrorCode::kBadFrame, t.name() + ": implausible reply length");
    if (reply.size() == need && reply[0] != s_.address && isWholeFrame(reply)) {
      // Another slave's reply on the bus (or one meant for another master): not ours; ours may
      // still come.
      ++counters_.foreign_lines;
      markSuspect();
      reply.clear();
      need = 3;
    }
  }
  // A frame right behind this one is a second reply to one request (a late one and ours): which
  // is which, no field of an RTU reply tells. Drop it; the next reading is confirmed.
  std::uint8_t extra[64];
  if (auto more = t.read(extra, Millis(0)); more) markSuspect();
  return parsed(reply, function, reg);
}

Result<f4t::Reply> WatlowF4t::parsed(const std::vector<std::uint8_t>& reply, std::uint8_t function,
                                     std::uint16_t reg) {
  std::string why;
  auto r = f4t::parseReply(reply, s_.address, function, why);
  if (!r) return makeError(ErrorCode::kBadFrame, connection() + ": " + why);
  if (r->exception) {
    return makeError(ErrorCode::kDevice, connection() + ": the F4T refused register " +
                                             std::to_string(reg) + ": " +
                                             f4t::exceptionText(*r->exception));
  }
  return *r;
}

Error WatlowF4t::noAnswer(std::uint16_t reg) const {
  return makeError(ErrorCode::kTimeout,
                   connection() + ": F4T at address " + std::to_string(s_.address) +
                       " did not answer for register " + std::to_string(reg) + " within " +
                       std::to_string(s_.reply_timeout.count()) + " ms");
}

Result<f4t::Reply> WatlowF4t::transact(const std::vector<std::uint8_t>& request,
                                       std::uint8_t function, std::uint16_t reg) {
  for (int attempt = 0;; ++attempt) {
    auto r = transactOnce(request, function, reg);
    if (r) return r;
    const auto code = r.error().code;
    const bool retry =
        (code == ErrorCode::kTimeout || code == ErrorCode::kBadFrame) && attempt < s_.retries;
    noteError(r.error());
    if (!retry) return r;
  }
}

Result<float> WatlowF4t::readFloat(std::uint16_t reg) {
  auto r = transact(f4t::readHoldingRequest(s_.address, reg, 2), f4t::kReadHolding, reg);
  if (!r) return r.error();
  if (r->registers.size() != 2) {
    return makeError(ErrorCode::kBadFrame,
                     connection() + ": expected 2 registers from " + std::to_string(reg));
  }
  return f4t::registersToFloat(r->registers[0], r->registers[1]);
}

Result<std::uint16_t> WatlowF4t::readRegister(std::uint16_t reg) {
  auto r = transact(f4t::readHoldingRequest(s_.address, reg, 1), f4t::kReadHolding, reg);
  if (!r) return r.error();
  if (r->registers.size() != 1) {
    return makeError(ErrorCode::kBadFrame,
                     connection() + ": expected 1 register from " + std::to_string(reg));
  }
  return r->registers[0];
}

Result<void> WatlowF4t::writeFloat(std::uint16_t reg, float value) {
  auto r = transact(f4t::writeFloatRequest(s_.address, reg, value), f4t::kWriteMultiple, reg);
  if (!r) return r.error();
  if (r->echo_register != reg || r->echo_value != 2) {
    return makeError(ErrorCode::kBadFrame,
                     connection() + ": write echo does not match register " + std::to_string(reg));
  }
  return {};
}

Result<void> WatlowF4t::writeRegister(std::uint16_t reg, std::uint16_t value) {
  auto r = transact(f4t::writeSingleRequest(s_.address, reg, value), f4t::kWriteSingle, reg);
  if (!r) return r.error();
  if (r->echo_register != reg || r->echo_value != value) {
    return makeError(ErrorCode::kBadFrame,
                     connection() + ": write echo does not match register " + std::to_string(reg));
  }
  return {};
}

Result<Identity> WatlowF4t::onConfigure() {
  // The native map has no model register: the loop-1 set-point range answering as floats is
  // the identification (and a plausibility check of the map).
  auto low = readFloat(f4t::loopRegister(f4t::kRangeLow, s_.temperature_loop));
  if (!low) return low.error();
  auto high = readFloat(f4t::loopRegister(f4t::kRangeHigh, s_.temperature_loop));
  if (!high) return high.error();
  if (!(*low < *high)) {
    return makeError(ErrorCode::kBadFrame, connection() + ": set-point range [" +
                                               std::to_string(*low) + ", " + std::to_string(*high) +
                                               "] is not plausible for an F4T loop");
  }
  Identity id;
  id.vendor = "Watlow";
  id.model = "F4T";
  id.serial = "address " + std::to_string(s_.address);
  id.firmware = "loop " + std::to_string(s_.temperature_loop) + " range " + std::to_string(*low) +
                " .. " + std::to_string(*high);
  return id;
}

Result<void> WatlowF4t::onActivate() {
  if (auto r = writeRegister(f4t::loopRegister(f4t::kLoopMode, s_.temperature_loop), f4t::kAuto);
      !r)
    return r;
  if (controlsPressure()) {
    if (auto r = writeRegister(f4t::loopRegister(f4t::kLoopMode, s_.pressure_loop), f4t::kAuto); !r)
      return r;
  }
  return {};
}

Result<ChamberReading> WatlowF4t::read() {
  // Four registers, each its own request: a reply late by one register shifts every value of
  // the read. Two reads agree when the set points are the same and the process values within
  // what the chamber does in the moment between them.
  return confirmed<ChamberReading>(
      [&] { return readOnce(); },
      [](const ChamberReading& a, const ChamberReading& b) {
        auto same = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
        auto near = [](double x, double y) {
          return (std::isnan(x) && std::isnan(y)) || std::abs(x - y) <= 0.5;
        };
        return same(a.air_setpoint_c, b.air_setpoint_c) &&
               same(a.pressure_setpoint_kpa, b.pressure_setpoint_kpa) && near(a.air_c, b.air_c) &&
               near(a.pressure_kpa, b.pressure_kpa);
      },
      "chamber", Millis(30));
}

Result<ChamberReading> WatlowF4t::readOnce() {
  ChamberReading c;
  auto pv = readFloat(f4t::loopRegister(f4t::kProcessValue, s_.temperature_loop));
  if (!pv) return pv.error();
  auto sp = readFloat(f4t::loopRegister(f4t::kWorkingSetPoint, s_.temperature_loop));
  if (!sp) return sp.error();
  c.air_c = *pv;
  c.air_setpoint_c = *sp;
  if (controlsPressure()) {
    auto ppv = readFloat(f4t::loopRegister(f4t::kProcessValue, s_.pressure_loop));
    if (!ppv) return ppv.error();
    auto psp = readFloat(f4t::loopRegister(f4t::kWorkingSetPoint, s_.pressure_loop));
    if (!psp) return psp.error();
    c.pressure_kpa = *ppv;
    c.pressure_setpoint_kpa = *psp;
  }
  return c;
}

Result<void> WatlowF4t::setTemperature(double setpoint_c) {
  return writeFloat(f4t::loopRegister(f4t::kSetPoint, s_.temperature_loop),
                    static_cast<float>(setpoint_c));
}

Result<void> WatlowF4t::setPressure(double setpoint_kpa) {
  if (!controlsPressure()) {
    return makeError(ErrorCode::kDevice,
                     connection() + ": this F4T is configured without a pressure loop");
  }
  return writeFloat(f4t::loopRegister(f4t::kSetPoint, s_.pressure_loop),
                    static_cast<float>(setpoint_kpa));
}

Result<void> WatlowF4t::setRamp(int loop, std::optional<double> rate_per_minute) {
  if (loop != 1 && loop != 2) {
    return makeError(ErrorCode::kDevice,
                     connection() + ": loop " + std::to_string(loop) + " does not exist");
  }
  if (!rate_per_minute) return writeRegister(f4t::loopRegister(f4t::kRampAction, loop), f4t::kOff);
  if (auto r = writeRegister(f4t::loopRegister(f4t::kRampScale, loop), f4t::kPerMinute); !r)
    return r;
  if (auto r =
          writeFloat(f4t::loopRegister(f4t::kRampRate, loop), static_cast<float>(*rate_per_minute));
      !r) {
    return r;
  }
  return writeRegister(f4t::loopRegister(f4t::kRampAction, loop), f4t::kRampSetPoint);
}

Result<void> WatlowF4t::profile(ProfileAction action, int number, int step) {
  switch (action) {
    case ProfileAction::kStart:
      if (number < 1 || number > 40 || step < 1 || step > 250) {
        return makeError(ErrorCode::kDevice,
                         connection() + ": profile " + std::to_string(number) + " step " +
                             std::to_string(step) +
                             " is not a stored F4T profile (1-40, steps 1-250)");
      }
      if (auto r = writeRegister(f4t::kProfileToStart, static_cast<std::uint16_t>(number)); !r)
        return r;
      if (auto r = writeRegister(f4t::kProfileStartStep, static_cast<std::uint16_t>(step)); !r)
        return r;
      return writeRegister(f4t::kProfileStartAction, f4t::kStart);
    case ProfileAction::kPause:
      return writeRegister(f4t::kProfileAction, f4t::kPause);
    case ProfileAction::kResume:
      return writeRegister(f4t::kProfileAction, f4t::kResume);
    case ProfileAction::kTerminate:
      return writeRegister(f4t::kProfileAction, f4t::kTerminate);
  }
  return {};
}

Result<SafeStateReadback> WatlowF4t::enterSafeState(double temperature_c, double pressure_kpa) {
  SafeStateReadback b;
  // 1. End a running profile first: its end action (User, Off or Hold) acts on termination and
  //    would otherwise replace the safe set points or switch the loops off.
  auto state = readRegister(f4t::kProfileState);
  if (!state || *state == f4t::kRunning || *state == f4t::kPause) {
    if (auto r = profile(ProfileAction::kTerminate); !r) b.notes.push_back(r.error().message);
  }
  // 2. Every loop under automatic control, 3. the safe set points.
  std::vector<int> loops{s_.temperature_loop};
  if (controlsPressure()) loops.push_back(s_.pressure_loop);
  for (const int loop : loops) {
    if (auto r = writeRegister(f4t::loopRegister(f4t::kLoopMode, loop), f4t::kAuto); !r)
      return r.error();
  }
  if (auto r = setTemperature(temperature_c); !r) return r.error();
  if (controlsPressure()) {
    if (auto r = setPressure(pressure_kpa); !r) return r.error();
  }
  // 4. What the controller holds now.
  auto sp = readFloat(f4t::loopRegister(f4t::kSetPoint, s_.temperature_loop));
  if (!sp) return sp.error();
  b.air_setpoint_c = *sp;
  if (controlsPressure()) {
    auto psp = readFloat(f4t::loopRegister(f4t::kSetPoint, s_.pressure_loop));
    if (!psp) return psp.error();
    b.pressure_setpoint_kpa = *psp;
  }
  b.controlling = true;
  for (const int loop : loops) {
    auto mode = readRegister(f4t::loopRegister(f4t::kLoopMode, loop));
    if (!mode) return mode.error();
    const std::string name = *mode == f4t::kAuto     ? "auto"
                             : *mode == f4t::kManual ? "manual"
                             : *mode == f4t::kOff    ? "off"
                                                     : std::to_string(*mode);
    b.mode += (b.mode.empty() ? "" : ", ") + ("loop " + std::to_string(loop) + " " + name);
    b.controlling = b.controlling && *mode == f4t::kAuto;
  }
  auto after = readRegister(f4t::kProfileState);
  if (!after) return after.error();
  if (*after == f4t::kRunning || *after == f4t::kPause) {
    b.controlling = false;
    b.mode += ", profile still " + std::string(*after == f4t::kRunning ? "running" : "paused");
  }
  return b;
}

DriverInfo watlowF4tDriver() {
  Capabilities caps;
  caps.pressure_loop = true;
  caps.stored_profiles = true;
  return {"watlow-f4t",
          Role::kChamber,
          "Watlow F4T, Modbus RTU or TCP (loop 1 air °C, loop 2 pressure kPa)",
          {9600, 8, 'N', 1},
          caps,
          [](const Connection& c, const DriverOptions& o) -> std::unique_ptr<Instrument> {
            F4tSettings s;
            if (o.reply_timeout.count() > 0) s.reply_timeout = o.reply_timeout;
            // On the LAN the F4T speaks Modbus TCP (its port 502): no line, no silence.
            if (c.kind == TransportKind::kTcp) {
              s.modbus_tcp = true;
              return std::make_unique<WatlowF4t>(makeTransport(c), s);
            }
            // Modbus RTU frames need their silent interval, from the line's baud rate. A
            // pseudo-terminal has no line rate: it gets the interval only when its string names
            // one (a bridge to a real line, or a peer that frames by silence).
            if (c.kind == TransportKind::kPty && !c.baud_given)
              return std::make_unique<WatlowF4t>(makeTransport(c), s);
            return std::make_unique<WatlowF4t>(
                std::make_unique<RtuSilenceTransport>(makeTransport(c), c.settings.baud), s);
          },
          F4tSettings{}.reply_timeout};
}

}  // namespace tvac::drivers
