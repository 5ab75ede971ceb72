// Simulated Watlow F4T: a Modbus RTU server on the native map (PROTOCOLS.md), loop 1 the
// chamber air (°C), loop 2 its pressure (kPa). Its own frame parser and CRC.

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <map>
#include <vector>

#include "sim/device.h"

namespace tvac::sim {
namespace {

// CRC-16/MODBUS, bit by bit (the drivers use Boost.CRC's table-driven form).
std::uint16_t crc(const std::uint8_t* p, std::size_t n) {
  std::uint16_t c = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int b = 0; b < 8; ++b)
      c = (c & 1) ? static_cast<std::uint16_t>((c >> 1) ^ 0xA001) : c >> 1;
  }
  return c;
}

std::string frame(std::vector<std::uint8_t> body) {
  const auto c = crc(body.data(), body.size());
  body.push_back(static_cast<std::uint8_t>(c & 0xFF));
  body.push_back(static_cast<std::uint8_t>(c >> 8));
  return std::string(body.begin(), body.end());
}

class F4tSim final : public DeviceSim {
 public:
  F4tSim(World& w, int address) : w_(w), address_(static_cast<std::uint8_t>(address)) {
    // Register storage for what the host may write; process values are computed on read.
    putFloat(2774, -70.0f), putFloat(2776, 180.0f);            // loop 1 set-point range
    putFloat(2774 + 160, 0.0f), putFloat(2776 + 160, 110.0f);  // loop 2
    putFloat(2782, static_cast<float>(w.airSetpoint()));
    putFloat(2782 + 160, static_cast<float>(w.pressureSetpoint()));
    regs_[2730] = regs_[2730 + 160] = 10;  // auto
    regs_[2794] = regs_[2794 + 160] = 62;  // ramp off
    regs_[2796] = regs_[2796 + 160] = 57;
    putFloat(2798, 0.0f), putFloat(2798 + 160, 0.0f);
    regs_[16558] = regs_[16560] = regs_[16562] = regs_[16566] = 0;
    regs_[16568] = 0;
    wsp_[0] = w.airSetpoint();
    wsp_[1] = w.pressureSetpoint();
  }

  void setTcp(bool tcp) override { tcp_ = tcp; }

  std::string onBytes(std::string_view in, double t_s) override {
    advanceRamp(t_s);  // answer with the working set point of this instant
    buf_.insert(buf_.end(), in.begin(), in.end());
    if (tcp_) return onTcp();
    std::string out;
    while (buf_.size() >= 8) {
      const std::uint8_t fn = buf_[1];
      std::size_t len = 8;
      if (fn == 0x10) {
        if (buf_.size() < 7) break;
        len = 9 + buf_[6];
      }
      if (buf_.size() < len) break;
      const std::vector<std::uint8_t> req(buf_.begin(), buf_.begin() + static_cast<long>(len));
      const std::uint16_t got = static_cast<std::uint16_t>(req[len - 2] | (req[len - 1] << 8));
      if (crc(req.data(), len - 2) != got) {
        buf_.clear();  // a real RTU slave drops a corrupt frame and waits for silence
        break;
      }
      buf_.erase(buf_.begin(), buf_.begin() + static_cast<long>(len));
      if (req[0] != address_) continue;  // another slave's request
      out += handle(req);
    }
    if (buf_.size() > 512) buf_.clear();
    return out;
  }

  /// Modbus TCP: each request behind its 7-byte MBAP header (transaction id, protocol 0, length,
  /// unit), answered behind a header with the same transaction id; no CRC. The PDU is handled as
  /// the RTU request it carries.
  std::string onTcp() {
    std::string out;
    while (buf_.size() >= 7) {
      const std::size_t length = static_cast<std::size_t>(buf_[4] << 8 | buf_[5]);
      if (buf_[2] != 0 || buf_[3] != 0 || length < 2 || length > 254) {
        buf_.clear();  // not Modbus: a real server closes; the stream is cleared here
        break;
      }
      if (buf_.size() < 6 + length) break;
      std::vector<std::uint8_t> rtu(buf_.begin() + 6, buf_.begin() + static_cast<long>(6 + length));
      const auto c = crc(rtu.data(), rtu.size());
      rtu.push_back(static_cast<std::uint8_t>(c & 0xFF));
      rtu.push_back(static_cast<std::uint8_t>(c >> 8));
      const std::uint8_t tid_hi = buf_[0], tid_lo = buf_[1];
      buf_.erase(buf_.begin(), buf_.begin() + static_cast<long>(6 + length));
      if (rtu[0] != address_ && rtu[0] != 0xFF) continue;  // 0xFF: "the unit on this socket"
      rtu[0] = address_;
      out += mbap(static_cast<std::uint16_t>(tid_hi << 8 | tid_lo), handle(rtu));
    }
    return out;
  }

  // The controller's own ramp: the working set point moves toward the set point at the ramp
  // rate; the chamber controls to the working set point.
  std::string poll(double t_s) override {
    advanceRamp(t_s);
    return {};
  }

  void advanceRamp(double t_s) {
    const double dt = last_s_ < 0.0 ? 0.0 : t_s - last_s_;
    last_s_ = t_s;
    if (regs_[16568] == 149) return;  // a running profile holds the working set points
    for (int loop = 0; loop < 2; ++loop) {
      const std::uint16_t off = static_cast<std::uint16_t>(160 * loop);
      const double sp = getFloat(static_cast<std::uint16_t>(2782 + off));
      double& wsp = wsp_[loop];
      if (regs_[static_cast<std::uint16_t>(2794 + off)] == 85) {
        const double per_s = getFloat(static_cast<std::uint16_t>(2798 + off)) /
                             (regs_[static_cast<std::uint16_t>(2796 + off)] == 39 ? 3600.0 : 60.0);
        const double step = per_s * dt;
        wsp = sp > wsp ? std::min(sp, wsp + step) : std::max(sp, wsp - step);
      } else {
        wsp = sp;
      }
      if (loop == 0)
        w_.setAirSetpoint(wsp);
      else
        w_.setPressureSetpoint(wsp);
    }
  }

  /// Another slave's reply on the bus (address 2, two registers): a valid frame, not ours.
  /// Of the right shape: a read reply from this address (99.0, a value no request asked for),
  /// as a reply late by a request looks.
  /// A frame nobody asked for, of the shape of a read's reply (99.0): on TCP behind a header of
  /// a transaction nobody sent.
  std::string unsolicited(double) override {
    const auto rtu = frame({address_, 0x03, 0x04, 0x00, 0x00, 0x42, 0xC6});
    return tcp_ ? mbap(0x7FFF, rtu) : rtu;
  }
  /// Someone at the panel starts stored profile 1.
  void startStoredProfile(double) override {
    if (regs_[16568] != 149) startProfile();
  }
  /// The profile that was running is gone; set points, loop modes and ramps are stored.
  void powerCycle(double) override {
    regs_[16568] = 0;
    buf_.clear();
  }
  void setEndAction(EndAction a) override { end_action_ = a; }

  std::string errorReply(std::string_view request) override {
    if (tcp_) {  // the request behind its MBAP header: the refusal behind one with its id
      const std::uint8_t fn = request.size() > 7 ? static_cast<std::uint8_t>(request[7]) : 0x03;
      const auto tid = request.size() > 1
                           ? static_cast<std::uint16_t>(static_cast<std::uint8_t>(request[0]) << 8 |
                                                        static_cast<std::uint8_t>(request[1]))
                           : std::uint16_t{0};
      return mbap(tid, exception(fn, 4));
    }
    const std::uint8_t fn = request.size() > 1 ? static_cast<std::uint8_t>(request[1]) : 0x03;
    return exception(fn, 4);
  }

  /// An RTU frame (unit, PDU, CRC) as Modbus TCP: the PDU behind an MBAP header with `tid`.
  static std::string mbap(std::uint16_t tid, const std::string& rtu) {
    const std::size_t pdu = rtu.size() - 2;  // the unit id and the PDU, the CRC dropped
    std::string out;
    out += static_cast<char>(tid >> 8);
    out += static_cast<char>(tid & 0xFF);
    out += '\0';
    out += '\0';
    out += static_cast<char>(pdu >> 8);
    out += static_cast<char>(pdu & 0xFF);
    return out + rtu.substr(0, pdu);
  }

 private:
  static std::uint16_t be16(const std::vector<std::uint8_t>& b, std::size_t at) {
    return static_cast<std::uint16_t>((b[at] << 8) | b[at + 1]);
  }
  void putFloat(std::uint16_t reg, float v) {
    const auto bits = std::bit_cast<std::uint32_t>(v);
    regs_[reg] = static_cast<std::uint16_t>(bits & 0xFFFF);
    regs_[static_cast<std::uint16_t>(reg + 1)] = static_cast<std::uint16_t>(bits >> 16);
  }
  float getFloat(std::uint16_t reg) const {
    const std::uint32_t bits =
        (static_cast<std::uint32_t>(regs_.at(reg + 1)) << 16) | regs_.at(reg);
    return std::bit_cast<float>(bits);
  }
  std::string exception(std::uint8_t fn, std::uint8_t code) const {
    return frame({address_, static_cast<std::uint8_t>(fn | 0x80), code});
  }

  // Live values: process values and working set points come from the world.
  void refresh() {
    if (!stuck_) {
      putFloat(2820, static_cast<float>(w_.air_c()));
      putFloat(2820 + 160, static_cast<float>(w_.pressure_kpa()));
    }
    putFloat(2810, static_cast<float>(wsp_[0]));
    putFloat(2810 + 160, static_cast<float>(wsp_[1]));
  }

  std::string handle(const std::vector<std::uint8_t>& req) {
    const std::uint8_t fn = req[1];
    const std::uint16_t reg = be16(req, 2);
    if (fn == 0x03) {
      const std::uint16_t count = be16(req, 4);
      if (count == 0 || count > 125) return exception(fn, 3);
      refresh();
      std::vector<std::uint8_t> body{address_, fn, static_cast<std::uint8_t>(2 * count)};
      for (std::uint16_t i = 0; i < count; ++i) {
        auto it = regs_.find(static_cast<std::uint16_t>(reg + i));
        if (it == regs_.end()) return exception(fn, 2);
        body.push_back(static_cast<std::uint8_t>(it->second >> 8));
        body.push_back(static_cast<std::uint8_t>(it->second & 0xFF));
      }
      return frame(body);
    }
    if (fn == 0x06) {
      const std::uint16_t value = be16(req, 4);
      if (!regs_.count(reg) || isFloatHalf(reg)) return exception(fn, 2);
      if (!writeWord(reg, value)) return exception(fn, 3);
      return frame(std::vector<std::uint8_t>(req.begin(), req.begin() + 6));
    }
    if (fn == 0x10) {
      const std::uint16_t count = be16(req, 4);
      if (count == 0 || req[6] != 2 * count) return exception(fn, 3);
      for (std::uint16_t i = 0; i < count; ++i) {
        if (!regs_.count(static_cast<std::uint16_t>(reg + i))) return exception(fn, 2);
      }
      if (count == 2 && isFloat(reg)) {
        const std::uint16_t lo = be16(req, 7), hi = be16(req, 9);
        const float v = std::bit_cast<float>((static_cast<std::uint32_t>(hi) << 16) | lo);
        if (!writeFloat(reg, v)) return exception(fn, 3);
      } else {
        for (std::uint16_t i = 0; i < count; ++i) {
          if (isFloat(static_cast<std::uint16_t>(reg + i)) ||
              !writeWord(static_cast<std::uint16_t>(reg + i), be16(req, 7 + 2 * i))) {
            return exception(fn, 3);
          }
        }
      }
      return frame(std::vector<std::uint8_t>(req.begin(), req.begin() + 6));
    }
    return exception(fn, 1);
  }

  static bool isFloat(std::uint16_t reg) {
    for (int base : {2774, 2776, 2782, 2798, 2810, 2820}) {
      if (reg == base || reg == base + 160) return true;
    }
    return false;
  }
  static bool isFloatHalf(std::uint16_t reg) {
    return isFloat(reg) || isFloat(static_cast<std::uint16_t>(reg - 1));
  }

  bool writeFloat(std::uint16_t reg, float v) {
    if (reg == 2782 || reg == 2782 + 160) {
      const std::uint16_t base = reg == 2782 ? 2774 : 2774 + 160;
      if (!(v >= getFloat(base) && v <= getFloat(static_cast<std::uint16_t>(base + 2))))
        return false;
      putFloat(reg, v);
      // A running profile drives the working set point: the static set point is stored only.
      // 2782 + 12 is the loop's ramp action: without a ramp the working set point follows at
      // once; with one, poll() moves it.
      if (regs_[16568] != 149 && regs_[static_cast<std::uint16_t>(reg + 12)] != 85) {
        wsp_[reg == 2782 ? 0 : 1] = v;
        if (reg == 2782) {
          w_.setAirSetpoint(v);
        } else {
          w_.setPressureSetpoint(v);
        }
      }
      return true;
    }
    if (reg == 2798 || reg == 2798 + 160) {
      if (v < 0.0f) return false;
      putFloat(reg, v);
      return true;
    }
    return false;  // ranges, process values and working set points are read-only here
  }

  bool writeWord(std::uint16_t reg, std::uint16_t v) {
    switch (reg) {
      case 2730:
      case 2730 + 160:
        if (v != 10 && v != 54 && v != 62) return false;
        break;
      case 16558:  // the profile to start: only profile 1 is stored here
        if (v != 1) return false;
        break;
      case 16560:  // its first step: profile 1 has one
        if (v != 1) return false;
        break;
      case 16562:
        if (v != 1782) return false;
        startProfile();
        break;
      case 16566:
        if (v != 146 && v != 147 && v != 148) return false;
        if (v == 148 && (regs_[16568] == 149 || regs_[16568] == 146)) endProfile();
        regs_[16568] = v == 146 ? 146 : v == 147 ? 149 : 0;
        break;
      case 16568:
        return false;  // read-only state
      default:
        break;
    }
    regs_[reg] = v;
    return true;
  }

  // Stored profile 1: one soak step at 15 °C and 90 kPa (what "Hold" leaves behind).
  static constexpr float kProfileAir = 15.0f, kProfilePressure = 90.0f;
  void setPoint(int loop, float v) {
    const auto reg = static_cast<std::uint16_t>(2782 + 160 * loop);
    putFloat(reg, v);
    wsp_[loop] = v;
    if (loop == 0)
      w_.setAirSetpoint(v);
    else
      w_.setPressureSetpoint(v);
  }
  void startProfile() {
    before_[0] = getFloat(2782);
    before_[1] = getFloat(2782 + 160);
    setPoint(0, kProfileAir);
    setPoint(1, kProfilePressure);
    regs_[16568] = 149;  // running
  }
  // Profile End Action, applied when a running profile is terminated.
  void endProfile() {
    switch (end_action_) {
      case EndAction::kUser:  // back to the set points from before the profile
        setPoint(0, before_[0]);
        setPoint(1, before_[1]);
        break;
      case EndAction::kOff:  // control off
        regs_[2730] = regs_[2730 + 160] = 62;
        break;
      case EndAction::kHold:  // the profile's last set points stay
        setPoint(0, kProfileAir);
        setPoint(1, kProfilePressure);
        break;
    }
  }

  World& w_;
  EndAction end_action_ = EndAction::kUser;
  float before_[2] = {20.0f, 100.0f};
  double wsp_[2] = {0.0, 0.0};
  double last_s_ = -1.0;
  std::uint8_t address_;
  std::map<std::uint16_t, std::uint16_t> regs_;
  std::vector<std::uint8_t> buf_;
  bool tcp_ = false;
};

}  // namespace

std::unique_ptr<DeviceSim> makeF4tSim(World& world, const SimOptions&) {
  return std::make_unique<F4tSim>(world, 1);  // the F4T's factory address
}

}  // namespace tvac::sim
