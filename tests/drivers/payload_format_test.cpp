// The declared payload formats (payload_formats/format.h) and the driver's decoder by them:
// each shipped format's golden frame, the binary framing's upsets, and the format file's errors.
// Golden bytes and checksums computed independently of our code (Python: bitwise CRC-16/CCITT-
// FALSE and CRC-16/MODBUS loops, zlib.crc32, struct.pack for the binary frame).
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <random>

#include "common/input_error.h"
#include "drivers/payload/protocol.h"
#include "payload_formats/format.h"
#include "payload_formats/mavlink.h"

namespace tvac::drivers::payload {
namespace {

namespace pf = payload_format;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::shared_ptr<const pf::Format> shipped(const std::string& name) {
  return std::make_shared<const pf::Format>(pf::loadFormat("builtin:" + name));
}

std::vector<Frame> parseAll(Parser& p, const std::string& s) {
  std::vector<Frame> out;
  p.feed(bytes(s), [&](const Frame& f) { out.push_back(f); });
  return out;
}

// AA 55 | 20 | seq 1042 | t 4168000 ms | 31.25 4.88 2.19 -12.63 °C (0.01) | 1500 mW | 0 | CRC
const std::string kBinary = std::string(
    "\xAA\x55\x14\x12\x04\x00\x00\x40\x99\x3F\x00\x35\x0C\xE8\x01\xDB\x00\x11\xFB\xDC\x05\x00\x00"
    "\x2B\x31",
    25);

// MAVLink 2 streams by tests/drivers/mavlink_golden.py (from the serialization guide; its CRC_EXTRA
// of HEARTBEAT, SCALED_PRESSURE, NAMED_VALUE_FLOAT and ATTITUDE are the published 50, 115, 170
// and 39): a heartbeat and a TVAC_PAYLOAD; a heartbeat, NAMED_VALUE_FLOAT T0, SCALED_PRESSURE,
// T2, T3 and HEATER.
const std::string kMavlink = std::string(
    "\xFD\x09\x00\x00\x00\x01\x19\x00\x00\x00\x00\x00\x00\x00\x12\x08\x00\x04\x03\xA2\xEB\xFD\x1D"
    "\x00\x00\x01\x01\x19\x1C\xD4\x00\x40\x99\x3F\x00\x12\x04\x00\x00\x00\x00\xFA\x41\x00\x00\x9C"
    "\x40\x00\x00\x0C\x40\x00\x00\x4A\xC1\x00\x00\xC0\x3F\x20\xAB\x81",
    62);
const std::string kMavlinkNamed = std::string(
    "\xFD\x09\x00\x00\x00\x01\x19\x00\x00\x00\x00\x00\x00\x00\x12\x08\x00\x04\x03\xA2\xEB\xFD\x0A"
    "\x00\x00\x01\x01\x19\xFB\x00\x00\x40\x99\x3F\x00\x00\x00\xFA\x41\x54\x30\x7B\x7D\xFD\x0E\x00"
    "\x00\x02\x01\x19\x1D\x00\x00\x40\x99\x3F\x00\x00\x00\x00\x00\x00\x00\x00\x00\xE8\x01\xF8\xB1"
    "\xFD\x0A\x00\x00\x03\x01\x19\xFB\x00\x00\x40\x99\x3F\x00\x00\x00\x0C\x40\x54\x32\x50\xD6\xFD"
    "\x0A\x00\x00\x04\x01\x19\xFB\x00\x00\x40\x99\x3F\x00\x00\x00\x4A\xC1\x54\x33\xCA\x74\xFD\x0E"
    "\x00\x00\x05\x01\x19\xFB\x00\x00\x40\x99\x3F\x00\x00\x00\xC0\x3F\x48\x45\x41\x54\x45\x52\x56"
    "\xC2",
    139);
const std::string kAttitude = std::string(
    "\xFD\x08\x00\x00\x06\x01\x19\x1E\x00\x00\x40\x99\x3F\x00\xCD\xCC\xCC\x3D\xF2\xF4", 20);
const std::string kSigned = std::string(
    "\xFD\x0C\x01\x00\x07\x01\x19\x1C\xD4\x00\x28\x9D\x3F\x00\x13\x04\x00\x00\x00\x00\xF8\x41\x0B"
    "\xE8\x01\x02\x03\x04\x05\x06\x07\x08\x09\x0A\x0B\x0C\x0D",
    37);

struct Golden {
  const char* format;
  std::string frame;
  double node_c[4];
  double heater_w;
  std::uint16_t status;
  std::uint32_t sequence = 1042;
};

const Golden kGolden[] = {
    {"tvp",
     "$TVP,1042,4168000,31.250,4.875,2.188,-12.625,1.500,0000*D9F1\r\n",
     {31.25, 4.875, 2.188, -12.625},
     1.5,
     0},
    {"csv",
     "PL,1042,4168.00,304.400,278.025,275.338,260.525,0.3750,49\n",  // flags 0x31
     {31.25, 4.875, 2.188, -12.625},
     1.5,
     kHeaterSaturated | kSensor0Fault | kSensor1Fault},
    {"nmea-kv",
     "$PLKV,N=1042,T=4168000,H=31.25,B=4.88,A=2.19,S=-12.63,P=37.5,F=0*26\r\n",
     {31.25, 4.88, 2.19, -12.63},
     1.5,
     0},
    {"json-lines",
     "{\"seq\":1042,\"time_ms\":4168000,\"temp\":{\"heater\":31.25,\"board\":4.875,\"air\":2.188,"
     "\"skin\":-12.625},\"heater_mw\":1500,\"status\":\"0020\"}\n",
     {31.25, 4.875, 2.188, -12.625},
     1.5,
     kHeaterSaturated},
    {"binary", kBinary, {31.25, 4.88, 2.19, -12.63}, 1.5, 0},
    {"mavlink", kMavlink, {31.25, 4.875, 2.1875, -12.625}, 1.5, kHeaterSaturated},
    {"mavlink-named", kMavlinkNamed, {31.25, 4.88, 2.1875, -12.625}, 1.5, 0, 0},
};

TEST(PayloadFormat, ChecksumsHaveTheirStandardCheckValues) {
  const auto nine = bytes("123456789");
  EXPECT_EQ(pf::computeChecksum(pf::Checksum::kXor8, nine), 0x31u);
  EXPECT_EQ(pf::computeChecksum(pf::Checksum::kCrc16CcittFalse, nine), 0x29B1u);
  EXPECT_EQ(pf::computeChecksum(pf::Checksum::kCrc16Modbus, nine), 0x4B37u);
  EXPECT_EQ(pf::computeChecksum(pf::Checksum::kCrc32, nine), 0xCBF43926u);
}

TEST(PayloadFormat, EveryShippedFormatIsTestedByAGoldenFrame) {
  std::vector<std::string> tested;
  for (const auto& g : kGolden) tested.push_back(std::string("builtin:") + g.format);
  EXPECT_EQ(pf::builtinFormatNames(), tested);
}

TEST(PayloadFormat, EachShippedFormatDecodesItsGoldenFrame) {
  for (const auto& g : kGolden) {
    SCOPED_TRACE(g.format);
    Parser p(shipped(g.format));
    const auto frames = parseAll(p, g.frame);
    ASSERT_EQ(frames.size(), 1u) << "malformed " << p.stats().malformed << ", bad checksum "
                                 << p.stats().bad_crc;
    const auto& f = frames[0];
    EXPECT_EQ(f.sequence, g.sequence);
    EXPECT_EQ(f.payload_time_ms, 4168000u);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(f.node_c[i], g.node_c[i], 1e-9) << "T" << i;
    EXPECT_NEAR(f.heater_w, g.heater_w, 1e-12);
    EXPECT_EQ(f.status, g.status);
    // Byte by byte, as a slow line delivers it: the same frame, once.
    Parser slow(shipped(g.format));
    std::vector<Frame> one;
    for (char c : g.frame) {
      const auto b = static_cast<std::uint8_t>(c);
      slow.feed({&b, 1}, [&](const Frame& x) { one.push_back(x); });
    }
    ASSERT_EQ(one.size(), 1u);
    EXPECT_EQ(one[0].payload_time_ms, f.payload_time_ms);
    // One byte changed inside the checked part: not delivered, and counted.
    if (p.format().checksum != pf::Checksum::kNone ||
        p.format().framing == pf::Framing::kMavlink2) {
      std::string bad = g.frame;
      bad[bad.size() / 2] ^= 0x01;
      Parser q(shipped(g.format));
      EXPECT_TRUE(parseAll(q, bad).empty());
      if (p.format().framing == pf::Framing::kMavlink2)  // a packet's magic hit: its bytes garbage
        EXPECT_GT(q.stats().bad_crc + q.stats().garbage_bytes, 0u);
      else
        EXPECT_EQ(q.stats().bad_crc + q.stats().malformed, 1u);
    }
  }
}

TEST(PayloadFormat, TheDeclaredTvpIsTheBenchsOwnParser) {
  Parser declared(shipped("tvp"));
  Parser own;
  EXPECT_EQ(own.format().name, "tvp");
  EXPECT_TRUE(own.format().tvc_commands);
  const std::string stream = kGolden[0].frame + "noise$TVP,1,2*0000\r\n" + kGolden[0].frame;
  EXPECT_EQ(parseAll(declared, stream).size(), parseAll(own, stream).size());
  EXPECT_EQ(declared.stats().malformed, own.stats().malformed);
  EXPECT_EQ(declared.stats().garbage_bytes, own.stats().garbage_bytes);
}

TEST(PayloadFormat, KeyValueTakesItsKeysInAnyOrderAndSkipsUnknownOnes) {
  const auto f = shipped("nmea-kv");
  // Checksums by Python (XOR of the bytes between '$' and '*').
  Parser p(f);
  auto frames =
      parseAll(p, "$PLKV,T=4168000,N=1042,V=12.1,H=31.25,B=4.88,A=2.19,S=-12.63,P=37.5,F=0*7D\r\n");
  ASSERT_EQ(frames.size(), 1u) << p.stats().malformed << " " << p.stats().bad_crc;
  EXPECT_EQ(frames[0].sequence, 1042u);
  // A mapped key missing: malformed.
  Parser q(f);
  EXPECT_TRUE(
      parseAll(q, "$PLKV,N=1042,T=4168000,H=31.25,B=4.88,A=2.19,P=37.5,F=0*61\r\n").empty());
  EXPECT_EQ(q.stats().malformed, 1u);
}

TEST(PayloadFormat, ACsvLineWithTheWrongTagOrFieldCountIsMalformed) {
  Parser p(shipped("csv"));
  EXPECT_TRUE(parseAll(p, "XX,1042,4168.00,304.400,278.025,275.338,260.525,0.3750,0\n").empty());
  EXPECT_TRUE(parseAll(p, "PL,1042,4168.00,304.400,278.025,275.338,260.525,0.3750\n").empty());
  EXPECT_TRUE(parseAll(p, "PL,1042,4168.00,304.4x0,278.025,275.338,260.525,0.3750,0\n").empty());
  EXPECT_EQ(p.stats().malformed, 3u);
  EXPECT_EQ(parseAll(p, "\nPL,7,1.00,300,300,300,300,0,0\r\n").size(), 1u);  // blank line: nothing
  EXPECT_EQ(p.stats().malformed, 3u);
}

TEST(PayloadFormat, BinaryFramesAreFoundBehindGarbageFalseSyncsAndDamagedFrames) {
  const auto f = shipped("binary");
  std::string second = kBinary;
  second[3] = '\x13';  // seq 1043: the CRC no longer matches, so recompute it as the payload would
  {
    const auto crc = pf::computeChecksum(pf::Checksum::kCrc16Modbus, bytes(second.substr(2, 21)));
    second[23] = static_cast<char>(crc & 0xFF);
    second[24] = static_cast<char>(crc >> 8);
  }
  std::string damaged = kBinary;
  damaged[12] ^= 0x40;
  Parser p(f);
  const std::string stream =
      std::string("\x01\xAA\x00\xAA", 4) + kBinary + damaged + "\xAA" + second;
  const auto frames = parseAll(p, stream);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].sequence, 1042u);
  EXPECT_EQ(frames[1].sequence, 1043u);
  EXPECT_EQ(p.stats().bad_crc, 1u);
  EXPECT_EQ(p.stats().frames, 2u);
  EXPECT_GT(p.stats().garbage_bytes, 0u);
  // A length byte no frame has (0xFF: past max_bytes) is not taken for a frame.
  Parser q(f);
  EXPECT_EQ(parseAll(q, std::string("\xAA\x55\xFF", 3) + kBinary).size(), 1u);
  EXPECT_EQ(q.stats().oversized, 1u);
}

TEST(PayloadFormat, SeededRandomStreamsNeverCrashAndKeepEveryIntactFrame) {
  std::mt19937 rng(7);
  for (const auto& g : kGolden) {
    SCOPED_TRACE(g.format);
    Parser p(shipped(g.format));
    std::string stream;
    int intact = 0;
    for (int k = 0; k < 200; ++k) {
      if (rng() % 3 == 0) {
        for (int n = static_cast<int>(rng() % 40); n > 0; --n) {
          char c = static_cast<char>(rng() % 256);
          if (c == '\n') c = ' ';  // noise that ends no line: the next frame stays intact
          stream += c;
        }
        stream += g.frame.back() == '\n' ? "\n" : "";  // lines: the noise ends as its own line
      }
      stream += g.frame;
      ++intact;
    }
    std::size_t got = 0;
    for (std::size_t pos = 0; pos < stream.size();) {
      const std::size_t n = std::min<std::size_t>(1 + rng() % 64, stream.size() - pos);
      p.feed(bytes(stream.substr(pos, n)), [&](const Frame&) { ++got; });
      pos += n;
    }
    EXPECT_EQ(got, static_cast<std::size_t>(intact));
  }
}

TEST(PayloadFormat, MavlinkPacketsAreCheckedByTheirCrcExtraAndOthersAreSkipped) {
  namespace mav = pf::mavlink;
  // The published CRC_EXTRA of each message, from its definition.
  EXPECT_EQ(mav::findMessage("HEARTBEAT")->crc_extra, 50);
  EXPECT_EQ(mav::findMessage("SCALED_PRESSURE")->crc_extra, 115);
  EXPECT_EQ(mav::findMessage("NAMED_VALUE_FLOAT")->crc_extra, 170);
  EXPECT_EQ(mav::findMessage(54300u)->crc_extra, 156);  // TVAC_PAYLOAD (the Python's)
  EXPECT_EQ(mav::x25(bytes("123456789")), 0x6F91);      // CRC-16/MCRF4XX's check value
  // A message the format does not know (ATTITUDE) between the packets, a signed packet (its
  // signature skipped), a damaged one, and a packet of another system: the frames of this
  // system arrive, the rest is counted.
  Parser p(shipped("mavlink"));
  std::string damaged = kMavlink;
  damaged[40] ^= 0x10;
  std::vector<Frame> frames = parseAll(p, kAttitude + kMavlink + kSigned + damaged);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].sequence, 1043u);
  EXPECT_EQ(frames[1].payload_time_ms, 4169000u);
  EXPECT_DOUBLE_EQ(frames[1].node_c[0], 31.0);
  EXPECT_EQ(p.stats().bad_crc, 1u);
  EXPECT_EQ(p.stats().missing, 0u);
  Parser named(shipped("mavlink-named"));  // system_id = 1
  std::string other = kMavlinkNamed;
  for (std::size_t at = 0; at < other.size();) {  // the same stream from system 2
    other[at + 5] = 2;
    std::uint16_t crc =
        mav::x25(bytes(other.substr(at + 1, 9 + static_cast<unsigned char>(other[at + 1]))));
    const auto id = static_cast<unsigned char>(other[at + 7]);
    crc = mav::x25({&mav::findMessage(static_cast<std::uint32_t>(id))->crc_extra, 1}, crc);
    const std::size_t end = at + 10 + static_cast<unsigned char>(other[at + 1]);
    other[end] = static_cast<char>(crc & 0xFF);
    other[end + 1] = static_cast<char>(crc >> 8);
    at = end + 2;
  }
  EXPECT_TRUE(parseAll(named, other).empty());
  EXPECT_EQ(named.stats().bad_crc, 0u);
  EXPECT_EQ(named.stats().garbage_bytes, other.size());
  EXPECT_EQ(parseAll(named, kMavlinkNamed).size(), 1u);
  // A frame needs every value it maps: HEATER alone after a reconnect completes none.
  named.resetLine();
  EXPECT_TRUE(parseAll(named, kMavlinkNamed.substr(kMavlinkNamed.size() - 26)).empty());
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// docs/payload-formats.md's worked example is campaigns/formats/acme-pl3.toml (the same text,
// a test of it), its lines decode (their XOR by Python), and the error the page shows is the one
// its typo gives.
TEST(PayloadFormat, TheDocsWorkedExampleIsTheShippedFileAndDecodesItsLines) {
  const std::string source = TVAC_SOURCE_DIR;
  const auto doc = readFile(source + "/docs/payload-formats.md");
  auto text = readFile(source + "/campaigns/formats/acme-pl3.toml");
  const auto body = text.substr(text.find('\n') + 1);  // the file's first line says where from
  EXPECT_NE(doc.find("```toml\n" + body + "```"), std::string::npos)
      << "docs/payload-formats.md and campaigns/formats/acme-pl3.toml differ";
  const auto f =
      std::make_shared<const pf::Format>(pf::parseFormat(text, "campaigns/formats/acme-pl3.toml"));
  Parser p(f);
  const auto frames = parseAll(
      p,
      "#PL3;ctr=81;up=81.02;th=305.12;tb=283.40;ta=281.95;ts=270.33;duty=41;err=00*0D\r\n"
      "#PL3;ctr=82;up=82.02;th=305.10;tb=283.41;ta=281.95;ts=270.30;duty=40;err=31*0E\r\n");
  ASSERT_EQ(frames.size(), 2u) << p.stats().malformed << " " << p.stats().bad_crc;
  EXPECT_EQ(frames[0].sequence, 81u);
  EXPECT_EQ(frames[0].payload_time_ms, 81020u);
  EXPECT_NEAR(frames[0].node_c[0], 31.97, 1e-9);
  EXPECT_NEAR(frames[0].node_c[3], -2.82, 1e-9);
  EXPECT_NEAR(frames[0].heater_w, 1.64, 1e-12);
  EXPECT_EQ(frames[0].status, 0);
  EXPECT_EQ(frames[1].status, kHeaterFault | kSensor0Fault | kSensor1Fault);
  EXPECT_FALSE(f->tvc_commands);
  text.replace(text.find("t3 = { field = \"ts\""), 19, "t3 = { field = \"tz\"");
  try {
    pf::parseFormat(text, "campaigns/formats/acme-pl3.toml");
    FAIL() << "the typo was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(doc.find(std::string("error: ") + e.what()), std::string::npos) << e.what();
  }
}

std::string formatError(const std::string& text) {
  try {
    pf::parseFormat(text, "my-payload.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const std::string kMinimal = R"(format = "tvac-payload-format/1"
name = "mine"
[framing]
kind = "line"
[decode]
kind = "delimited"
[[field]]
name = "t"
[[field]]
name = "a"
[[field]]
name = "b"
[map]
time = { field = "t", unit = "s" }
t0 = { field = "a" }
t1 = { field = "a" }
t2 = { field = "a" }
t3 = { field = "b" }
heater = { field = "b" }
)";

TEST(PayloadFormat, AMinimalFormatParsesAndDecodes) {
  const auto f = std::make_shared<const pf::Format>(pf::parseFormat(kMinimal, "my-payload.toml"));
  Parser p(f);
  const auto frames = parseAll(p, "1.5,20,0.25\n2.5,21,0.5\n");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].payload_time_ms, 2500u);
  EXPECT_EQ(frames[1].sequence, 1u);  // no counter sent: the frames are counted
  EXPECT_DOUBLE_EQ(frames[1].node_c[3], 0.5);
}

TEST(PayloadFormat, AFormatFilesMistakesNameTheFileLineAndField) {
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = kMinimal;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  auto e = formatError(with("t3 = { field = \"b\" }", "t3 = { field = \"c\" }"));
  EXPECT_NE(e.find("my-payload.toml:18"), std::string::npos) << e;
  EXPECT_NE(e.find("names the field 'c', which is not declared (declared: t, a, b)"),
            std::string::npos)
      << e;
  e = formatError(
      with("heater = { field = \"b\" }", "heater = { field = \"b\", unit = \"duty\" }"));
  EXPECT_NE(e.find("rated_w"), std::string::npos) << e;
  e = formatError(with("time = { field = \"t\", unit = \"s\" }\n", ""));
  EXPECT_NE(e.find("'map.time'"), std::string::npos) << e;
  e = formatError(with("kind = \"delimited\"", "kind = \"delimted\""));
  EXPECT_NE(e.find("unknown value 'delimted'"), std::string::npos) << e;
  e = formatError(with("[framing]\nkind = \"line\"", "[framing]\nkind = \"line\"\nsync = [1]"));
  EXPECT_NE(e.find("applies to binary framing only"), std::string::npos) << e;
  e = formatError(with("name = \"t\"\n", "name = \"t\"\ntipe = \"integer\"\n"));
  EXPECT_NE(e.find("tipe"), std::string::npos) << e;
  // A struct field past the end of its frame.
  const std::string binary = R"(format = "tvac-payload-format/1"
name = "bin"
[framing]
kind = "binary"
sync = [0x7E]
length = 8
[decode]
kind = "struct"
[[field]]
name = "t"
type = "u32"
offset = 1
[[field]]
name = "x"
type = "i16"
offset = 7
[map]
time = { field = "t" }
t0 = { field = "x" }
t1 = { field = "x" }
t2 = { field = "x" }
t3 = { field = "x" }
heater = { field = "x" }
)";
  e = formatError(binary);
  EXPECT_NE(e.find("my-payload.toml:13"), std::string::npos) << e;
  EXPECT_NE(e.find("reaches past the frame"), std::string::npos) << e;
}

}  // namespace
}  // namespace tvac::drivers::payload
