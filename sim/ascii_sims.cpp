// Simulated ASCII instruments (PROTOCOLS.md), each with its own line handling and formatting:
// Espec P-300/SCP-220, Pfeiffer TPG 26x, Fluke/Hart 1529, and the payload's telemetry stream.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "sim/device.h"
#include "sim/server.h"

namespace tvac::sim {
namespace {

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
  while (!s.empty() && s.front() == ' ') s.erase(s.begin());
  return s;
}

std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

/// Splits incoming bytes into lines on CR or LF (or both), keeping a partial line.
class Lines {
 public:
  template <typename F>
  void feed(std::string_view in, F&& on_line) {
    for (char c : in) {
      if (c == '\r' || c == '\n') {
        if (!buf_.empty()) on_line(std::string(buf_));
        buf_.clear();
      } else if (buf_.size() < 256) {
        buf_.push_back(c);
      }
    }
  }
  void clear() { buf_.clear(); }

 private:
  std::string buf_;
};

// ---- Espec ----
class EspecSim final : public DeviceSim {
 public:
  explicit EspecSim(World& w) : w_(w) {}
  std::string onBytes(std::string_view in, double t_s) override {
    std::string out;
    lines_.feed(in, [&](std::string line) {
      // Warming up after a restart: the controller refuses everything for a while.
      out += (t_s < ready_at_s_ ? std::string("NA:CONT NOT READY-1") : reply(trim(line))) + "\r\n";
    });
    return out;
  }
  std::string errorReply(std::string_view) override { return "NA:CONT NOT READY-1\r\n"; }
  /// Of the right shape: a TEMP? reply 5 K off (another instant's, as a late reply is), or a
  /// stale echo, the confirmation of a set point long gone.
  std::string unsolicited(double) override {
    odd_ = !odd_;
    if (odd_) return "OK:TEMP,S17.0\r\n";
    return fmt("%.1f", w_.air_c() + 5.0) + "," + fmt("%.1f", w_.airSetpoint()) + ",180.0,-70.0\r\n";
  }
  /// The set point survives (it is stored); control does not: the controller comes up in
  /// STANDBY after its warm-up, refusing everything until then.
  void powerCycle(double t_s) override {
    mode_ = "STANDBY";
    ready_at_s_ = t_s + warm_up_s_;
    lines_.clear();
  }
  void setWarmUp(double s) override { warm_up_s_ = s; }

 private:
  std::string reply(std::string line) {
    // An RS-485 address prefix "1," is accepted and dropped.
    if (line.size() > 2 && std::isdigit(static_cast<unsigned char>(line[0])) && line[1] == ',')
      line = line.substr(2);
    const std::string u = upper(line);
    if (!stuck_) pv_ = w_.air_c();
    if (u == "TEMP?") {
      return fmt("%.1f", pv_) + "," + fmt("%.1f", w_.airSetpoint()) + ",180.0,-70.0";
    }
    if (u == "MON?") return fmt("%.1f", pv_) + ",," + mode_ + ",0";
    if (u == "MODE?") return mode_;
    if (u == "ALARM?") return "0";
    if (u.starts_with("TEMP,")) {
      std::string v = trim(u.substr(5));
      if (v.empty() || v[0] != 'S') return "NA:PARA ERR";
      char* end = nullptr;
      const double sp = std::strtod(v.c_str() + 1, &end);
      if (end == v.c_str() + 1 || *end != '\0') return "NA:PARA ERR";
      if (sp < -70.0 || sp > 180.0) return "NA:DATA OUT OF RANGE";
      w_.setAirSetpoint(sp);
      return "OK:TEMP,S" + fmt("%.1f", sp);
    }
    if (u.starts_with("MODE,")) {
      const std::string m = trim(u.substr(5));
      if (m != "OFF" && m != "STANDBY" && m != "CONSTANT" && m != "RUN") return "NA:PARA ERR";
      mode_ = m;
      return "OK:MODE," + m;
    }
    return "NA:CMD ERR";
  }
  World& w_;
  Lines lines_;
  std::string mode_ = "STANDBY";
  double pv_ = 0.0;
  double ready_at_s_ = -1.0;
  double warm_up_s_ = 5.0;
  bool odd_ = false;
};

// ---- Pfeiffer TPG 26x ----
class TpgSim final : public DeviceSim {
 public:
  explicit TpgSim(World& w) : w_(w) {}

  std::string onBytes(std::string_view in, double t_s) override {
    std::string out;
    for (char c : in) {
      streaming_ = false;  // any character ends the power-up stream
      if (c == 0x05) {     // ENQ: the data of the last accepted request, measured now
        out += data(t_s) + "\r\n";
      } else if (c == 0x03) {  // ETX: clear the input buffer
        line_.clear();
      } else if (c == '\r' || c == '\n') {
        if (!line_.empty()) out += accept(upper(line_));
        line_.clear();
      } else if (line_.size() < 64) {
        line_.push_back(c);
      }
    }
    return out;
  }

  std::string poll(double t_s) override {
    if (!streaming_ || t_s < next_stream_s_) return {};
    next_stream_s_ = t_s + 1.0;
    return pressureText() + "\r\n";
  }

  void onReconnect(double t_s) override {
    streaming_ = true;  // a controller coming back powers up streaming
    next_stream_s_ = t_s;
    line_.clear();
    last_.clear();  // no accepted request: an ENQ now gets a NAK
  }
  /// Of the right shape: a reading of 1.5 times the pressure and 10 kPa more (another gauge's,
  /// another instant's), as a stream or a late reply brings one.
  std::string unsolicited(double) override {
    const double kpa = 1.5 * w_.pressure_kpa() + 10.0;
    const double v = unit_ == 0 ? kpa * 10.0 : unit_ == 1 ? kpa / 0.133322368 : kpa * 1000.0;
    return "0," + fmt("%+.4E", v) + "\r\n";
  }

  std::string errorReply(std::string_view) override { return std::string("\x15\r\n"); }

 private:
  std::string accept(const std::string& m) {
    const std::string base = m.substr(0, m.find(','));
    if (base == "PR1" || base == "PR2" || base == "TID" || base == "ERR" || base == "PRX") {
      last_ = base;
      return "\x06\r\n";
    }
    if (base == "UNI") {
      if (m.size() > 4) {
        const char u = m[4];
        if (m.size() != 5 || u < '0' || u > '2') return nak();
        unit_ = u - '0';
      }
      last_ = "UNI";
      return "\x06\r\n";
    }
    return nak();
  }
  std::string nak() {
    error_ = "0001";
    return "\x15\r\n";
  }
  std::string pressureText() {
    if (!stuck_) kpa_ = w_.gauge_kpa();
    const double v = unit_ == 0 ? kpa_ * 10.0 : unit_ == 1 ? kpa_ / 0.133322368 : kpa_ * 1000.0;
    return "0," + fmt("%+.4E", v);
  }
  std::string data(double) {
    if (last_.empty()) return "\x15";
    if (last_ == "PR1" || last_ == "PR2") return pressureText();
    if (last_ == "PRX") return pressureText() + ",5,+0.0000E+00";
    if (last_ == "UNI") return std::to_string(unit_);
    if (last_ == "TID") return "PKR,noSEn";
    if (last_ == "ERR") {
      std::string e = error_;
      error_ = "0000";
      return e;
    }
    return "0000";
  }
  World& w_;
  std::string line_, last_, error_ = "0000";
  int unit_ = 0;  // mbar
  bool streaming_ = true;
  double next_stream_s_ = 0.0;
  double kpa_ = 0.0;
};

// ---- Fluke/Hart 1529 ----
class Fluke1529Sim final : public DeviceSim {
 public:
  explicit Fluke1529Sim(World& w) : w_(w) {}
  std::string onBytes(std::string_view in, double t_s) override {
    std::string out;
    lines_.feed(in, [&](std::string line) { out += handle(upper(trim(line)), t_s); });
    return out;
  }
  std::string errorReply(std::string_view) override { return "-113,\"Undefined header\"\r\n"; }
  /// Another channel's reading, as a late reply to an earlier request would be.
  /// Another channel's reading, or (every second time) one of the right shape: this channel,
  /// the current stamp, 5 K off.
  std::string unsolicited(double t_s) override {
    odd_ = !odd_;
    if (odd_) return stamped(last_channel_ % 4 + 1, false, t_s);
    const double keep = value_[last_channel_ - 1];
    value_[last_channel_ - 1] = keep + 5.0;
    auto line = stamped(last_channel_, true, t_s);
    value_[last_channel_ - 1] = keep;
    return line;
  }
  /// FORM:STAM is 0 at power-up: the stamps (and the new flags) are gone.
  void powerCycle(double) override {
    stamp_ = false;
    lines_.clear();
  }

 private:
  std::string stamped(int ch, bool fresh, double t_s) const {
    const long secs = static_cast<long>(t_s) + 14 * 3600;  // a clock starting at 14:00:00
    char buf[96];
    std::snprintf(buf, sizeof buf, "%d,%d,%.4f,C,%ld,%ld,%ld,2026,12,13\r\n", fresh ? 1 : 0, ch,
                  value_[ch - 1], (secs / 3600) % 24, (secs / 60) % 60, secs % 60);
    return buf;
  }
  std::string handle(const std::string& cmd, double t_s) {
    if (cmd == "*IDN?") return "HART,1529,A1B2C3,1.20\r\n";
    if (cmd == "FORM:STAM ON") {
      stamp_ = true;
      return {};
    }
    if (cmd == "FORM:STAM OFF") {
      stamp_ = false;
      return {};
    }
    if (cmd == "UNIT:TEMP C") return {};
    if (cmd == "SYST:ERR?") {
      std::string e = error_;
      error_ = "0,\"No error\"";
      return e + "\r\n";
    }
    if (cmd.starts_with("FETC?")) {
      const std::string arg = trim(cmd.substr(5));
      const int ch = arg.empty() ? 1 : std::atoi(arg.c_str());
      if (ch < 1 || ch > 4) {
        error_ = "-222,\"Data out of range\"";
        return {};
      }
      // The 1529 measures each channel about once a second.
      const long sample = static_cast<long>(std::floor(t_s));
      const bool fresh = sample != last_sample_[ch - 1];
      if (fresh && !stuck_) value_[ch - 1] = w_.probe_c() + 0.01 * (ch - 1);
      last_sample_[ch - 1] = sample;
      last_channel_ = ch;
      if (!stamp_) return fmt("%.4f", value_[ch - 1]) + "\r\n";
      return stamped(ch, fresh, t_s);
    }
    error_ = "-113,\"Undefined header\"";
    return {};
  }
  World& w_;
  Lines lines_;
  bool stamp_ = false;
  std::string error_ = "0,\"No error\"";
  long last_sample_[4] = {-1, -1, -1, -1};
  double value_[4] = {0, 0, 0, 0};
  int last_channel_ = 1;
  bool odd_ = false;
};

// ---- payload telemetry ----
std::uint16_t ccittFalse(const std::string& s) {
  std::uint16_t c = 0xFFFF;
  for (unsigned char byte : s) {
    c ^= static_cast<std::uint16_t>(byte << 8);
    for (int b = 0; b < 8; ++b)
      c = (c & 0x8000) ? static_cast<std::uint16_t>((c << 1) ^ 0x1021)
                       : static_cast<std::uint16_t>(c << 1);
  }
  return c;
}

class PayloadSim final : public DeviceSim {
 public:
  PayloadSim(World& w, double rate_hz) : w_(w), period_s_(1.0 / rate_hz) {}
  /// Commands from the bench ($TVC lines, docs/protocols.md): HEAT and LOAD, checked by their
  /// CRC; anything else is ignored (the payload has nothing to answer with but its frames).
  std::string onBytes(std::string_view bytes, double t_s) override {
    for (char ch : bytes) {
      if (ch == '$') line_.clear();
      if (ch == '\n' || ch == '\r') {
        if (!line_.empty()) take(line_, t_s);
        line_.clear();
        continue;
      }
      if (line_.size() < 128) line_ += ch;
    }
    return {};
  }
  std::string errorReply(std::string_view) override { return {}; }
  double nextDue() const override { return next_s_; }
  /// The payload streamed into the void while nobody listened: those frames are gone (their
  /// sequence numbers too), the next one is the next after the reconnection.
  void onReconnect(double t_s) override {
    while (next_s_ <= t_s) {
      next_s_ += period_s_;
      ++seq_;
    }
  }
  std::string poll(double t_s) override {
    std::string out;
    while (next_s_ <= t_s) {
      out += frame(next_s_);
      next_s_ += period_s_;
    }
    return out;
  }
  /// The payload boots again: its sequence and its clock start from zero.
  void powerCycle(double t_s) override {
    boot_s_ = t_s;
    seq_ = 0;
    first_ = true;
    next_s_ = t_s + period_s_;
  }

 private:
  std::string frame(double t_s) {
    for (const auto& p : pending_) {
      if (p.heat)
        w_.commandHeater(p.power_w, t_s + p.duration_s);
      else
        w_.setTestLoad(p.power_w, t_s + p.duration_s);
    }
    pending_.clear();
    for (int i = 0; i < 4 && i < w_.nodes(); ++i) {
      if (!stuck_ || (stuck_channel_ >= 0 && stuck_channel_ != i)) t_[i] = w_.payloadSensor(i);
    }
    const double q = w_.heater_w();
    std::uint16_t status = first_ ? 0x0100 : 0;
    if (q >= 3.999) status |= 0x0020;
    if (w_.heaterCommanded()) status |= 0x0040;
    if (w_.testLoadOn()) status |= 0x0080;
    first_ = false;
    char body[160];
    double reported[4] = {t_[0], t_[1], t_[2], t_[3]};  // a spike is in this frame only
    if (spike_channel_ >= 0 && spike_channel_ < 4) {
      reported[spike_channel_] += spike_c_;
      spike_channel_ = -1;
    }
    std::snprintf(body, sizeof body, "TVP,%u,%llu,%.3f,%.3f,%.3f,%.3f,%.3f,%04X", seq_++,
                  static_cast<unsigned long long>(std::llround((t_s - boot_s_) * 1000.0)),
                  reported[0], reported[1], reported[2], reported[3], q, status);
    char crc[8];
    std::snprintf(crc, sizeof crc, "%04X", ccittFalse(body));
    return std::string("$") + body + "*" + crc + "\r\n";
  }
  void take(const std::string& line, double t_s) {
    // "$TVC,<seq>,HEAT|LOAD,<power>,<duration>*<crc>"
    const auto star = line.find('*');
    if (line.rfind("$TVC,", 0) != 0 || star == std::string::npos || star + 5 != line.size()) return;
    const std::string body = line.substr(1, star - 1);
    char crc[8];
    std::snprintf(crc, sizeof crc, "%04X", ccittFalse(body));
    if (line.compare(star + 1, 4, crc) != 0) return;
    unsigned seq = 0;
    char what[8] = {0};
    double power = 0.0, duration = 0.0;
    if (std::sscanf(body.c_str(), "TVC,%u,%4[A-Z],%lf,%lf", &seq, what, &power, &duration) != 4)
      return;
    if (!(power >= 0.0 && power <= 10.0 && duration >= 0.0 && duration <= 86400.0)) return;
    // Applied at the next frame, which reports it: a frame's heater power is what the heater
    // gives until the frame after (the telemetry's meaning), so a command never acts unreported.
    (void)t_s;
    const std::string kind = what;
    if (kind != "HEAT" && kind != "LOAD") return;
    pending_.push_back({kind == "HEAT", power, duration});
  }
  struct Pending {
    bool heat;
    double power_w, duration_s;
  };
  std::vector<Pending> pending_;
  World& w_;
  std::string line_;
  double period_s_;
  double next_s_ = 0.0;
  double boot_s_ = 0.0;
  std::uint32_t seq_ = 0;
  bool first_ = true;
  double t_[4] = {0, 0, 0, 0};
};

}  // namespace

std::unique_ptr<DeviceSim> makeEspecSim(World& w, const SimOptions&) {
  return std::make_unique<EspecSim>(w);
}
std::unique_ptr<DeviceSim> makeTpgSim(World& w, const SimOptions&) {
  return std::make_unique<TpgSim>(w);
}
std::unique_ptr<DeviceSim> makeFluke1529Sim(World& w, const SimOptions&) {
  return std::make_unique<Fluke1529Sim>(w);
}
std::unique_ptr<DeviceSim> makePayloadSim(World& w, const SimOptions& o) {
  return std::make_unique<PayloadSim>(w, o.payload_rate_hz);
}

}  // namespace tvac::sim
