// Simulated payload telemetry (docs/protocols.md): $TVP frames with CRC-16/CCITT-FALSE, or the
// frames of a declared format (docs/payload-formats.md), and the bench's $TVC commands.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "payload_formats/format.h"
#include "payload_formats/mavlink.h"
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

namespace pf = payload_format;

/// Writes frames by a declared format: its own encoder (the driver's decoder is not used).
class FrameWriter {
 public:
  explicit FrameWriter(const pf::Format& f) : f_(f) {}

  std::string frame(const PayloadValues& v) const {
    std::vector<double> raw(f_.fields.size(), 0.0);
    std::vector<bool> set(f_.fields.size(), false);
    auto put = [&](const pf::Mapping& m, double bench) {
      if (!m.mapped()) return;
      raw[static_cast<std::size_t>(m.field)] = pf::fromBench(m, bench);
      set[static_cast<std::size_t>(m.field)] = true;
    };
    put(f_.sequence, v.sequence);
    put(f_.time, static_cast<double>(v.time_ms));
    for (std::size_t i = 0; i < 4; ++i) put(f_.nodes[i], v.node_c[i]);
    put(f_.heater, v.heater_w);
    if (f_.status.mapped()) {
      std::uint64_t word = v.status;
      if (!f_.status.bits.empty()) {
        word = 0;
        for (std::size_t b = 0; b < f_.status.bits.size(); ++b) {
          const int bench = f_.status.bits[b];
          if (bench >= 0 && (v.status >> bench) & 1u) word |= std::uint64_t{1} << b;
        }
      }
      raw[static_cast<std::size_t>(f_.status.field)] = static_cast<double>(word);
    }
    if (f_.framing == pf::Framing::kMavlink2) return mavlink(raw, v.time_ms);
    return f_.framing == pf::Framing::kBinary ? binary(raw) : line(raw);
  }

 private:
  std::string text(const pf::Field& x, double raw) const {
    if (x.literal) return *x.literal;
    char b[64];
    switch (x.type) {
      case pf::FieldType::kInteger:
        std::snprintf(b, sizeof b, "%lld", std::llround(raw));
        break;
      case pf::FieldType::kHex:
        std::snprintf(b, sizeof b, "%0*llX", x.digits,
                      static_cast<unsigned long long>(std::llround(raw)));
        break;
      default:
        std::snprintf(b, sizeof b, "%.*f", x.decimals, raw);
    }
    return b;
  }

  std::string line(const std::vector<double>& raw) const {
    std::string body = f_.prefix;
    if (f_.decoder == pf::Decoder::kJson) {
      nlohmann::json doc = nlohmann::json::object();
      for (std::size_t i = 0; i < f_.fields.size(); ++i) {
        const auto& x = f_.fields[i];
        nlohmann::json* node = &doc;
        std::string path = x.name;
        for (auto dot = path.find('.'); dot != std::string::npos; dot = path.find('.')) {
          node = &(*node)[path.substr(0, dot)];
          path = path.substr(dot + 1);
        }
        auto& leaf = (*node)[path];
        if (x.literal || x.type == pf::FieldType::kHex) {
          leaf = text(x, raw[i]);
        } else if (x.type == pf::FieldType::kInteger) {
          leaf = std::llround(raw[i]);
        } else {
          leaf = std::stod(text(x, raw[i]));
        }
      }
      body += doc.dump();
    } else {
      for (std::size_t i = 0; i < f_.fields.size(); ++i) {
        if (i > 0) body += f_.delimiter;
        if (f_.decoder == pf::Decoder::kKeyValue) body += f_.fields[i].name + f_.pair_separator;
        body += text(f_.fields[i], raw[i]);
      }
    }
    if (f_.checksum != pf::Checksum::kNone) {
      const auto covered = std::string_view(body).substr(std::min(f_.skip, body.size()));
      const auto sum = pf::computeChecksum(
          f_.checksum, {reinterpret_cast<const std::uint8_t*>(covered.data()), covered.size()});
      char b[16];
      std::snprintf(b, sizeof b, "%0*X", static_cast<int>(2 * pf::checksumBytes(f_.checksum)), sum);
      body += f_.separator + b;
    }
    return body + f_.terminator;
  }

  static void write(pf::FieldType type, pf::ByteOrder order, double raw, std::uint8_t* at) {
    const std::size_t n = pf::typeBytes(type);
    std::uint64_t bits = 0;
    if (type == pf::FieldType::kF32) {
      const float x = static_cast<float>(raw);
      std::uint32_t b32;
      std::memcpy(&b32, &x, sizeof b32);
      bits = b32;
    } else if (type == pf::FieldType::kF64) {
      std::memcpy(&bits, &raw, sizeof bits);
    } else {
      const bool is_signed =
          type == pf::FieldType::kI8 || type == pf::FieldType::kI16 || type == pf::FieldType::kI32;
      const double top = std::ldexp(1.0, static_cast<int>(8 * n - (is_signed ? 1 : 0))) - 1.0;
      const double bottom = is_signed ? -top - 1.0 : 0.0;
      const auto v = static_cast<long long>(std::clamp(std::round(raw), bottom, top));
      bits = static_cast<std::uint64_t>(v);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const auto byte = static_cast<std::uint8_t>(bits >> (8 * i));
      at[order == pf::ByteOrder::kLittle ? i : n - 1 - i] = byte;
    }
  }

  std::string binary(const std::vector<double>& raw) const {
    const std::size_t length = f_.length_field ? f_.minimumLength() : f_.length;
    std::vector<std::uint8_t> b(length, 0);
    std::copy(f_.sync.begin(), f_.sync.end(), b.begin());
    if (f_.length_field)
      write(f_.length_field->type, f_.byte_order,
            static_cast<double>(length) - static_cast<double>(f_.length_adds),
            b.data() + f_.length_field->offset);
    for (std::size_t i = 0; i < f_.fields.size(); ++i)
      write(f_.fields[i].type, f_.byte_order, raw[i], b.data() + f_.fields[i].offset);
    if (f_.checksum != pf::Checksum::kNone) {
      const auto at = f_.checksumAt(length);
      const auto sum =
          pf::computeChecksum(f_.checksum, {b.data() + f_.checksum_from, at - f_.checksum_from});
      const auto n = pf::checksumBytes(f_.checksum);
      write(n == 1   ? pf::FieldType::kU8
            : n == 2 ? pf::FieldType::kU16
                     : pf::FieldType::kU32,
            f_.checksum_order, sum, b.data() + at);
    }
    return std::string(b.begin(), b.end());
  }

  /// A MAVLink 2 packet of message `m` with `body` (m.length bytes), its trailing zeros cut.
  std::string packet(const pf::mavlink::Message& m, std::vector<std::uint8_t> body) const {
    std::size_t length = body.size();
    while (length > 1 && body[length - 1] == 0) --length;  // MAVLink 2 payload truncation
    std::vector<std::uint8_t> p = {
        pf::mavlink::kMagic,
        static_cast<std::uint8_t>(length),
        0,
        0,
        packet_seq_++,
        static_cast<std::uint8_t>(f_.system_id >= 0 ? f_.system_id : 1),
        static_cast<std::uint8_t>(f_.component_id >= 0 ? f_.component_id : 25),
        static_cast<std::uint8_t>(m.id & 0xFF),
        static_cast<std::uint8_t>((m.id >> 8) & 0xFF),
        static_cast<std::uint8_t>((m.id >> 16) & 0xFF)};
    p.insert(p.end(), body.begin(), body.begin() + static_cast<std::ptrdiff_t>(length));
    std::uint16_t crc = 0xFFFF;
    for (std::size_t i = 1; i < p.size(); ++i) crc = crcStep(crc, p[i]);
    crc = crcStep(crc, m.crc_extra);
    p.push_back(static_cast<std::uint8_t>(crc & 0xFF));
    p.push_back(static_cast<std::uint8_t>(crc >> 8));
    return std::string(p.begin(), p.end());
  }

  /// MAVLink's X.25 (CRC-16/MCRF4XX), one byte: the simulator's own.
  static std::uint16_t crcStep(std::uint16_t crc, std::uint8_t byte) {
    auto t = static_cast<std::uint8_t>(byte ^ (crc & 0xFF));
    t = static_cast<std::uint8_t>(t ^ (t << 4));
    return static_cast<std::uint16_t>((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4));
  }

  /// A heartbeat (an onboard controller, active), then one packet per message (and key) the
  /// format reads, in the order of its fields, the one that completes a frame last.
  std::string mavlink(const std::vector<double>& raw, std::uint64_t time_ms) const {
    namespace mav = pf::mavlink;
    const auto& hb = *mav::findMessage("HEARTBEAT");
    std::vector<std::uint8_t> beat(hb.length, 0);
    beat[hb.field("type")->offset] = 18;          // MAV_TYPE_ONBOARD_CONTROLLER
    beat[hb.field("autopilot")->offset] = 8;      // MAV_AUTOPILOT_INVALID
    beat[hb.field("system_status")->offset] = 4;  // MAV_STATE_ACTIVE
    beat[hb.field("mavlink_version")->offset] = 3;
    std::string out = packet(hb, beat);
    struct Group {
      const mav::Message* m;
      std::optional<std::string> key;
      std::vector<std::size_t> fields;
    };
    std::vector<Group> groups;
    for (std::size_t i = 0; i < f_.fields.size(); ++i) {
      const auto& x = f_.fields[i];
      auto it = std::find_if(groups.begin(), groups.end(),
                             [&](const Group& g) { return g.m == x.message && g.key == x.key; });
      if (it == groups.end()) it = groups.insert(groups.end(), Group{x.message, x.key, {}});
      it->fields.push_back(i);
    }
    const auto& last = f_.fields[static_cast<std::size_t>(f_.frame_on)];
    std::stable_partition(groups.begin(), groups.end(), [&](const Group& g) {
      return !(g.m == last.message && g.key == last.key);
    });
    for (const auto& g : groups) {
      std::vector<std::uint8_t> body(g.m->length, 0);
      if (const auto* t = g.m->field("time_boot_ms"))
        write(pf::FieldType::kU32, pf::ByteOrder::kLittle,
              static_cast<double>(time_ms % 4294967296u), body.data() + t->offset);
      if (g.key)
        std::copy(g.key->begin(), g.key->end(),
                  body.begin() + static_cast<std::ptrdiff_t>(g.m->field("name")->offset));
      for (const auto i : g.fields) {
        const auto& x = f_.fields[i];
        write(x.member->wire_type, pf::ByteOrder::kLittle, raw[i], body.data() + x.member->offset);
      }
      out += packet(*g.m, std::move(body));
    }
    return out;
  }

  const pf::Format& f_;
  mutable std::uint8_t packet_seq_ = 0;  // MAVLink's packet sequence, every packet sent
};

class PayloadSim final : public DeviceSim {
 public:
  PayloadSim(World& w, double rate_hz, std::shared_ptr<const pf::Format> format)
      : w_(w), period_s_(1.0 / rate_hz), format_(std::move(format)) {
    if (format_) writer_.emplace(*format_);
  }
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
    const auto stamp =
        static_cast<std::uint64_t>(std::llround((t_s - boot_s_) * (1.0 + drift_) * 1000.0));
    if (writer_) {
      PayloadValues v;
      v.sequence = seq_++;
      v.time_ms = stamp;
      std::copy(reported, reported + 4, v.node_c);
      v.heater_w = q;
      v.status = status;
      return writer_->frame(v);
    }
    std::snprintf(body, sizeof body, "TVP,%u,%llu,%.3f,%.3f,%.3f,%.3f,%.3f,%04X", seq_++,
                  static_cast<unsigned long long>(stamp), reported[0], reported[1], reported[2],
                  reported[3], q, status);
    char crc[8];
    std::snprintf(crc, sizeof crc, "%04X", ccittFalse(body));
    return std::string("$") + body + "*" + crc + "\r\n";
  }
  void take(const std::string& line, double t_s) {
    if (format_ && !format_->tvc_commands) return;  // a payload that takes no commands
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
  std::shared_ptr<const pf::Format> format_;  // none: $TVP, written here as it always was
  std::optional<FrameWriter> writer_;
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

std::string encodePayloadFrame(const payload_format::Format& format, const PayloadValues& values) {
  return FrameWriter(format).frame(values);
}

std::unique_ptr<DeviceSim> makePayloadSim(World& w, const SimOptions& o) {
  return std::make_unique<PayloadSim>(w, o.payload_rate_hz, o.payload_format);
}

}  // namespace tvac::sim
