// Golden frames taken from PROTOCOLS.md (from the instruments' manuals; the Modbus frames were
// cross-checked against libmodbus there), in both directions.

#include <gtest/gtest.h>

#include "drivers/espec/protocol.h"
#include "drivers/fluke_1529/protocol.h"
#include "drivers/keysight_daq970a/protocol.h"
#include "drivers/pfeiffer_tpg/protocol.h"
#include "drivers/watlow_f4t/protocol.h"

namespace tvac::drivers {
namespace {

using Bytes = std::vector<std::uint8_t>;

TEST(F4tProtocol, CrcHasTheStandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(f4t::crc16Modbus({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0x4B37);
}

TEST(F4tProtocol, RequestsMatchTheManualsFrames) {
  EXPECT_EQ(f4t::readHoldingRequest(1, f4t::kProcessValue, 2),
            (Bytes{0x01, 0x03, 0x0B, 0x04, 0x00, 0x02, 0x87, 0xEE}));
  EXPECT_EQ(f4t::readHoldingRequest(1, 27586, 2),
            (Bytes{0x01, 0x03, 0x6B, 0xC2, 0x00, 0x02, 0x79, 0xD3}));
  EXPECT_EQ(f4t::writeFloatRequest(1, f4t::kSetPoint, -40.0f),
            (Bytes{0x01, 0x10, 0x0A, 0xDE, 0x00, 0x02, 0x04, 0x00, 0x00, 0xC2, 0x20, 0x51, 0x67}));
  EXPECT_EQ(f4t::loopRegister(f4t::kSetPoint, 2), 2942);
  EXPECT_EQ(f4t::loopRegister(f4t::kProcessValue, 2), 2980);
}

TEST(F4tProtocol, RepliesParseToValues) {
  std::string error;
  const Bytes read{0x01, 0x03, 0x04, 0x00, 0x00, 0x41, 0xC8, 0xCB, 0xF5};
  EXPECT_EQ(f4t::replyLength(f4t::kReadHolding, read), read.size());
  const auto r = f4t::parseReply(read, 1, f4t::kReadHolding, error);
  ASSERT_TRUE(r) << error;
  ASSERT_EQ(r->registers.size(), 2u);
  EXPECT_EQ(f4t::registersToFloat(r->registers[0], r->registers[1]), 25.0f);  // low word first

  const Bytes write{0x01, 0x10, 0x0A, 0xDE, 0x00, 0x02, 0x22, 0x2A};
  const auto w = f4t::parseReply(write, 1, f4t::kWriteMultiple, error);
  ASSERT_TRUE(w) << error;
  EXPECT_EQ(w->echo_register, f4t::kSetPoint);
  EXPECT_EQ(w->echo_value, 2);

  const Bytes exception{0x01, 0x83, 0x02, 0xC0, 0xF1};
  EXPECT_EQ(f4t::replyLength(f4t::kReadHolding, exception), 5u);
  const auto e = f4t::parseReply(exception, 1, f4t::kReadHolding, error);
  ASSERT_TRUE(e) << error;
  ASSERT_TRUE(e->exception);
  EXPECT_EQ(*e->exception, 2);
  EXPECT_EQ(f4t::exceptionText(2), "illegal data address (no such register)");
}

TEST(F4tProtocol, CorruptRepliesAreRejectedWithAReason) {
  std::string error;
  Bytes read{0x01, 0x03, 0x04, 0x00, 0x00, 0x41, 0xC8, 0xCB, 0xF5};
  read[4] ^= 0x01;
  EXPECT_FALSE(f4t::parseReply(read, 1, f4t::kReadHolding, error));
  EXPECT_EQ(error, "reply CRC mismatch");
  const Bytes other_address{0x01, 0x03, 0x04, 0x00, 0x00, 0x41, 0xC8, 0xCB, 0xF5};
  EXPECT_FALSE(f4t::parseReply(other_address, 2, f4t::kReadHolding, error));
  EXPECT_NE(error.find("address 1"), std::string::npos);
  EXPECT_FALSE(f4t::parseReply(Bytes{0x01, 0x03}, 1, f4t::kReadHolding, error));
}

TEST(F4tProtocol, FloatsRoundTripThroughTwoRegisters) {
  for (float v : {0.0f, -40.0f, 20.5f, 101.325f, -1e-3f}) {
    const auto r = f4t::floatToRegisters(v);
    EXPECT_EQ(f4t::registersToFloat(r[0], r[1]), v);
  }
  EXPECT_EQ(f4t::floatToRegisters(25.0f)[1], 0x41C8);
}

TEST(TpgProtocol, ManualExchangesParse) {
  EXPECT_EQ(tpg::command("PR1"), "PR1\r\n");
  EXPECT_EQ(tpg::parseHandshake("\x06"), tpg::Handshake::kAcknowledged);
  EXPECT_EQ(tpg::parseHandshake("\x15"), tpg::Handshake::kRefused);
  EXPECT_EQ(tpg::parseHandshake("0,+1.0000E+03"), tpg::Handshake::kOther);
  const auto r = tpg::parseReading("0,+1.0000E+03");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, tpg::GaugeStatus::kOk);
  EXPECT_DOUBLE_EQ(r->value, 1000.0);
  EXPECT_DOUBLE_EQ(tpg::toKpa(r->value, tpg::Unit::kMbar), 100.0);
  EXPECT_DOUBLE_EQ(tpg::toKpa(760.0, tpg::Unit::kTorr), 101.32499968);
  EXPECT_DOUBLE_EQ(tpg::toKpa(2.0e4, tpg::Unit::kPa), 20.0);
  const auto under = tpg::parseReading("1,+1.0000E-04");
  ASSERT_TRUE(under);
  EXPECT_STREQ(tpg::gaugeStatusText(under->status), "underrange");
  EXPECT_FALSE(tpg::parseReading("7,+1.0E+03"));
  EXPECT_FALSE(tpg::parseReading("0,abc"));
  EXPECT_EQ(tpg::parseUnit("2"), tpg::Unit::kPa);
  EXPECT_EQ(tpg::parseErrorWord("0000"), "");
  EXPECT_EQ(tpg::parseErrorWord("0001"), "syntax error");
  EXPECT_EQ(tpg::parseErrorWord("1010"), "controller error, bad parameter");
  EXPECT_FALSE(tpg::parseErrorWord("00x0"));
}

TEST(Fluke1529Protocol, StampedReadingsParse) {
  EXPECT_EQ(fluke1529::fetchCommand(1), "FETC? 1\n");
  const auto r = fluke1529::parseStamped("1,1,-39.8712,C,14,5,35,2026,12,13");
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->fresh);
  EXPECT_EQ(r->channel, 1);
  EXPECT_DOUBLE_EQ(r->value, -39.8712);
  EXPECT_EQ(r->unit, 'C');
  EXPECT_EQ(r->year, 2026);
  EXPECT_EQ(r->second, 35);
  const auto stale = fluke1529::parseStamped("0,3,21.5,F,14,5,36,2026,12,13");
  ASSERT_TRUE(stale);
  EXPECT_FALSE(stale->fresh);
  EXPECT_NEAR(*fluke1529::toCelsius(stale->value, stale->unit), -5.8333, 1e-4);
  EXPECT_FALSE(fluke1529::parseStamped("1,5,21.5,C,14,5,36,2026,12,13"));  // channel 5
  EXPECT_FALSE(fluke1529::parseStamped("1,1,21.5,X,14,5,36,2026,12,13"));  // unit
  EXPECT_FALSE(fluke1529::parseStamped("23.4567"));
  const auto id = fluke1529::parseIdentity("HART,1529,A1B2C3,1.20");
  ASSERT_TRUE(id);
  EXPECT_EQ(id->model, "1529");
}

TEST(EspecProtocol, ManualExchangesParse) {
  EXPECT_EQ(espec::command("TEMP?"), "TEMP?\r\n");
  EXPECT_EQ(espec::command("TEMP?", 1), "1,TEMP?\r\n");
  EXPECT_EQ(espec::setTemperature(25.0), "TEMP, S25.0");
  EXPECT_EQ(espec::setTemperature(-40.04), "TEMP, S-40.0");
  const auto t = espec::parseTemp("23.5,25.0,100.0,-40.0");
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(t->process_c, 23.5);
  EXPECT_DOUBLE_EQ(t->low_limit_c, -40.0);
  EXPECT_FALSE(espec::parseTemp("23.5,25.0,100.0"));
  EXPECT_FALSE(espec::parseTemp("23.5,25.0,100.0,-40.0,1"));
  EXPECT_EQ(espec::parseMode("CONSTANT"), espec::Mode::kConstant);
  const auto ok = espec::parseAck("OK:TEMP,S25.0");
  ASSERT_TRUE(ok);
  EXPECT_TRUE(ok->ok);
  EXPECT_EQ(ok->text, "TEMP,S25.0");
  const auto na = espec::parseAck("NA:DATA OUT OF RANGE");
  ASSERT_TRUE(na);
  EXPECT_FALSE(na->ok);
  EXPECT_EQ(na->text, "DATA OUT OF RANGE");
  EXPECT_FALSE(espec::parseAck("25.0"));
}

}  // namespace
}  // namespace tvac::drivers

#include <random>

namespace tvac::drivers {
namespace {

TEST(InstrumentProtocols, SeededRandomInputNeverCrashesAnyParser) {
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> len(0, 200), byte(0, 255);
  std::string error;
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<std::uint8_t> b(static_cast<std::size_t>(len(rng)));
    for (auto& x : b) x = static_cast<std::uint8_t>(byte(rng));
    const std::string_view line(reinterpret_cast<const char*>(b.data()), b.size());
    (void)f4t::parseReply(b, 1, f4t::kReadHolding, error);
    (void)tpg::parseReading(line);
    (void)tpg::parseErrorWord(line);
    (void)fluke1529::parseStamped(line);
    (void)espec::parseTemp(line);
    (void)espec::parseAck(line);
  }
}

TEST(F4tProtocol, EverySingleBitErrorInAReplyIsDetected) {
  const Bytes read{0x01, 0x03, 0x04, 0x00, 0x00, 0x41, 0xC8, 0xCB, 0xF5};
  std::string error;
  for (std::size_t i = 0; i < read.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes flipped = read;
      flipped[i] ^= static_cast<std::uint8_t>(1u << bit);
      EXPECT_FALSE(f4t::parseReply(flipped, 1, f4t::kReadHolding, error)) << i << ":" << bit;
    }
  }
}

// The DAQ970A's replies as its Programming Guide shows them (the 34970A's guide puts the time
// before the channel: both are read).
TEST(Daq970aProtocol, ScansIdentitiesAndErrorsParse) {
  const auto id =
      daq970a::parseIdentity("Keysight Technologies,DAQ970A,MY58000123,A.03.02-01.00-02.01\r\n");
  ASSERT_TRUE(id.has_value());
  EXPECT_EQ(id->model, "DAQ970A");
  EXPECT_EQ(id->serial, "MY58000123");
  EXPECT_TRUE(daq970a::parseIdentity("Agilent Technologies,34970A,0,13-2-2").has_value());
  EXPECT_FALSE(daq970a::parseIdentity("HART,1529,A1B2C3,1.20").has_value());
  auto scan = daq970a::parseScan("+2.61950000E+01,101,+1.700E-02\n");
  ASSERT_TRUE(scan.has_value());
  ASSERT_EQ(scan->size(), 1u);
  EXPECT_DOUBLE_EQ(scan->front().value, 26.195);
  EXPECT_EQ(scan->front().channel, 101);
  EXPECT_DOUBLE_EQ(scan->front().time_s, 0.017);
  scan = daq970a::parseScan("+2.61950000E+01,+0.017,101,-1.25000000E+01,+0.034,102");
  ASSERT_TRUE(scan.has_value());
  ASSERT_EQ(scan->size(), 2u);
  EXPECT_EQ(scan->at(1).channel, 102);
  EXPECT_DOUBLE_EQ(scan->at(1).value, -12.5);
  EXPECT_FALSE(daq970a::parseScan("+2.6E+01,101").has_value());          // not three fields
  EXPECT_FALSE(daq970a::parseScan("+2.6E+01,+0.01,+0.02").has_value());  // no channel
  EXPECT_FALSE(daq970a::parseScan("+2.6E+01,401,+0.017").has_value());   // no slot 4
  EXPECT_TRUE(daq970a::overload(daq970a::parseScan("+9.90000000E+37,101,+0.0")->front().value));
  const auto e = daq970a::parseSystemError("-221,\"Settings conflict\"\r\n");
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->code, -221);
  EXPECT_EQ(e->message, "Settings conflict");
  EXPECT_EQ(daq970a::parseSystemError("+0,\"No error\"")->code, 0);
  const auto commands = daq970a::configureCommands(101, 'T');
  EXPECT_EQ(commands.front(), "CONF:TEMP TC,T,(@101)");
  EXPECT_EQ(commands.at(4), "ROUT:SCAN (@101)");
  EXPECT_TRUE(daq970a::validChannel(340));
  EXPECT_FALSE(daq970a::validChannel(100));
  EXPECT_FALSE(daq970a::validChannel(141));
}

}  // namespace
}  // namespace tvac::drivers
