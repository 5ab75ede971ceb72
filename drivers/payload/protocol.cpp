#include "drivers/payload/protocol.h"

#include <boost/crc.hpp>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace tvac::drivers::payload {
namespace {

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool parseHex16(std::string_view s, std::uint16_t& out) {
  if (s.size() != 4) return false;
  unsigned v = 0;
  for (char c : s) {
    const int d = hexDigit(c);
    if (d < 0) return false;
    v = v * 16 + static_cast<unsigned>(d);
  }
  out = static_cast<std::uint16_t>(v);
  return true;
}

template <typename T>
bool parseNumber(std::string_view s, T& out) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

std::uint16_t crc16CcittFalse(std::span<const std::uint8_t> bytes) {
  boost::crc_optimal<16, 0x1021, 0xFFFF, 0, false, false> crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

bool parseFrameLine(std::string_view line, Frame& f, bool& crc_ok) {
  crc_ok = false;
  if (!line.starts_with("$TVP,")) return false;
  const auto star = line.rfind('*');
  if (star == std::string_view::npos || line.size() - star - 1 != 4) return false;
  std::uint16_t crc = 0;
  if (!parseHex16(line.substr(star + 1), crc)) return false;
  const auto body = line.substr(1, star - 1);
  crc_ok =
      crc16CcittFalse({reinterpret_cast<const std::uint8_t*>(body.data()), body.size()}) == crc;
  // Fields after "TVP": seq, t_ms, T0..T3, heater, status
  std::string_view fields[8];
  std::size_t n = 0, pos = 4;  // past "TVP,"
  while (n < 8) {
    const auto comma = body.find(',', pos);
    const auto end = comma == std::string_view::npos ? body.size() : comma;
    fields[n++] = body.substr(pos, end - pos);
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
    if (n == 8) return false;  // too many fields
  }
  if (n != 8) return false;
  if (!parseNumber(fields[0], f.sequence) || !parseNumber(fields[1], f.payload_time_ms))
    return false;
  for (int i = 0; i < 4; ++i) {
    if (!parseNumber(fields[2 + i], f.node_c[i])) return false;
  }
  return parseNumber(fields[6], f.heater_w) && parseHex16(fields[7], f.status);
}

void Parser::finishLine(const Sink& sink) {
  std::size_t len = len_;
  if (len > 0 && line_[len - 1] == '\r') --len;
  Frame f;
  bool crc_ok = false;
  if (!parseFrameLine(std::string_view(line_.data(), len), f, crc_ok)) {
    ++stats_.malformed;
    return;
  }
  if (!crc_ok) {
    ++stats_.bad_crc;
    return;
  }
  if (have_last_) {
    const std::uint32_t gap = f.sequence - last_seq_;  // mod 2^32
    if (gap == 0 || gap > 0x80000000u) {
      ++stats_.restarts;  // a repeat or a jump backwards: the payload restarted
    } else {
      stats_.missing += gap - 1;
    }
  }
  have_last_ = true;
  last_seq_ = f.sequence;
  ++stats_.frames;
  sink(f);
}

void Parser::feed(std::span<const std::uint8_t> bytes, const Sink& sink) {
  const char* p = reinterpret_cast<const char*>(bytes.data());
  const char* end = p + bytes.size();
  while (p < end) {
    if (!in_frame_) {
      const char* dollar =
          static_cast<const char*>(std::memchr(p, '$', static_cast<std::size_t>(end - p)));
      if (!dollar) {
        stats_.garbage_bytes += static_cast<std::uint64_t>(end - p);
        return;
      }
      stats_.garbage_bytes += static_cast<std::uint64_t>(dollar - p);
      in_frame_ = true;
      overflow_ = false;
      len_ = 0;
      p = dollar;
    }
    // Inside a frame: copy up to the newline; a '$' restarts (resync after a torn frame).
    while (p < end) {
      const char c = *p++;
      if (c == '\n') {
        if (overflow_) {
          ++stats_.oversized;
        } else {
          finishLine(sink);
        }
        in_frame_ = false;
        break;
      }
      if (c == '$' && len_ > 0) {
        if (overflow_)
          ++stats_.oversized;
        else
          ++stats_.malformed;
        len_ = 0;
        overflow_ = false;
      }
      if (len_ < line_.size()) {
        line_[len_++] = c;
      } else {
        overflow_ = true;
      }
    }
  }
}

std::string encodeCommand(std::uint32_t sequence, const Command& command) {
  if (!(command.power_w >= 0.0 && command.power_w <= kMaxCommandPowerW))
    throw std::invalid_argument("payload command: power must be in [0, 10] W");
  if (!(command.duration_s >= 0.0 && command.duration_s <= kMaxCommandDurationS))
    throw std::invalid_argument("payload command: duration must be in [0, 86400] s");
  char body[96];
  std::snprintf(body, sizeof body, "TVC,%u,%s,%.3f,%.1f", sequence,
                command.kind == Command::Kind::kHeat ? "HEAT" : "LOAD", command.power_w,
                command.duration_s);
  const auto crc =
      crc16CcittFalse(std::span(reinterpret_cast<const std::uint8_t*>(body), std::strlen(body)));
  char line[128];
  std::snprintf(line, sizeof line, "$%s*%04X\r\n", body, crc);
  return line;
}

}  // namespace tvac::drivers::payload
