// Simulated Espec P-300/SCP-220 chamber controller (PROTOCOLS.md): its ASCII commands and replies.

#include <cmath>
#include <cstdint>
#include <string>

#include "sim/ascii_lines.h"
#include "sim/device.h"
#include "sim/server.h"

namespace tvac::sim {
namespace {

using ascii::fmt;
using ascii::Lines;
using ascii::trim;
using ascii::upper;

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

}  // namespace

std::unique_ptr<DeviceSim> makeEspecSim(World& w, const SimOptions&) {
  return std::make_unique<EspecSim>(w);
}

}  // namespace tvac::sim
