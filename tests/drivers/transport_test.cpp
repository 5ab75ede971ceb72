#include <gtest/gtest.h>

#include "drivers/transport/connection.h"
#include "pty_pair.h"

namespace tvac::drivers {
namespace {

using namespace std::chrono_literals;

std::string readAll(Transport& t, std::size_t n, Millis timeout = 500ms) {
  std::string out;
  std::uint8_t buf[64];
  while (out.size() < n) {
    auto r = t.read(buf, timeout);
    if (!r) break;
    out.append(reinterpret_cast<char*>(buf), *r);
  }
  return out;
}

TEST(Connection, ParsesSerialStringsWithParameters) {
  const auto c = parseConnection("serial:/dev/ttyUSB0?baud=19200&format=7E2");
  EXPECT_EQ(c.kind, TransportKind::kSerial);
  EXPECT_EQ(c.path, "/dev/ttyUSB0");
  EXPECT_EQ(c.settings.baud, 19200);
  EXPECT_EQ(c.settings.data_bits, 7);
  EXPECT_EQ(c.settings.parity, 'E');
  EXPECT_EQ(c.settings.stop_bits, 2);
  SerialSettings defaults;
  defaults.baud = 19200;
  EXPECT_EQ(parseConnection("serial:/dev/ttyS0", defaults).settings.baud, 19200);
  EXPECT_EQ(parseConnection("pty:/tmp/x").kind, TransportKind::kPty);
}

TEST(Connection, BarePathIsAPtyWhenItIsOne) {
  testing::PtyPair pty;
  EXPECT_TRUE(isPseudoTerminal(pty.path()));
  EXPECT_EQ(parseConnection(pty.path()).kind, TransportKind::kPty);
  EXPECT_FALSE(isPseudoTerminal("/dev/null"));
  EXPECT_EQ(parseConnection("/dev/ttyUSB7").kind, TransportKind::kSerial);
  EXPECT_EQ(parseConnection("/tmp/tvac-sim/chamber").kind, TransportKind::kPty);
}

TEST(Connection, BadStringsFailWithTheWholeStringInTheMessage) {
  for (const std::string bad :
       {"usb:/dev/ttyUSB0", "serial:/dev/ttyUSB0?baud=9601", "serial:/dev/ttyUSB0?baud=fast",
        "serial:/dev/ttyUSB0?format=9X1", "serial:/dev/ttyUSB0?parity=even",
        "serial:/dev/ttyUSB0?baud", "serial:"}) {
    try {
      parseConnection(bad);
      FAIL() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + bad + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(PtyTransport, CarriesBytesBothWays) {
  testing::PtyPair pty;
  auto t = makeTransport(parseConnection("pty:" + pty.path()));
  ASSERT_TRUE(t->open().ok());
  ASSERT_TRUE(writeText(*t, "PR1\r\n", 200ms).ok());
  EXPECT_EQ(pty.receive(5), "PR1\r\n");
  pty.send("0,+1.0000E+03\r\n");
  EXPECT_EQ(readAll(*t, 15), "0,+1.0000E+03\r\n");
  EXPECT_TRUE(t->drain().ok());
}

TEST(PtyTransport, ReadTimesOutWhenNothingArrives) {
  testing::PtyPair pty;
  auto t = makeTransport(parseConnection("pty:" + pty.path()));
  ASSERT_TRUE(t->open().ok());
  std::uint8_t buf[8];
  const auto r = t->read(buf, 20ms);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kTimeout);
}

TEST(PtyTransport, FlushDiscardsStaleInput) {
  testing::PtyPair pty;
  auto t = makeTransport(parseConnection("pty:" + pty.path()));
  ASSERT_TRUE(t->open().ok());
  pty.send("stale power-up stream\r\n");
  ASSERT_TRUE(pty.waitUntilDelivered());
  ASSERT_TRUE(t->flush().ok());
  pty.send("fresh");
  EXPECT_EQ(readAll(*t, 5), "fresh");
}

TEST(PtyTransport, ReportsAHangUpWhenTheDeviceGoesAway) {
  testing::PtyPair pty;
  auto t = makeTransport(parseConnection("pty:" + pty.path()));
  ASSERT_TRUE(t->open().ok());
  pty.closeMaster();
  std::uint8_t buf[8];
  const auto r = t->read(buf, 500ms);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kHangUp) << r.error().message;
}

TEST(PtyTransport, OpeningAMissingDeviceSaysWhatToCheck) {
  auto t = makeTransport(parseConnection("pty:/tmp/no-such-tvac-device"));
  const auto r = t->open();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_NE(r.error().message.find("/tmp/no-such-tvac-device"), std::string::npos);
  EXPECT_NE(r.error().message.find("simulator running"), std::string::npos);
}

}  // namespace
}  // namespace tvac::drivers
