// Drivers against a scripted device on a real pty: the test decides every reply byte, to pin
// down behaviour a simulator cannot produce on demand.

#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <map>
#include <thread>
#include <vector>

#include "drivers/registry.h"
#include "pty_pair.h"

namespace tvac::drivers {
namespace {

/// Answers each complete request (a line, or a single control byte) from a table; a request
/// with several replies gets them in turn, the last one from then on.
class ScriptedDevice {
 public:
  ScriptedDevice(testing::PtyPair& pty, const std::map<std::string, std::string>& script)
      : ScriptedDevice(pty, inTurn(script)) {}
  ScriptedDevice(testing::PtyPair& pty, std::map<std::string, std::vector<std::string>> script)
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
      if (auto it = script_.find(buf); it != script_.end()) {
        auto& turn = turns_[buf];
        pty_.send(it->second.at(std::min(turn, it->second.size() - 1)));
        ++turn;
      }
      buf.clear();
    }
  }
  static std::map<std::string, std::vector<std::string>> inTurn(
      const std::map<std::string, std::string>& script) {
    std::map<std::string, std::vector<std::string>> out;
    for (const auto& [request, reply] : script) out[request] = {reply};
    return out;
  }
  testing::PtyPair& pty_;
  std::map<std::string, std::vector<std::string>> script_;
  std::map<std::string, std::size_t> turns_;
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
  DriverOptions o;
  o.reply_timeout = std::chrono::milliseconds(100);
  auto gauge = makePressureGauge("pfeiffer-tpg", "pty:" + pty.path(), o);
  const auto id = gauge->configure();
  // The ENQ after UNI gets "PKR,noSEn" from this script, which is no unit: configure must then
  // fail on UNI (asked twice), having got past TID.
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

// ---- replies matched to their requests (PROTOCOLS.md, "How the instruments misbehave") ----

std::string ptyConnection(const testing::PtyPair& pty) { return "pty:" + pty.path(); }

TEST(ScriptedDevice, AStaleEspecEchoDoesNotConfirmAnotherSetPoint) {
  // Regression: a stale OK: echo was taken as the confirmation of whatever was set last, so it
  // could confirm a safe set point the chamber had refused.
  testing::PtyPair pty;
  ScriptedDevice device(pty, {{"MODE?\r\n", "CONSTANT\r\n"},
                              {"TEMP?\r\n", "20.0,20.0,180.0,-70.0\r\n"},
                              {"TEMP, S20.0\r\n", "OK:TEMP,S17.0\r\n"},
                              {"TEMP, S17.0\r\n", "OK:TEMP,S17.0\r\n"}});
  DriverOptions o;
  o.reply_timeout = std::chrono::milliseconds(150);
  auto chamber = makeChamber("espec", ptyConnection(pty), o);
  ASSERT_TRUE(chamber->configure().ok());
  const auto r = chamber->setTemperature(20.0);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kBadFrame);
  EXPECT_NE(r.error().message.find("TEMP, S20.0 answered 'OK:TEMP,S17.0', not its reply"),
            std::string::npos)
      << r.error().message;
  EXPECT_EQ(chamber->counters().foreign_lines, 1u);
  EXPECT_TRUE(chamber->setTemperature(17.0).ok());  // its own echo confirms it
}

TEST(ScriptedDevice, AnEspecRefusalOfAQueryIsADeviceErrorWithItsReason) {
  testing::PtyPair pty;
  ScriptedDevice device(pty, {{"MODE?\r\n", "CONSTANT\r\n"},
                              {"TEMP?\r\n", "20.0,20.0,180.0,-70.0\r\n"},
                              {"MODE, CONSTANT\r\n", "OK:MODE,CONSTANT\r\n"},
                              {"MON?\r\n", "NA:DATA NOT READY\r\n"}});
  auto chamber = makeChamber("espec", ptyConnection(pty));
  ASSERT_TRUE(chamber->configure().ok());
  ASSERT_TRUE(chamber->activate().ok());
  const auto r = chamber->read();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kDevice);
  EXPECT_NE(r.error().message.find("the chamber refused 'MON?': DATA NOT READY"), std::string::npos)
      << r.error().message;
  EXPECT_EQ(chamber->counters().device_errors, 1u);
  EXPECT_EQ(chamber->counters().bad_replies, 0u);
}

TEST(ScriptedDevice, A1529ReadingOlderThanTheLastOneTakenIsNotTakenForTheReply) {
  testing::PtyPair pty;
  ScriptedDevice device(
      pty, std::map<std::string, std::vector<std::string>>{
               {"*IDN?\n", {"HART,1529,A1,1.20\r\n"}},
               {"FETC? 1\n",
                {"1,1,10.0000,C,14,0,5,2026,12,13\r\n",
                 // a late reply from before the last one, then this request's own
                 "1,1,9.0000,C,14,0,4,2026,12,13\r\n1,1,11.0000,C,14,0,6,2026,12,13\r\n"}}});
  auto ref = makeThermometer("fluke-1529", ptyConnection(pty));
  ASSERT_TRUE(ref->configure().ok());
  auto first = ref->read(1);
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_EQ(first->temperature_c, 10.0);
  auto second = ref->read(1);
  ASSERT_TRUE(second.ok()) << second.error().message;
  EXPECT_EQ(second->temperature_c, 11.0);
  // The older reading is skipped; the line is then suspect, and the reading is taken only once
  // two more requests (which the script answers alike, the old line first) agree with it.
  EXPECT_EQ(ref->counters().foreign_lines, 3u);
  EXPECT_EQ(ref->counters().confirmed, 1u);
  EXPECT_FALSE(ref->suspect());
}

TEST(ScriptedDevice, A1529ThatLostItsStampsGetsThemBackAndIsAskedAgain) {
  // Regression: a 1529 power-cycled on a live line comes up with FORM:STAM OFF, and every later
  // reply was "unreadable reading '10.5573'".
  testing::PtyPair pty;
  ScriptedDevice device(pty,
                        std::map<std::string, std::vector<std::string>>{
                            {"*IDN?\n", {"HART,1529,A1,1.20\r\n"}},
                            {"FETC? 1\n", {"10.5573\r\n", "1,1,10.5581,C,14,0,7,2026,12,13\r\n"}}});
  auto ref = makeThermometer("fluke-1529", ptyConnection(pty));
  ASSERT_TRUE(ref->configure().ok());
  const auto r = ref->read(1);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->temperature_c, 10.5581);
  EXPECT_TRUE(r->fresh);
  EXPECT_EQ(ref->counters().reasserted, 1u);
}

TEST(ScriptedDevice, ATpgThatAnswersEnqWithANakIsADeviceErrorAndTheNextRequestIsClean) {
  testing::PtyPair pty;
  ScriptedDevice device(pty,
                        std::map<std::string, std::vector<std::string>>{
                            {"TID\r\n", {"\x06\r\n"}},
                            {"UNI\r\n", {"\x06\r\n"}},
                            {"PR1\r\n", {"\x06\r\n"}},
                            // TID, UNI (mbar), then a PR1 the controller forgot (it
                            // restarted between the mnemonic and ENQ), then a reading
                            {"\x05", {"PKR,noSEn\r\n", "0\r\n", "\x15\r\n", "0,+5.0000E+02\r\n"}}});
  auto gauge = makePressureGauge("pfeiffer-tpg", ptyConnection(pty));
  ASSERT_TRUE(gauge->configure().ok());
  const auto lost = gauge->read();
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.error().code, ErrorCode::kDevice);
  EXPECT_NE(lost.error().message.find("with a handshake, not data"), std::string::npos)
      << lost.error().message;
  const auto r = gauge->read();
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_DOUBLE_EQ(r->pressure_kpa, 50.0);
}

}  // namespace
}  // namespace tvac::drivers
