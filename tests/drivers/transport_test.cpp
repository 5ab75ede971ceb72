#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "common/loopback.h"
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

TEST(Connection, TcpStringsNameAHostAndAPort) {
  auto c = parseConnection("tcp://192.168.1.20:502");
  EXPECT_EQ(c.kind, TransportKind::kTcp);
  EXPECT_EQ(c.host, "192.168.1.20");
  EXPECT_EQ(c.port, 502);
  EXPECT_EQ(c.connect_timeout, 3000ms);
  c = parseConnection("tcp://[fe80::1]:5025?connect_timeout_ms=500");
  EXPECT_EQ(c.host, "fe80::1");
  EXPECT_EQ(c.port, 5025);
  EXPECT_EQ(c.connect_timeout, 500ms);
  EXPECT_EQ(parseConnection("tcp://chamber-2.lab:502").host, "chamber-2.lab");
  for (const std::string bad :
       {"tcp://192.168.1.20", "tcp://:502", "tcp://host:0", "tcp://host:70000", "tcp://host:x",
        "tcp://host:502?baud=9600", "tcp://[fe80::1:502", "tcp://host:502?connect_timeout_ms=1"}) {
    try {
      parseConnection(bad);
      FAIL() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + bad + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(TcpTransport, CarriesBytesBothWaysAndAClosedPeerIsAHangUp) {
  const auto [listener, port] = testing::listenLoopback();
  auto t = makeTransport(parseConnection("tcp://127.0.0.1:" + std::to_string(port)));
  ASSERT_TRUE(t->open().ok());
  const int peer = ::accept(listener, nullptr, nullptr);
  ASSERT_GE(peer, 0);
  ASSERT_TRUE(writeText(*t, "*IDN?\n", 100ms).ok());
  char got[6] = {};
  ASSERT_EQ(::read(peer, got, 6), 6);
  EXPECT_EQ(std::string(got, 6), "*IDN?\n");
  ASSERT_EQ(::write(peer, "HART,1529\n", 10), 10);
  EXPECT_EQ(readAll(*t, 10), "HART,1529\n");
  EXPECT_EQ(t->read(std::span<std::uint8_t>(), 0ms).error().code, ErrorCode::kTimeout);
  ASSERT_EQ(::write(peer, "stale", 5), 5);
  ::usleep(20000);
  ASSERT_TRUE(t->flush().ok());
  std::uint8_t b[8];
  EXPECT_EQ(t->read(b, 10ms).error().code, ErrorCode::kTimeout);
  ::close(peer);
  EXPECT_EQ(t->read(b, 500ms).error().code, ErrorCode::kHangUp);
  t->close();
  ::close(listener);
}

TEST(TcpTransport, ANetworkInstrumentThatIsNotListeningSaysWhatToCheck) {
  const auto [listener, port] = testing::listenLoopback();
  ::close(listener);  // nobody on that port now
  auto t = makeTransport(parseConnection("tcp://127.0.0.1:" + std::to_string(port)));
  const auto r = t->open();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_NE(r.error().message.find("Connection refused"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("listening on port " + std::to_string(port)), std::string::npos);
  const auto unknown = makeTransport(parseConnection("tcp://no-such-host.invalid:502"))->open();
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("cannot resolve 'no-such-host.invalid'"),
            std::string::npos)
      << unknown.error().message;
}

}  // namespace
}  // namespace tvac::drivers
