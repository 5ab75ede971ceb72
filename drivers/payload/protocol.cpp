#include "drivers/payload/protocol.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/split.h"
#include "payload_formats/format.h"
#include "payload_formats/mavlink.h"

namespace tvac::drivers::payload {
namespace {

namespace pf = payload_format;

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// Hex digits, exactly `digits` of them (any up to 16 when 0).
bool parseHex(std::string_view s, int digits, double& out) {
  if (s.empty() || s.size() > 16 || (digits > 0 && s.size() != static_cast<std::size_t>(digits)))
    return false;
  std::uint64_t v = 0;
  for (char c : s) {
    const int d = hexDigit(c);
    if (d < 0) return false;
    v = v * 16 + static_cast<unsigned>(d);
  }
  out = static_cast<double>(v);
  return true;
}

/// A text field's value by its type: the whole token, nothing left over.
bool parseText(const pf::Field& f, std::string_view s, double& out) {
  if (f.literal) {
    out = 0.0;
    return s == *f.literal;
  }
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  switch (f.type) {
    case pf::FieldType::kHex:
      return parseHex(s, f.digits, out);
    case pf::FieldType::kInteger: {
      long long v = 0;
      const auto r = std::from_chars(b, e, v);
      if (r.ec != std::errc() || r.ptr != e) return false;
      out = static_cast<double>(v);
      return true;
    }
    default: {
      const auto r = std::from_chars(b, e, out);
      return r.ec == std::errc() && r.ptr == e;
    }
  }
}

/// A JSON member by its dotted path (an array's element by its index).
const nlohmann::json* findPath(const nlohmann::json& root, std::string_view path) {
  const nlohmann::json* node = &root;
  while (!path.empty()) {
    const auto dot = path.find('.');
    const auto part = path.substr(0, dot);
    path = dot == std::string_view::npos ? std::string_view() : path.substr(dot + 1);
    if (node->is_object()) {
      const auto it = node->find(std::string(part));
      if (it == node->end()) return nullptr;
      node = &*it;
    } else if (node->is_array()) {
      std::size_t i = 0;
      const auto r = std::from_chars(part.data(), part.data() + part.size(), i);
      if (r.ec != std::errc() || r.ptr != part.data() + part.size() || i >= node->size())
        return nullptr;
      node = &(*node)[i];
    } else {
      return nullptr;
    }
  }
  return node;
}

bool jsonValue(const pf::Field& f, const nlohmann::json& v, double& out) {
  if (f.type == pf::FieldType::kHex && v.is_string())
    return parseHex(v.get_ref<const std::string&>(), f.digits, out);
  if (f.literal) return v.is_string() && v.get_ref<const std::string&>() == *f.literal;
  if (!v.is_number()) return false;
  if (f.type != pf::FieldType::kNumber && !v.is_number_integer()) return false;
  out = v.get<double>();
  return true;
}

bool mappedField(const pf::Format& f, std::size_t i) {
  const int k = static_cast<int>(i);
  if (f.sequence.field == k || f.time.field == k || f.heater.field == k || f.status.field == k)
    return true;
  for (const auto& n : f.nodes)
    if (n.field == k) return true;
  return false;
}

/// A line's body (after its prefix, before its checksum) into the declared fields' raw values.
bool decodeText(const pf::Format& f, std::string_view body, std::vector<double>& raw) {
  raw.assign(f.fields.size(), std::nan(""));
  switch (f.decoder) {
    case pf::Decoder::kDelimited: {
      const auto tokens = splitView(body, f.delimiter);
      if (tokens.size() != f.fields.size()) return false;
      for (std::size_t i = 0; i < tokens.size(); ++i) {
        if (!parseText(f.fields[i], tokens[i], raw[i])) return false;
      }
      return true;
    }
    case pf::Decoder::kKeyValue: {
      std::vector<bool> seen(f.fields.size(), false);
      for (const auto pair : splitView(body, f.delimiter)) {
        const auto at = pair.find(f.pair_separator);
        if (at == std::string_view::npos) return false;
        const auto key = pair.substr(0, at);
        for (std::size_t i = 0; i < f.fields.size(); ++i) {
          if (f.fields[i].name != key) continue;
          if (seen[i]) return false;  // twice in one frame
          seen[i] = true;
          if (!parseText(f.fields[i], pair.substr(at + f.pair_separator.size()), raw[i]))
            return false;
        }
      }
      for (std::size_t i = 0; i < f.fields.size(); ++i) {
        if (!seen[i] && (mappedField(f, i) || f.fields[i].literal)) return false;
      }
      return true;
    }
    case pf::Decoder::kJson: {
      const auto doc = nlohmann::json::parse(body, nullptr, false);
      if (doc.is_discarded() || !doc.is_object()) return false;
      for (std::size_t i = 0; i < f.fields.size(); ++i) {
        const auto* v = findPath(doc, f.fields[i].name);
        if (!v) {
          if (mappedField(f, i) || f.fields[i].literal) return false;
          continue;
        }
        if (!jsonValue(f.fields[i], *v, raw[i])) return false;
      }
      return true;
    }
    case pf::Decoder::kStruct:
    case pf::Decoder::kMavlink:
      return false;
  }
  return false;
}

}  // namespace

std::uint16_t crc16CcittFalse(std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint16_t>(pf::computeChecksum(pf::Checksum::kCrc16CcittFalse, bytes));
}

Parser::Parser()
    : Parser(std::shared_ptr<const pf::Format>(&pf::tvpFormat(), [](const pf::Format*) {})) {}
Parser::Parser(std::shared_ptr<const pf::Format> format)
    : format_(std::move(format)),
      raw_(format_->fields.size()),
      seen_(format_->fields.size(), false) {
  buffer_.reserve(format_->max_bytes);
}
Parser::~Parser() = default;
Parser::Parser(Parser&&) noexcept = default;
Parser& Parser::operator=(Parser&&) noexcept = default;

bool Parser::deliver(const std::vector<double>& raw, const Sink& sink) {
  const auto& f = *format_;
  auto value = [&](const pf::Mapping& m) {
    return pf::toBench(m, raw[static_cast<std::size_t>(m.field)]);
  };
  Frame out;
  if (f.sequence.mapped()) {
    const double v = value(f.sequence);
    if (!(v >= 0.0 && v < 4294967296.0 && v == std::floor(v))) return false;
    out.sequence = static_cast<std::uint32_t>(v);
  } else {
    out.sequence = counted_++;
  }
  const double t_ms = value(f.time);
  if (!(t_ms >= 0.0 && t_ms < 9007199254740992.0)) return false;
  out.payload_time_ms = static_cast<std::uint64_t>(std::llround(t_ms));
  for (std::size_t i = 0; i < kNodes; ++i) out.node_c[i] = value(f.nodes[i]);
  out.heater_w = value(f.heater);
  if (f.status.mapped()) {
    const double v = value(f.status);
    if (!(v >= 0.0 && v < 18446744073709551616.0 && v == std::floor(v))) return false;
    const auto word = static_cast<std::uint64_t>(v);
    if (f.status.bits.empty()) {
      if (word > 0xFFFF) return false;
      out.status = static_cast<std::uint16_t>(word);
    } else {
      for (std::size_t b = 0; b < f.status.bits.size(); ++b) {
        if ((word >> b) & 1u && f.status.bits[b] >= 0)
          out.status = static_cast<std::uint16_t>(out.status | (1u << f.status.bits[b]));
      }
    }
  }
  if (have_last_) {
    const std::uint32_t gap = out.sequence - last_seq_;  // mod 2^32
    if (gap == 0 || gap > 0x80000000u) {
      ++stats_.restarts;  // a repeat or a jump backwards: the payload restarted
    } else {
      stats_.missing += gap - 1;
    }
  }
  have_last_ = true;
  last_seq_ = out.sequence;
  ++stats_.frames;
  sink(out);
  return true;
}

void Parser::finishLine(const Sink& sink) {
  const auto& f = *format_;
  std::size_t len = buffer_.size();
  if (len > 0 && buffer_[len - 1] == '\r') --len;
  const std::string_view line(reinterpret_cast<const char*>(buffer_.data()), len);
  if (line.empty() && f.prefix.empty()) return;  // a blank line between frames
  if (!line.starts_with(f.prefix)) {
    ++stats_.malformed;
    return;
  }
  std::string_view body = line.substr(f.prefix.size());
  bool check_ok = true;
  if (f.checksum != pf::Checksum::kNone) {
    const auto sep = line.rfind(f.separator);
    const auto digits = 2 * pf::checksumBytes(f.checksum);
    double written = 0.0;
    if (sep == std::string_view::npos || sep < f.prefix.size() || sep < f.skip ||
        line.size() - sep - f.separator.size() != digits ||
        !parseHex(line.substr(sep + f.separator.size()), static_cast<int>(digits), written)) {
      ++stats_.malformed;
      return;
    }
    const auto covered = line.substr(f.skip, sep - f.skip);
    check_ok =
        pf::computeChecksum(f.checksum, {reinterpret_cast<const std::uint8_t*>(covered.data()),
                                         covered.size()}) == static_cast<std::uint32_t>(written);
    body = line.substr(f.prefix.size(), sep - f.prefix.size());
  }
  if (!decodeText(f, body, raw_)) {
    ++stats_.malformed;
    return;
  }
  if (!check_ok) {
    ++stats_.bad_crc;
    return;
  }
  if (!deliver(raw_, sink)) ++stats_.malformed;
}

void Parser::feed(std::span<const std::uint8_t> bytes, const Sink& sink) {
  const auto* p = bytes.data();
  const auto* end = p + bytes.size();
  if (format_->framing == pf::Framing::kLine)
    feedLine(p, end, sink);
  else
    feedBinary(p, end, sink);
}

void Parser::feedLine(const std::uint8_t* p, const std::uint8_t* end, const Sink& sink) {
  const auto& f = *format_;
  const int start = f.prefix.empty() ? -1 : static_cast<unsigned char>(f.prefix[0]);
  while (p < end) {
    if (!in_frame_) {
      if (start >= 0) {
        const auto* at = static_cast<const std::uint8_t*>(
            std::memchr(p, start, static_cast<std::size_t>(end - p)));
        if (!at) {
          stats_.garbage_bytes += static_cast<std::uint64_t>(end - p);
          return;
        }
        stats_.garbage_bytes += static_cast<std::uint64_t>(at - p);
        p = at;
      }
      in_frame_ = true;
      overflow_ = false;
      buffer_.clear();
    }
    // Inside a line: copy up to the newline; the prefix's first byte restarts it (a torn line).
    while (p < end) {
      const std::uint8_t c = *p++;
      if (c == '\n') {
        if (overflow_) {
          ++stats_.oversized;
        } else {
          finishLine(sink);
        }
        in_frame_ = false;
        break;
      }
      if (static_cast<int>(c) == start && !buffer_.empty()) {
        if (overflow_)
          ++stats_.oversized;
        else
          ++stats_.malformed;
        buffer_.clear();
        overflow_ = false;
      }
      if (buffer_.size() < f.max_bytes) {
        buffer_.push_back(c);
      } else {
        overflow_ = true;
      }
    }
  }
}

void Parser::feedBinary(const std::uint8_t* p, const std::uint8_t* end, const Sink& sink) {
  // In slices that fit the buffer: what is left after a scan is less than one frame, so the
  // buffer never holds more than max_bytes.
  while (p < end) {
    const auto n = std::min(format_->max_bytes - buffer_.size(), static_cast<std::size_t>(end - p));
    buffer_.insert(buffer_.end(), p, p + n);
    p += n;
    if (format_->framing == pf::Framing::kMavlink2)
      scanMavlink(sink);
    else
      scanBinary(sink);
  }
}

void Parser::scanBinary(const Sink& sink) {
  const auto& f = *format_;
  const auto& sync = f.sync;
  const std::size_t size = buffer_.size();
  const std::uint8_t* b = buffer_.data();
  std::size_t pos = 0;  // where the next frame may start
  while (pos < size) {
    // The sync (or its beginning, at the end of what has arrived).
    std::size_t at = pos;
    for (; at < size; ++at) {
      const std::size_t n = std::min(sync.size(), size - at);
      if (std::equal(sync.begin(), sync.begin() + static_cast<std::ptrdiff_t>(n), b + at)) break;
    }
    stats_.garbage_bytes += at - pos;
    pos = at;
    if (size - pos < sync.size()) break;  // a sync's beginning: wait for the rest
    const std::span<const std::uint8_t> frame(b + pos, size - pos);
    const std::size_t length = f.frameLength(frame);
    if (length == pf::Format::kNoFrame || length == pf::Format::kTooLong) {
      // A length no frame has: no frame starts here after all.
      ++(length == pf::Format::kTooLong ? stats_.oversized : stats_.malformed);
      ++pos;
      continue;
    }
    if (length == 0 || frame.size() < length) break;  // the rest in a later feed
    if (f.checksum != pf::Checksum::kNone) {
      const auto sum_at = f.checksumAt(length);
      const auto n = pf::checksumBytes(f.checksum);
      const auto type = n == 1   ? pf::FieldType::kU8
                        : n == 2 ? pf::FieldType::kU16
                                 : pf::FieldType::kU32;
      const double written = pf::readBinary(type, f.checksum_order, frame.data() + sum_at);
      const auto computed =
          pf::computeChecksum(f.checksum, frame.subspan(f.checksum_from, sum_at - f.checksum_from));
      if (computed != static_cast<std::uint32_t>(written)) {
        // Damaged, or a sync's bytes inside other data: searched again from the next byte.
        ++stats_.bad_crc;
        ++pos;
        continue;
      }
    }
    for (std::size_t i = 0; i < f.fields.size(); ++i)
      raw_[i] = pf::readBinary(f.fields[i].type, f.byte_order, frame.data() + f.fields[i].offset);
    if (!deliver(raw_, sink)) ++stats_.malformed;
    pos += length;
  }
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(pos));
}

void Parser::scanMavlink(const Sink& sink) {
  namespace mav = pf::mavlink;
  const auto& f = *format_;
  const std::size_t size = buffer_.size();
  const std::uint8_t* b = buffer_.data();
  std::size_t pos = 0;
  std::uint8_t body[255];
  while (pos < size) {
    const auto* at =
        static_cast<const std::uint8_t*>(std::memchr(b + pos, mav::kMagic, size - pos));
    const std::size_t start = at ? static_cast<std::size_t>(at - b) : size;
    stats_.garbage_bytes += start - pos;
    pos = start;
    if (size - pos < mav::kHeaderBytes) break;  // the header in a later feed
    const std::uint8_t length = b[pos + 1], incompat = b[pos + 2];
    if (incompat & ~mav::kSignedFlag) {
      // A flag we do not understand: MAVLink says drop the packet (or it is no packet).
      ++stats_.malformed;
      ++pos;
      continue;
    }
    const std::size_t total =
        mav::kHeaderBytes + length + 2 + ((incompat & mav::kSignedFlag) ? mav::kSignatureBytes : 0);
    const std::uint32_t id =
        b[pos + 7] | (b[pos + 8] << 8) | (static_cast<std::uint32_t>(b[pos + 9]) << 16);
    const mav::Message* m = mav::findMessage(id);
    if (!m || length > m->length) {
      // A message we have no definition of (its CRC_EXTRA unknown: it cannot be checked), or
      // one longer than its definition: not ours; searched again from the next byte.
      ++stats_.garbage_bytes;
      ++pos;
      continue;
    }
    if (size - pos < total) break;  // the rest in a later feed
    std::uint16_t crc = mav::x25({b + pos + 1, mav::kHeaderBytes - 1 + length});
    crc = mav::x25({&m->crc_extra, 1}, crc);
    const auto written = static_cast<std::uint16_t>(b[pos + mav::kHeaderBytes + length] |
                                                    (b[pos + mav::kHeaderBytes + length + 1] << 8));
    if (crc != written) {
      ++stats_.bad_crc;
      ++pos;
      continue;
    }
    const int sysid = b[pos + 5], compid = b[pos + 6];
    if ((f.system_id >= 0 && sysid != f.system_id) ||
        (f.component_id >= 0 && compid != f.component_id)) {
      stats_.garbage_bytes += total;  // another system's or component's: not this payload's
      pos += total;
      continue;
    }
    // The payload, its truncated trailing zeros restored.
    std::memset(body, 0, m->length);
    std::memcpy(body, b + pos + mav::kHeaderBytes, length);
    std::string_view key;
    if (const auto* name = m->field("name"); name && name->array_length > 0) {
      const auto* k = reinterpret_cast<const char*>(body + name->offset);
      key = std::string_view(k, strnlen(k, name->array_length));
    }
    bool completes = false;
    for (std::size_t i = 0; i < f.fields.size(); ++i) {
      const auto& x = f.fields[i];
      if (x.message != m || (x.key && *x.key != key)) continue;
      raw_[i] =
          pf::readBinary(x.member->wire_type, pf::ByteOrder::kLittle, body + x.member->offset);
      seen_[i] = true;
      completes = completes || static_cast<int>(i) == f.frame_on;
    }
    pos += total;
    if (!completes) continue;
    bool whole = true;
    for (std::size_t i = 0; i < f.fields.size(); ++i)
      whole = whole && (seen_[i] || !mappedField(f, i));
    if (whole && !deliver(raw_, sink)) ++stats_.malformed;
  }
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(pos));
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
