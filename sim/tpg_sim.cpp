// Simulated Pfeiffer TPG 26x gauge controller (PROTOCOLS.md): ENQ/ACK mnemonics and its continuous
// output.

#include <cmath>
#include <cstdint>
#include <string>

#include "sim/ascii_lines.h"
#include "sim/device.h"
#include "sim/server.h"

namespace tvac::sim {
namespace {

using ascii::fmt;
using ascii::upper;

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

}  // namespace

std::unique_ptr<DeviceSim> makeTpgSim(World& w, const SimOptions&) {
  return std::make_unique<TpgSim>(w);
}

}  // namespace tvac::sim
