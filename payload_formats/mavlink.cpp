#include "payload_formats/mavlink.h"

#include <algorithm>

namespace tvac::payload_format::mavlink {
namespace {

struct Declared {
  const char* type;
  const char* name;
  std::size_t array_length;
  bool extension;
};

std::size_t typeSize(std::string_view t) {
  if (t == "uint64_t" || t == "int64_t" || t == "double") return 8;
  if (t == "uint32_t" || t == "int32_t" || t == "float") return 4;
  if (t == "uint16_t" || t == "int16_t") return 2;
  return 1;  // uint8_t, int8_t, char, uint8_t_mavlink_version
}

FieldType wireType(std::string_view t) {
  if (t == "uint64_t") return FieldType::kU64;
  if (t == "double") return FieldType::kF64;
  if (t == "uint32_t") return FieldType::kU32;
  if (t == "int32_t") return FieldType::kI32;
  if (t == "float") return FieldType::kF32;
  if (t == "uint16_t") return FieldType::kU16;
  if (t == "int16_t") return FieldType::kI16;
  if (t == "int8_t") return FieldType::kI8;
  return FieldType::kU8;
}

Message define(std::uint32_t id, const char* name, std::vector<Declared> declared) {
  Message m;
  m.id = id;
  m.name = name;
  // Wire order: the base fields by type size, largest first (stable), then the extensions as
  // declared.
  std::vector<Declared> base, ext;
  for (const auto& d : declared) (d.extension ? ext : base).push_back(d);
  std::stable_sort(base.begin(), base.end(), [](const Declared& a, const Declared& b) {
    return typeSize(a.type) > typeSize(b.type);
  });
  base.insert(base.end(), ext.begin(), ext.end());
  for (const auto& d : base) {
    MessageField f;
    f.name = d.name;
    f.type = d.type;
    f.wire_type = wireType(d.type);
    f.array_length = d.array_length;
    f.offset = m.length;
    f.extension = d.extension;
    m.length += typeSize(d.type) * std::max<std::size_t>(1, d.array_length);
    m.fields.push_back(f);
  }
  m.crc_extra = crcExtra(m);
  return m;
}

}  // namespace

const MessageField* Message::field(std::string_view n) const {
  for (const auto& f : fields)
    if (f.name == n) return &f;
  return nullptr;
}

std::uint16_t x25(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (const std::uint8_t b : bytes) {
    auto tmp = static_cast<std::uint8_t>(b ^ (crc & 0xFF));
    tmp = static_cast<std::uint8_t>(tmp ^ (tmp << 4));
    crc = static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
  }
  return crc;
}

std::uint8_t crcExtra(const Message& m) {
  auto text = [](std::string_view s, std::uint16_t crc) {
    return x25({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}, crc);
  };
  std::uint16_t crc = text(m.name + " ", 0xFFFF);
  for (const auto& f : m.fields) {
    if (f.extension) continue;
    crc = text((f.type == "uint8_t_mavlink_version" ? std::string("uint8_t") : f.type) + " ", crc);
    crc = text(f.name + " ", crc);
    if (f.array_length > 0) {
      const auto n = static_cast<std::uint8_t>(f.array_length);
      crc = x25({&n, 1}, crc);
    }
  }
  return static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

const std::vector<Message>& messages() {
  static const std::vector<Message> all = {
      define(0, "HEARTBEAT",
             {{"uint8_t", "type", 0, false},
              {"uint8_t", "autopilot", 0, false},
              {"uint8_t", "base_mode", 0, false},
              {"uint32_t", "custom_mode", 0, false},
              {"uint8_t", "system_status", 0, false},
              {"uint8_t_mavlink_version", "mavlink_version", 0, false}}),
      define(29, "SCALED_PRESSURE",
             {{"uint32_t", "time_boot_ms", 0, false},
              {"float", "press_abs", 0, false},
              {"float", "press_diff", 0, false},
              {"int16_t", "temperature", 0, false},
              {"int16_t", "temperature_press_diff", 0, true}}),
      define(251, "NAMED_VALUE_FLOAT",
             {{"uint32_t", "time_boot_ms", 0, false},
              {"char", "name", 10, false},
              {"float", "value", 0, false}}),
      // This project's own (docs/payload-formats.md): a whole frame in one message.
      define(54300, "TVAC_PAYLOAD",
             {{"uint32_t", "time_boot_ms", 0, false},
              {"uint32_t", "seq", 0, false},
              {"float", "t0", 0, false},
              {"float", "t1", 0, false},
              {"float", "t2", 0, false},
              {"float", "t3", 0, false},
              {"float", "heater_w", 0, false},
              {"uint16_t", "status", 0, false}}),
  };
  return all;
}

const Message* findMessage(std::string_view name) {
  for (const auto& m : messages())
    if (m.name == name) return &m;
  return nullptr;
}

const Message* findMessage(std::uint32_t id) {
  for (const auto& m : messages())
    if (m.id == id) return &m;
  return nullptr;
}

}  // namespace tvac::payload_format::mavlink
