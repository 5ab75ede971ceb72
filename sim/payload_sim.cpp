// Simulated payload telemetry (docs/protocols.md): $TVT frames with CRC-16/CCITT-FALSE, and the
// bench's $TVC commands.

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "sim/device.h"
#include "sim/server.h"

namespace tvac::sim {
namespace {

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
      schedule(k_ + 1);
      ++seq_;
    }
  }
  std::string poll(double t_s) override {
    std::string out;
    while (next_s_ <= t_s) {
      out += frame(next_s_);
      schedule(k_ + 1);
    }
    return out;
  }
  /// The payload boots again: its sequence and its clock start from zero.
  void powerCycle(double t_s) override {
    boot_s_ = t_s;
    seq_ = 0;
    first_ = true;
    schedule(1);
  }
  void setClock(double drift, double jitter, std::uint64_t seed) override {
    drift_ = drift;
    jitter_ = jitter;
    rng_.seed(seed);
    schedule(k_);
  }

 private:
  /// Frame k after boot is due when the payload's clock (running 1 + drift_ times the plant's)
  /// reads k periods, moved by its jitter (the first, at boot, is not).
  void schedule(std::uint64_t k) {
    k_ = k;
    double j = 0.0;
    if (jitter_ > 0.0 && k > 0)
      j = jitter_ * period_s_ * std::uniform_real_distribution<>(-1.0, 1.0)(rng_);
    next_s_ = boot_s_ + static_cast<double>(k) * period_s_ / (1.0 + drift_) + j;
  }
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
    std::snprintf(
        body, sizeof body, "TVP,%u,%llu,%.3f,%.3f,%.3f,%.3f,%.3f,%04X", seq_++,
        static_cast<unsigned long long>(std::llround((t_s - boot_s_) * (1.0 + drift_) * 1000.0)),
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
  std::uint64_t k_ = 0;  // the frame due next, counted from boot
  double drift_ = 0.0, jitter_ = 0.0;
  std::mt19937_64 rng_;
  std::uint32_t seq_ = 0;
  bool first_ = true;
  double t_[4] = {0, 0, 0, 0};
};

}  // namespace

std::unique_ptr<DeviceSim> makePayloadSim(World& w, const SimOptions& o) {
  return std::make_unique<PayloadSim>(w, o.payload_rate_hz);
}

}  // namespace tvac::sim
