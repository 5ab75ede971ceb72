// Simulated Fluke/Hart 1529 thermometer readout (PROTOCOLS.md): SCPI-like queries.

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

}  // namespace

std::unique_ptr<DeviceSim> makeFluke1529Sim(World& w, const SimOptions&) {
  return std::make_unique<Fluke1529Sim>(w);
}

}  // namespace tvac::sim
