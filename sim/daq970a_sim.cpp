// Simulated Keysight DAQ970A thermocouple scanner (PROTOCOLS.md; the Programming Guide's SCPI
// subset the driver uses): configuration by channel list, the scan list, the reading format,
// the error queue, and READ? scanning the list. Channel 101 reads the reference probe (the air
// near the payload, lagging it); every other channel the chamber's air, offset by 0.1 K per
// channel (a thermocouple elsewhere in the chamber).

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "sim/ascii_lines.h"
#include "sim/device.h"
#include "sim/server.h"

namespace tvac::sim {
namespace {

using ascii::Lines;
using ascii::trim;
using ascii::upper;

/// "(@101,103:105)" -> 101, 103, 104, 105; empty when it is no channel list.
std::vector<int> channelList(const std::string& s) {
  std::vector<int> out;
  const auto open = s.find("(@"), close = s.find(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return out;
  std::string list = s.substr(open + 2, close - open - 2);
  std::size_t start = 0;
  while (start <= list.size()) {
    const auto comma = list.find(',', start);
    const auto item =
        list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto colon = item.find(':');
    const int a = std::atoi(item.c_str());
    const int b = colon == std::string::npos ? a : std::atoi(item.c_str() + colon + 1);
    for (int ch = a; ch <= b && ch - a < 120; ++ch) {
      if (ch / 100 < 1 || ch / 100 > 3 || ch % 100 < 1 || ch % 100 > 20) return {};  // DAQM901A
      out.push_back(ch);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

class Daq970aSim final : public DeviceSim {
 public:
  explicit Daq970aSim(World& w) : w_(w) {}
  std::string onBytes(std::string_view in, double t_s) override {
    std::string out;
    lines_.feed(in, [&](std::string line) { out += handle(trim(line)); });
    (void)t_s;  // each READ? scans the world as it is now
    return out;
  }
  std::string errorReply(std::string_view) override { return {}; }  // SCPI: no reply, an error
  /// A scan nobody asked for, of the right shape: the first channel of the list, 5 K off.
  std::string unsolicited(double) override {
    const int ch = scan_.empty() ? 101 : scan_.front();
    char b[80];
    std::snprintf(b, sizeof b, "%+.8E,%d,%+.3E\n", last_[ch] + 5.0, ch, 0.0);
    return b;
  }
  /// Powered up again: the configuration and format are gone (as after *RST).
  void powerCycle(double) override {
    configured_.clear();
    scan_.clear();
    channel_tag_ = time_tag_ = false;
    lines_.clear();
  }

 private:
  void push(int code, const char* message) {
    char b[96];
    std::snprintf(b, sizeof b, "%+d,\"%s\"", code, message);
    if (errors_.size() < 20) errors_.push_back(b);
  }

  std::string handle(const std::string& line) {
    const std::string cmd = upper(line);
    if (cmd.empty()) return {};
    if (cmd == "*IDN?") return "Keysight Technologies,DAQ970A,MY58000123,A.03.02-01.00-02.01\n";
    if (cmd == "*CLS") {
      errors_.clear();
      return {};
    }
    if (cmd == "SYST:ERR?") {
      if (errors_.empty()) return "+0,\"No error\"\n";
      const auto e = errors_.front();
      errors_.erase(errors_.begin());
      return e + "\n";
    }
    if (cmd.starts_with("CONF:TEMP TC,")) {
      const auto list = channelList(cmd);
      if (list.empty()) {
        push(-221, "Settings conflict");
        return {};
      }
      for (int ch : list) configured_.insert(ch);
      channel_tag_ = time_tag_ = false;  // CONFigure turns the reading format off
      return {};
    }
    if (cmd.starts_with("SENS:TEMP:") || cmd.starts_with("UNIT:TEMP C")) {
      if (channelList(cmd).empty()) push(-221, "Settings conflict");
      return {};
    }
    if (cmd.starts_with("ROUT:SCAN ")) {
      scan_ = channelList(cmd);
      for (int ch : scan_) {
        if (!configured_.count(ch)) {
          push(-221, "Settings conflict");
          scan_.clear();
          break;
        }
      }
      return {};
    }
    if (cmd.starts_with("FORM:READ:CHAN ")) {
      channel_tag_ = cmd.ends_with(" ON") || cmd.ends_with(" 1");
      return {};
    }
    if (cmd.starts_with("FORM:READ:TIME ")) {
      time_tag_ = cmd.ends_with(" ON") || cmd.ends_with(" 1");
      return {};
    }
    if (cmd == "FORM:READ:TIME:TYPE REL" || cmd == "FORM:READ:UNIT OFF" ||
        cmd == "FORM:READ:ALAR OFF")
      return {};
    if (cmd == "READ?" || cmd == "FETC?") {
      if (scan_.empty()) {
        push(-221, "Settings conflict");  // no scan list: no reply, an error
        return {};
      }
      std::string out;
      double at = 0.0;
      for (int ch : scan_) {
        const double v =
            stuck_ ? last_[ch] : (ch == 101 ? w_.probe_c() : w_.air_c() + 0.1 * (ch % 100 - 1));
        last_[ch] = v;
        char b[80];
        if (channel_tag_ && time_tag_)
          std::snprintf(b, sizeof b, "%+.8E,%d,%+.3E", v, ch, at);
        else if (channel_tag_)
          std::snprintf(b, sizeof b, "%+.8E,%d", v, ch);
        else
          std::snprintf(b, sizeof b, "%+.8E", v);
        out += (out.empty() ? "" : ",") + std::string(b);
        at += 0.017;  // 1 PLC per channel, about
      }
      return out + "\n";
    }
    push(-113, "Undefined header");
    return {};
  }

  World& w_;
  Lines lines_;
  std::set<int> configured_;
  std::vector<int> scan_;
  std::vector<std::string> errors_;
  std::map<int, double> last_;
  bool channel_tag_ = false, time_tag_ = false;
};

}  // namespace

std::unique_ptr<DeviceSim> makeDaq970aSim(World& w, const SimOptions&) {
  return std::make_unique<Daq970aSim>(w);
}

}  // namespace tvac::sim
