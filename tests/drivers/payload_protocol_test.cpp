#include <gtest/gtest.h>

#include <random>

#include "drivers/payload/protocol.h"

namespace tvac::drivers::payload {
namespace {

// Golden frames; CRCs computed independently (Python: binascii.crc_hqx(body, 0xFFFF)).
const std::string kFrame1 = "$TVP,1042,4168000,31.250,4.875,2.188,-12.625,1.500,0000*D9F1\r\n";
const std::string kFrame2 = "$TVP,1043,4172000,31.125,4.875,2.250,-12.750,1.500,0020*1346\r\n";

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::vector<Frame> parseAll(Parser& p, const std::string& s) {
  std::vector<Frame> out;
  p.feed(bytes(s), [&](const Frame& f) { out.push_back(f); });
  return out;
}

TEST(PayloadProtocol, CrcHasTheStandardCheckValue) {
  EXPECT_EQ(crc16CcittFalse(bytes("123456789")), 0x29B1);
}

TEST(PayloadProtocol, ParsesAGoldenFrame) {
  Parser p;
  const auto frames = parseAll(p, kFrame1);
  ASSERT_EQ(frames.size(), 1u);
  const auto& f = frames[0];
  EXPECT_EQ(f.sequence, 1042u);
  EXPECT_EQ(f.payload_time_ms, 4168000u);
  EXPECT_DOUBLE_EQ(f.node_c[0], 31.25);
  EXPECT_DOUBLE_EQ(f.node_c[3], -12.625);
  EXPECT_DOUBLE_EQ(f.heater_w, 1.5);
  EXPECT_EQ(f.status, 0);
  const auto second = parseAll(p, kFrame2);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0].status, kHeaterSaturated);
  EXPECT_EQ(p.stats().frames, 2u);
  EXPECT_EQ(p.stats().missing, 0u);
}

TEST(PayloadProtocol, AFrameSplitIntoSingleBytesArrivesOnce) {
  Parser p;
  std::vector<Frame> frames;
  for (char c : kFrame1 + kFrame2) {
    const std::uint8_t b = static_cast<std::uint8_t>(c);
    p.feed({&b, 1}, [&](const Frame& f) { frames.push_back(f); });
  }
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].sequence, 1043u);
}

TEST(PayloadProtocol, ResyncsAfterGarbageAndCountsIt) {
  Parser p;
  const auto frames = parseAll(p, "\x01\xff noise " + kFrame1.substr(0, 20) + kFrame2);
  ASSERT_EQ(frames.size(), 1u);  // the torn first frame is dropped, the second is read
  EXPECT_EQ(frames[0].sequence, 1043u);
  EXPECT_EQ(p.stats().garbage_bytes, 9u);
  EXPECT_EQ(p.stats().malformed, 1u);
}

TEST(PayloadProtocol, CountsBadCrcMissingFramesAndRestarts) {
  Parser p;
  std::string corrupted = kFrame1;
  corrupted[12] = '9';  // a digit of t_ms changed: still well-formed, CRC wrong
  parseAll(p, corrupted);
  EXPECT_EQ(p.stats().bad_crc, 1u);
  parseAll(p, kFrame1);
  // 1042 -> 1045 loses two frames
  const std::string body = "TVP,1045,4180000,31.0,4.8,2.2,-12.9,1.5,0000";
  char crc[8];
  std::snprintf(crc, sizeof crc, "%04X", crc16CcittFalse(bytes(body)));
  parseAll(p, "$" + body + "*" + crc + "\r\n");
  EXPECT_EQ(p.stats().missing, 2u);
  parseAll(p, kFrame1);  // back to 1042: the payload restarted
  EXPECT_EQ(p.stats().restarts, 1u);
  EXPECT_EQ(p.stats().frames, 3u);
}

TEST(PayloadProtocol, OversizedLinesAreDiscardedWithinBoundedMemory) {
  Parser p;
  const auto frames = parseAll(p, "$TVP," + std::string(100000, '7') + "\r\n" + kFrame1);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(p.stats().oversized, 1u);
  EXPECT_LE(sizeof(Parser), 512u);  // the parser's storage is fixed, whatever arrives
}

TEST(PayloadProtocol, MalformedFieldsAreRejected) {
  for (const std::string line :
       {"$TVP,1,2,3,4,5,6,7*0000\r\n", "$TVP,a,2,3,4,5,6,7,0000*0000\r\n",
        "$TVP,1,2,3,4,5,6,7,0000,9*0000\r\n", "$TVP,1,2,3,4,5,6,7,00000*0000\r\n",
        "$XYZ,1,2,3,4,5,6,7,0000*0000\r\n", "$TVP,1,2,3,4,5,6,7,0000*00G0\r\n"}) {
    Parser p;
    EXPECT_TRUE(parseAll(p, line).empty()) << line;
    EXPECT_EQ(p.stats().malformed, 1u) << line;
  }
}

TEST(PayloadProtocol, SeededRandomStreamsNeverCrashAndKeepEveryIntactFrame) {
  std::mt19937 rng(20261213);
  for (int trial = 0; trial < 200; ++trial) {
    std::string stream;
    int intact = 0;
    std::uniform_int_distribution<int> kind(0, 4), len(0, 300), byte(0, 255);
    for (int piece = 0; piece < 30; ++piece) {
      switch (kind(rng)) {
        case 0:
        case 1:
          stream += kFrame1;
          ++intact;
          break;
        case 2: {  // random bytes, then a newline so they cannot swallow the next frame
          const int n = len(rng);
          for (int i = 0; i < n; ++i) stream += static_cast<char>(byte(rng));
          stream += '\n';
          break;
        }
        case 3:  // a truncated frame, ended by a newline
          stream +=
              kFrame2.substr(0, static_cast<std::size_t>(len(rng)) % (kFrame2.size() - 2)) + "\n";
          break;
        default:  // an oversized line
          stream += "$" + std::string(static_cast<std::size_t>(len(rng)) + 200, 'x') + "\n";
      }
    }
    Parser p;
    int got = 0;
    std::size_t pos = 0;
    std::uniform_int_distribution<int> chunk(1, 64);
    while (pos < stream.size()) {
      const auto n = std::min(stream.size() - pos, static_cast<std::size_t>(chunk(rng)));
      p.feed(bytes(stream.substr(pos, n)), [&](const Frame& f) {
        EXPECT_EQ(f.sequence, 1042u);
        ++got;
      });
      pos += n;
    }
    // Random bytes may contain a '$' that opens a frame the next intact frame's '$' resyncs;
    // every intact frame still arrives (a frame of kFrame2 could only arrive whole, and none is).
    EXPECT_EQ(got, intact) << "trial " << trial;
  }
}

}  // namespace
}  // namespace tvac::drivers::payload
