// Drivers against a scripted device on a real pty: the test decides every reply byte, to pin
// down behaviour a simulator cannot produce on demand.

#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <map>
#include <thread>

#include "drivers/registry.h"
#include "pty_pair.h"

namespace tvac::drivers {
namespace {

/// Answers each complete request (a line, or a single control byte) from a table.
class ScriptedDevice {
 public:
  ScriptedDevice(testing::PtyPair& pty, std::map<std::string, std::string> script)
      : pty_(pty), script_(std::move(script)), thread_([this] { run(); }) {}
  ~ScriptedDevice() {
    stop_ = true;
    thread_.join();
  }

 private:
  void run() {
    std::string buf;
    while (!stop_) {
      pollfd p{pty_.master(), POLLIN, 0};
      if (::poll(&p, 1, 5) <= 0) continue;
      char c;
      if (::read(pty_.master(), &c, 1) != 1) continue;
      buf.push_back(c);
      const bool control = buf.size() == 1 && (c == 0x05 || c == 0x03);
      if (!control && c != '\n') continue;
      if (auto it = script_.find(buf); it != script_.end()) pty_.send(it->second);
      buf.clear();
    }
  }
  testing::PtyPair& pty_;
  std::map<std::string, std::string> script_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(ScriptedDevice, TpgSkipsTheTailOfThePowerUpStreamBeforeItsFirstAck) {
  // Regression: a reading in flight when ETX arrived came in ahead of the ACK to TID, and
  // configure() failed with "expected ACK or NAK to 'TID'".
  testing::PtyPair pty;
  ScriptedDevice device(pty, {{"TID\r\n", "0,+9.9923E+02\r\n\x06\r\n"},
                              {"\x05", "PKR,noSEn\r\n"},
                              {"UNI\r\n", "\x06\r\n"}});
  auto gauge = makePressureGauge("pfeiffer-tpg", "pty:" + pty.path());
  const auto id = gauge->configure();
  // The ENQ after UNI gets "PKR,noSEn" from this script, which is no unit: configure must then
  // fail on UNI, having got past TID.
  ASSERT_FALSE(id.ok());
  EXPECT_NE(id.error().message.find("UNI answered"), std::string::npos) << id.error().message;
}

TEST(ScriptedDevice, TpgNakCarriesTheControllersErrorWord) {
  testing::PtyPair pty;
  ScriptedDevice device(pty,
                        {{"TID\r\n", "\x15\r\n"}, {"ERR\r\n", "\x06\r\n"}, {"\x05", "0001\r\n"}});
  auto gauge = makePressureGauge("pfeiffer-tpg", "pty:" + pty.path());
  const auto id = gauge->configure();
  ASSERT_FALSE(id.ok());
  EXPECT_EQ(id.error().code, ErrorCode::kDevice);
  EXPECT_NE(id.error().message.find("NAK (syntax error)"), std::string::npos) << id.error().message;
}

TEST(ScriptedDevice, Fluke1529RejectsAnIdentityThatIsNotOne) {
  testing::PtyPair pty;
  ScriptedDevice device(pty, {{"*IDN?\n", "hello\r\n"}});
  auto ref = makeThermometer("fluke-1529", "pty:" + pty.path());
  const auto id = ref->configure();
  ASSERT_FALSE(id.ok());
  EXPECT_NE(id.error().message.find("not a Hart/Fluke identity"), std::string::npos);
  EXPECT_EQ(ref->state(), LifecycleState::kError);
}

TEST(ScriptedDevice, UnknownDriverNamesListTheKnownOnes) {
  try {
    makeChamber("watlow-f4", "pty:/tmp/x");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("watlow-f4t, espec"), std::string::npos) << e.what();
  }
  EXPECT_THROW(makeChamber("watlow-f4t", "usb:/dev/x"), std::invalid_argument);
}

}  // namespace
}  // namespace tvac::drivers
