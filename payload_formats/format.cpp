#include "payload_formats/format.h"

#include <algorithm>
#include <boost/crc.hpp>
#include <cmath>
#include <cstring>
#include <map>

#include "common/input_error.h"
#include "common/number_rule.h"
#include "common/text_file.h"
#include "common/toml_reader.h"
#include "payload_formats/mavlink.h"
#include "payload_formats_embedded.h"

namespace tvac::payload_format {
namespace {

constexpr std::string_view kFormatTag = "tvac-payload-format/1";
constexpr Range kMaxBytes{8.0, 4096.0, "bytes"};
constexpr Range kOffset{0.0, 4095.0, "bytes"};
constexpr Range kDigits{1.0, 16.0, "digits"};
constexpr Range kDecimals{0.0, 9.0, "decimals"};
constexpr Range kScale{-1e9, 1e9, ""};
constexpr Range kRatedW{0.0, 1000.0, "W", true};
constexpr Range kLengthAdds{-4096.0, 4096.0, "bytes"};
constexpr Range kByte{0.0, 255.0, ""};

template <typename E>
E pick(const toml::Table& t, std::string_view key, const std::map<std::string, E>& names,
       E fallback) {
  const auto v = t.optionalString(key);
  if (!v) return fallback;
  if (auto it = names.find(*v); it != names.end()) return it->second;
  std::string known;
  for (const auto& [n, e] : names) known += (known.empty() ? "" : ", ") + n;
  t.fail(key, "unknown value '" + *v + "'; one of: " + known);
}

const std::map<std::string, FieldType>& fieldTypes() {
  static const std::map<std::string, FieldType> m = {
      {"number", FieldType::kNumber}, {"integer", FieldType::kInteger}, {"hex", FieldType::kHex},
      {"u8", FieldType::kU8},         {"i8", FieldType::kI8},           {"u16", FieldType::kU16},
      {"i16", FieldType::kI16},       {"u32", FieldType::kU32},         {"i32", FieldType::kI32},
      {"u64", FieldType::kU64},       {"f32", FieldType::kF32},         {"f64", FieldType::kF64}};
  return m;
}

const std::map<std::string, ByteOrder>& byteOrders() {
  static const std::map<std::string, ByteOrder> m = {{"little", ByteOrder::kLittle},
                                                     {"big", ByteOrder::kBig}};
  return m;
}

bool textType(FieldType t) { return typeBytes(t) == 0; }

Field parseMavlinkField(const toml::Table& t) {
  t.rejectUnknownKeys({"name", "message", "member", "key"});
  Field f;
  f.line = t.line();
  f.name = t.string("name");
  if (f.name.empty()) t.fail("name", "must not be empty");
  const auto message = t.string("message");
  f.message = mavlink::findMessage(message);
  if (!f.message) {
    std::string known;
    for (const auto& m : mavlink::messages()) known += (known.empty() ? "" : ", ") + m.name;
    t.fail("message", "unknown MAVLink message '" + message + "'; one of: " + known);
  }
  const auto member = t.string("member");
  f.member = f.message->field(member);
  if (!f.member || f.member->array_length > 0) {
    std::string known;
    for (const auto& m : f.message->fields)
      if (m.array_length == 0) known += (known.empty() ? "" : ", ") + m.name;
    t.fail("member", f.message->name + " has no number member '" + member + "'; one of: " + known);
  }
  f.type = f.member->wire_type;
  f.key = t.optionalString("key");
  const bool named = f.message->field("name") && f.message->field("name")->array_length > 0;
  if (named && !f.key)
    t.fail("key", "is required: which " + f.message->name + " (its name) this is");
  if (!named && f.key) t.fail("key", "applies to NAMED_VALUE_FLOAT only");
  if (f.key && (f.key->empty() || f.key->size() > f.message->field("name")->array_length))
    t.fail("key", "is 1 to 10 characters");
  return f;
}

Field parseField(const toml::Table& t, Decoder decoder) {
  if (decoder == Decoder::kMavlink) return parseMavlinkField(t);
  t.rejectUnknownKeys({"name", "type", "offset", "digits", "decimals", "literal"});
  Field f;
  f.line = t.line();
  f.name = t.string("name");
  if (f.name.empty()) t.fail("name", "must not be empty");
  f.type = pick(t, "type", fieldTypes(),
                decoder == Decoder::kStruct ? FieldType::kU8 : FieldType::kNumber);
  if (decoder == Decoder::kStruct) {
    if (textType(f.type))
      t.fail("type", "a struct's field has a binary type (u8 ... u64, i8 ... i32, f32, f64)");
    if (!t.has("offset")) t.fail("offset", "is required for a struct's field (its byte offset)");
    f.offset = static_cast<std::size_t>(*t.optionalInteger("offset", kOffset));
    if (t.has("literal")) t.fail("literal", "applies to text fields only");
  } else {
    if (!textType(f.type))
      t.fail("type", "a text field is a number, an integer or hex (binary types need a struct)");
    if (t.has("offset")) t.fail("offset", "applies to a struct's fields only");
    f.literal = t.optionalString("literal");
  }
  if (auto d = t.optionalInteger("digits", kDigits)) {
    if (f.type != FieldType::kHex) t.fail("digits", "applies to hex fields only");
    f.digits = static_cast<int>(*d);
  } else if (f.type == FieldType::kHex) {
    f.digits = 4;
  }
  if (auto d = t.optionalInteger("decimals", kDecimals)) {
    if (f.type != FieldType::kNumber) t.fail("decimals", "applies to number fields only");
    f.decimals = static_cast<int>(*d);
  }
  return f;
}

int fieldIndex(const Format& f, const toml::Table& t, std::string_view key,
               const std::string& name) {
  for (std::size_t i = 0; i < f.fields.size(); ++i) {
    if (f.fields[i].name == name) return static_cast<int>(i);
  }
  std::string known;
  for (const auto& x : f.fields) known += (known.empty() ? "" : ", ") + x.name;
  t.fail(key, "names the field '" + name + "', which is not declared (declared: " + known + ")");
}

/// `quantity`: which of the estimator's inputs, for the units it may come in.
Mapping parseMapping(const Format& f, const toml::Table& map, std::string_view quantity,
                     const std::map<std::string, Unit>& units, Unit default_unit) {
  const auto t = map.table(quantity);
  t.rejectUnknownKeys({"field", "scale", "offset", "unit", "rated_w", "bits"});
  Mapping m;
  m.field = fieldIndex(f, t, "field", t.string("field"));
  m.scale = t.optionalNumber("scale", kScale).value_or(1.0);
  if (m.scale == 0.0) t.fail("scale", "must not be 0");
  m.offset = t.optionalNumber("offset", kScale).value_or(0.0);
  m.unit = units.empty() ? Unit::kNone : pick(t, "unit", units, default_unit);
  if (m.unit == Unit::kDuty || m.unit == Unit::kPercent) {
    if (!t.has("rated_w"))
      t.fail("rated_w", "is required for a heater given as a duty cycle (the rated power, W)");
    m.rated_w = t.number("rated_w", kRatedW);
  } else if (t.has("rated_w")) {
    t.fail("rated_w", "applies to a heater given as a duty cycle or percent only");
  }
  if (t.has("bits")) {
    if (quantity != "status") t.fail("bits", "applies to the status word only");
    for (const auto& name : t.stringArray("bits")) {
      if (name.empty()) {
        m.bits.push_back(-1);
        continue;
      }
      const auto it = std::find(kStatusBitNames.begin(), kStatusBitNames.end(), name);
      if (it == kStatusBitNames.end()) {
        std::string known;
        for (auto n : kStatusBitNames) known += (known.empty() ? "" : ", ") + std::string(n);
        t.fail("bits", "unknown bit '" + name + "'; one of: " + known + " (\"\" for none)");
      }
      m.bits.push_back(static_cast<int>(it - kStatusBitNames.begin()));
    }
    if (m.bits.size() > 32) t.fail("bits", "names at most 32 bits");
  }
  const auto& field = f.fields[static_cast<std::size_t>(m.field)];
  if (quantity == "sequence" || quantity == "status") {
    const bool integral = field.type != FieldType::kNumber && field.type != FieldType::kF32 &&
                          field.type != FieldType::kF64;
    if (!integral) t.fail("field", "the " + std::string(quantity) + " is a whole number field");
  }
  return m;
}

void checkStruct(const Format& f, const toml::Table& root) {
  const std::size_t frame = f.length_field ? f.max_bytes : f.length;
  for (const auto& x : f.fields) {
    if (x.offset + typeBytes(x.type) > frame)
      throw InputError(f.source, x.line, "field." + x.name,
                       "reaches past the frame (offset " + std::to_string(x.offset) + " + " +
                           std::to_string(typeBytes(x.type)) + " bytes > " + std::to_string(frame) +
                           ")");
    if (x.offset < f.sync.size())
      throw InputError(f.source, x.line, "field." + x.name, "overlaps the sync bytes");
  }
  if (f.checksum != Checksum::kNone && !f.length_field) {
    const auto at = f.checksumAt(f.length);
    if (at + checksumBytes(f.checksum) > f.length || at > f.length)
      throw InputError(
          f.source, root.lineOf("checksum"), "checksum.offset",
          "the checksum reaches past the frame's " + std::to_string(f.length) + " bytes");
    if (f.checksum_from > at)
      throw InputError(f.source, root.lineOf("checksum"), "checksum.from",
                       "the covered bytes start after the checksum");
  }
}

}  // namespace

std::size_t typeBytes(FieldType type) {
  switch (type) {
    case FieldType::kU8:
    case FieldType::kI8:
      return 1;
    case FieldType::kU16:
    case FieldType::kI16:
      return 2;
    case FieldType::kU32:
    case FieldType::kI32:
    case FieldType::kF32:
      return 4;
    case FieldType::kU64:
    case FieldType::kF64:
      return 8;
    default:
      return 0;
  }
}

double readBinary(FieldType type, ByteOrder order, const std::uint8_t* at) {
  const std::size_t n = typeBytes(type);
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = order == ByteOrder::kLittle ? n - 1 - i : i;
    v = (v << 8) | at[k];
  }
  switch (type) {
    case FieldType::kU8:
    case FieldType::kU16:
    case FieldType::kU32:
    case FieldType::kU64:
      return static_cast<double>(v);
    case FieldType::kI8:
      return static_cast<double>(static_cast<std::int8_t>(v));
    case FieldType::kI16:
      return static_cast<double>(static_cast<std::int16_t>(v));
    case FieldType::kI32:
      return static_cast<double>(static_cast<std::int32_t>(v));
    case FieldType::kF32: {
      const auto bits = static_cast<std::uint32_t>(v);
      float x;
      std::memcpy(&x, &bits, sizeof x);
      return x;
    }
    case FieldType::kF64: {
      double x;
      std::memcpy(&x, &v, sizeof x);
      return x;
    }
    default:
      return std::nan("");
  }
}

std::size_t Format::frameLength(std::span<const std::uint8_t> have) const {
  if (!length_field) return length;
  const auto need = length_field->offset + typeBytes(length_field->type);
  if (have.size() < need) return 0;
  const double v = readBinary(length_field->type, byte_order, have.data() + length_field->offset);
  const double total = v + static_cast<double>(length_adds);
  if (total > static_cast<double>(max_bytes)) return kTooLong;
  if (total < static_cast<double>(std::max(need, minimumLength()))) return kNoFrame;
  return static_cast<std::size_t>(total);
}

std::size_t Format::checksumAt(std::size_t frame_length) const {
  if (checksum_offset) return *checksum_offset;
  const auto n = checksumBytes(checksum);
  return frame_length >= n ? frame_length - n : 0;
}

std::size_t Format::minimumLength() const {
  std::size_t n = sync.size();
  for (const auto& x : fields) n = std::max(n, x.offset + typeBytes(x.type));
  if (length_field) n = std::max(n, length_field->offset + typeBytes(length_field->type));
  if (checksum != Checksum::kNone) {
    n = checksum_offset ? std::max(n, *checksum_offset + checksumBytes(checksum))
                        : n + checksumBytes(checksum);
  }
  return n;
}

std::size_t checksumBytes(Checksum kind) {
  switch (kind) {
    case Checksum::kNone:
      return 0;
    case Checksum::kXor8:
      return 1;
    case Checksum::kCrc16CcittFalse:
    case Checksum::kCrc16Modbus:
      return 2;
    case Checksum::kCrc32:
      return 4;
  }
  return 0;
}

std::uint32_t computeChecksum(Checksum kind, std::span<const std::uint8_t> bytes) {
  switch (kind) {
    case Checksum::kNone:
      return 0;
    case Checksum::kXor8: {
      std::uint8_t x = 0;
      for (auto b : bytes) x ^= b;
      return x;
    }
    case Checksum::kCrc16CcittFalse: {
      boost::crc_optimal<16, 0x1021, 0xFFFF, 0, false, false> crc;
      crc.process_bytes(bytes.data(), bytes.size());
      return crc.checksum();
    }
    case Checksum::kCrc16Modbus: {
      boost::crc_optimal<16, 0x8005, 0xFFFF, 0, true, true> crc;
      crc.process_bytes(bytes.data(), bytes.size());
      return crc.checksum();
    }
    case Checksum::kCrc32: {
      boost::crc_32_type crc;
      crc.process_bytes(bytes.data(), bytes.size());
      return crc.checksum();
    }
  }
  return 0;
}

double toBench(const Mapping& m, double raw) {
  const double v = raw * m.scale + m.offset;
  switch (m.unit) {
    case Unit::kKelvin:
      return v - 273.15;
    case Unit::kDuty:
      return v * m.rated_w;
    case Unit::kPercent:
      return v / 100.0 * m.rated_w;
    case Unit::kSecond:
      return v * 1000.0;
    default:
      return v;
  }
}

double fromBench(const Mapping& m, double value) {
  double v = value;
  switch (m.unit) {
    case Unit::kKelvin:
      v = value + 273.15;
      break;
    case Unit::kDuty:
      v = value / m.rated_w;
      break;
    case Unit::kPercent:
      v = 100.0 * value / m.rated_w;
      break;
    case Unit::kSecond:
      v = value / 1000.0;
      break;
    default:
      break;
  }
  return (v - m.offset) / m.scale;
}

Format parseFormat(std::string_view text, const std::string& source) {
  const auto doc = toml::Document::fromString(text, source);
  const auto root = doc.root();
  root.rejectUnknownKeys({"format", "name", "description", "commands", "framing", "checksum",
                          "decode", "field", "map"});
  if (root.string("format") != kFormatTag)
    root.fail("format", "must be \"" + std::string(kFormatTag) + "\"");
  Format f;
  f.source = source;
  f.name = root.string("name");
  f.description = root.optionalString("description").value_or("");
  const auto commands = root.optionalString("commands").value_or("none");
  if (commands != "none" && commands != "tvc")
    root.fail("commands", "is \"tvc\" (the bench's $TVC commands) or \"none\"");
  f.tvc_commands = commands == "tvc";

  const auto framing = root.table("framing");
  framing.rejectUnknownKeys({"kind", "prefix", "terminator", "max_bytes", "sync", "length",
                             "length_field", "frame_on", "system_id", "component_id"});
  f.framing = pick<Framing>(
      framing, "kind",
      {{"line", Framing::kLine}, {"binary", Framing::kBinary}, {"mavlink2", Framing::kMavlink2}},
      Framing::kLine);
  const bool mav = f.framing == Framing::kMavlink2;
  if (auto m = framing.optionalInteger("max_bytes", kMaxBytes))
    f.max_bytes = static_cast<std::size_t>(*m);

  const auto decode = root.table("decode");
  decode.rejectUnknownKeys({"kind", "delimiter", "pair_separator", "byte_order"});
  f.decoder = pick<Decoder>(decode, "kind",
                            {{"delimited", Decoder::kDelimited},
                             {"keyvalue", Decoder::kKeyValue},
                             {"json", Decoder::kJson},
                             {"struct", Decoder::kStruct},
                             {"mavlink", Decoder::kMavlink}},
                            f.framing == Framing::kBinary ? Decoder::kStruct
                            : mav                         ? Decoder::kMavlink
                                                          : Decoder::kDelimited);
  if ((f.framing == Framing::kBinary) != (f.decoder == Decoder::kStruct))
    decode.fail("kind", "a binary frame is decoded as a struct, and a struct needs binary framing");
  if (mav != (f.decoder == Decoder::kMavlink))
    decode.fail("kind",
                "MAVLink packets are decoded as mavlink, and mavlink needs mavlink2 framing");
  f.delimiter = decode.optionalString("delimiter").value_or(",");
  f.pair_separator = decode.optionalString("pair_separator").value_or("=");
  if (f.delimiter.empty()) decode.fail("delimiter", "must not be empty");
  if (f.pair_separator.empty()) decode.fail("pair_separator", "must not be empty");
  f.byte_order = pick(decode, "byte_order", byteOrders(), ByteOrder::kLittle);

  if (!mav) {
    for (auto key : {"frame_on", "system_id", "component_id"})
      if (framing.has(key)) framing.fail(key, "applies to mavlink2 framing only");
  }
  if (mav) {
    for (auto key : {"prefix", "terminator", "sync", "length", "length_field", "max_bytes"})
      if (framing.has(key)) framing.fail(key, "does not apply to mavlink2 framing (its own)");
    constexpr Range kId{0.0, 255.0, ""};
    f.system_id = static_cast<int>(framing.optionalInteger("system_id", kId).value_or(-1));
    f.component_id = static_cast<int>(framing.optionalInteger("component_id", kId).value_or(-1));
    f.max_bytes = mavlink::kHeaderBytes + 255 + 2 + mavlink::kSignatureBytes;
    if (root.optionalTable("checksum"))
      root.fail("checksum", "MAVLink packets carry their own (CRC-16/MCRF4XX with CRC_EXTRA)");
  } else if (f.framing == Framing::kLine) {
    for (auto key : {"sync", "length", "length_field"})
      if (framing.has(key)) framing.fail(key, "applies to binary framing only");
    f.prefix = framing.optionalString("prefix").value_or("");
    f.terminator = framing.optionalString("terminator").value_or("\r\n");
    if (f.terminator != "\n" && f.terminator != "\r\n")
      framing.fail("terminator", "is \"\\n\" or \"\\r\\n\" (a line ends at LF)");
    if (f.prefix.find('\n') != std::string::npos) framing.fail("prefix", "must not hold a LF");
  } else {
    for (auto key : {"prefix", "terminator"})
      if (framing.has(key)) framing.fail(key, "applies to line framing only");
    for (double b : framing.numberArray("sync", kByte)) {
      if (b != std::floor(b)) framing.fail("sync", "holds whole bytes (0 ... 255)");
      f.sync.push_back(static_cast<std::uint8_t>(b));
    }
    if (f.sync.empty()) framing.fail("sync", "needs at least one byte (where a frame starts)");
    if (framing.has("length") == framing.has("length_field"))
      framing.fail("length", "give either a fixed length or a length_field");
    if (auto n = framing.optionalInteger("length", kMaxBytes)) {
      f.length = static_cast<std::size_t>(*n);
      if (f.length > f.max_bytes) f.max_bytes = f.length;
    } else {
      const auto lf = framing.table("length_field");
      lf.rejectUnknownKeys({"offset", "type", "adds"});
      Field x;
      x.name = "length";
      x.line = lf.line();
      x.type = pick(lf, "type", fieldTypes(), FieldType::kU8);
      if (x.type != FieldType::kU8 && x.type != FieldType::kU16)
        lf.fail("type", "a length is u8 or u16");
      if (!lf.has("offset")) lf.fail("offset", "is required (the length's byte offset)");
      x.offset = static_cast<std::size_t>(*lf.optionalInteger("offset", kOffset));
      if (x.offset < f.sync.size()) lf.fail("offset", "overlaps the sync bytes");
      f.length_adds = lf.optionalInteger("adds", kLengthAdds).value_or(0);
      f.length_field = x;
    }
  }

  if (auto c = root.optionalTable("checksum")) {
    c->rejectUnknownKeys({"kind", "separator", "skip", "offset", "from", "byte_order"});
    f.checksum = pick<Checksum>(*c, "kind",
                                {{"none", Checksum::kNone},
                                 {"xor", Checksum::kXor8},
                                 {"crc16-ccitt-false", Checksum::kCrc16CcittFalse},
                                 {"crc16-modbus", Checksum::kCrc16Modbus},
                                 {"crc32", Checksum::kCrc32}},
                                Checksum::kNone);
    if (f.framing == Framing::kLine) {
      for (auto key : {"offset", "from", "byte_order"})
        if (c->has(key)) c->fail(key, "applies to a binary frame's checksum only");
      f.separator = c->optionalString("separator").value_or("*");
      if (f.separator.empty()) c->fail("separator", "must not be empty");
      f.skip = static_cast<std::size_t>(c->optionalInteger("skip", kOffset).value_or(0));
    } else {
      for (auto key : {"separator", "skip"})
        if (c->has(key)) c->fail(key, "applies to a line's checksum only");
      if (auto at = c->optionalInteger("offset", kOffset))
        f.checksum_offset = static_cast<std::size_t>(*at);
      f.checksum_from = static_cast<std::size_t>(c->optionalInteger("from", kOffset).value_or(0));
      f.checksum_order = pick(*c, "byte_order", byteOrders(), ByteOrder::kLittle);
    }
  }

  for (const auto& t : root.tableArray("field")) f.fields.push_back(parseField(t, f.decoder));
  if (f.fields.empty()) root.fail("field", "declare the frame's fields ([[field]] tables)");
  for (std::size_t i = 0; i < f.fields.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (f.fields[i].name == f.fields[j].name)
        throw InputError(source, f.fields[i].line, "field.name",
                         "'" + f.fields[i].name + "' is declared twice");
    }
  }
  if (f.framing == Framing::kBinary) checkStruct(f, root);
  if (mav) {
    const auto on = framing.string("frame_on");
    f.frame_on = fieldIndex(f, framing, "frame_on", on);
  }

  const auto map = root.table("map");
  map.rejectUnknownKeys({"sequence", "time", "t0", "t1", "t2", "t3", "heater", "status"});
  const std::map<std::string, Unit> temperature = {{"C", Unit::kCelsius}, {"K", Unit::kKelvin}};
  if (map.has("sequence")) f.sequence = parseMapping(f, map, "sequence", {}, Unit::kNone);
  f.time = parseMapping(f, map, "time", {{"ms", Unit::kMillisecond}, {"s", Unit::kSecond}},
                        Unit::kMillisecond);
  for (int i = 0; i < 4; ++i) {
    f.nodes[static_cast<std::size_t>(i)] =
        parseMapping(f, map, "t" + std::to_string(i), temperature, Unit::kCelsius);
  }
  f.heater = parseMapping(f, map, "heater",
                          {{"W", Unit::kWatt}, {"duty", Unit::kDuty}, {"percent", Unit::kPercent}},
                          Unit::kWatt);
  if (map.has("status")) f.status = parseMapping(f, map, "status", {}, Unit::kNone);
  return f;
}

std::string formatText(const std::string& spec) {
  return readSpec(
      spec, {embedded::payload_formats::find, embedded::payload_formats::names, "payload format"});
}

Format loadFormat(const std::string& spec) { return parseFormat(formatText(spec), spec); }

std::vector<std::string> builtinFormatNames() {
  std::vector<std::string> out;
  for (auto n : embedded::payload_formats::names()) out.push_back("builtin:" + std::string(n));
  return out;
}

const Format& tvpFormat() {
  static const Format f = loadFormat("builtin:tvp");
  return f;
}

}  // namespace tvac::payload_format
