// Fault injection, hang-up and reconnect, over real pseudo-terminals.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "drivers/registry.h"
#include "drivers/watlow_f4t/instrument.h"
#include "sim_fixture.h"

namespace tvac::drivers {
namespace {

using namespace std::chrono_literals;

sim::SimOptions withFault(const std::string& device, const std::string& spec) {
  sim::SimOptions o;
  o.manual_clock = true;
  o.faults[device] = sim::parseFaultSpec(spec);
  return o;
}

std::unique_ptr<WatlowF4t> quickF4t(const std::string& link, int retries = 1,
                                    Millis timeout = 100ms) {
  F4tSettings s;
  s.reply_timeout = timeout;
  s.retries = retries;
  return std::make_unique<WatlowF4t>(makeTransport(parseConnection(link)), s);
}

TEST(Faults, AHangUpIsReportedAndTheDriverReconnectsWhenTheDeviceIsBack) {
  testing::RunningSim sim(withFault("chamber", "hangup_at_s=10,hangup_for_s=5"), "hangup");
  auto chamber = makeChamber("watlow-f4t", sim.link("chamber"));
  ASSERT_TRUE(chamber->configure().ok());
  ASSERT_TRUE(chamber->activate().ok());
  ASSERT_TRUE(chamber->read().ok());
  sim.setTime(11.0);  // the simulator hangs up within its next 10 ms round
  Result<ChamberReading> r = chamber->read();
  for (int i = 0; i < 5000 && r.ok(); ++i) r = chamber->read();  // bounded, for a loaded CI
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kHangUp) << r.error().message;
  EXPECT_EQ(chamber->state(), LifecycleState::kError);
  EXPECT_EQ(chamber->counters().hangups, 1u);
  EXPECT_FALSE(chamber->reconnect().ok());  // still away: the link is gone
  sim.setTime(16.0);                        // back, on a new pseudo-terminal
  Result<Identity> id = chamber->reconnect();
  for (int i = 0; i < 5000 && !id.ok(); ++i) {
    std::this_thread::sleep_for(1ms);  // the simulator's next round re-creates the link
    id = chamber->reconnect();
  }
  ASSERT_TRUE(id.ok()) << id.error().message;
  EXPECT_EQ(chamber->state(), LifecycleState::kActive);  // it was active, so it is again
  EXPECT_TRUE(chamber->read().ok());
  EXPECT_EQ(chamber->counters().reconnects, 1u);
}

TEST(Faults, ExceptionRepliesSayWhatTheDeviceRefused) {
  testing::RunningSim sim(withFault("chamber", "error=1"), "exception");
  auto chamber = quickF4t(sim.link("chamber"));
  const auto r = chamber->configure();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kDevice);
  EXPECT_NE(r.error().message.find("slave device failure"), std::string::npos) << r.error().message;
}

TEST(Faults, DroppedRepliesTimeOutAfterTheRetries) {
  testing::RunningSim sim(withFault("chamber", "drop=1"), "drop");
  auto chamber = quickF4t(sim.link("chamber"), 2);
  const auto r = chamber->configure();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kTimeout);
  EXPECT_EQ(chamber->counters().timeouts, 3u);  // one try and two retries
  EXPECT_EQ(chamber->counters().requests, 3u);
}

TEST(Faults, CorruptedRepliesAreCaughtByTheCrc) {
  testing::RunningSim sim(withFault("chamber", "corrupt=1"), "corrupt");
  auto chamber = quickF4t(sim.link("chamber"));
  const auto r = chamber->configure();
  ASSERT_FALSE(r.ok());
  // A flipped bit either breaks the CRC or, in a length byte, the framing.
  EXPECT_TRUE(r.error().code == ErrorCode::kBadFrame || r.error().code == ErrorCode::kTimeout)
      << r.error().message;
  EXPECT_GE(chamber->counters().bad_replies + chamber->counters().timeouts, 2u);
}

TEST(Faults, DelayedRepliesStillArriveWithinTheTimeout) {
  testing::RunningSim sim(withFault("chamber", "delay_ms=30"), "delay");
  auto chamber = quickF4t(sim.link("chamber"), 0, 2000ms);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(chamber->configure().ok());
  // configure() makes two requests, each held back 30 ms by the simulator
  EXPECT_GE(std::chrono::steady_clock::now() - start, 60ms);
}

TEST(Faults, AStuckSensorKeepsReportingOneValue) {
  testing::RunningSim sim(withFault("chamber", "stuck_at_s=5"), "stuck");
  auto chamber = makeChamber("watlow-f4t", sim.link("chamber"));
  ASSERT_TRUE(chamber->configure().ok());
  ASSERT_TRUE(chamber->setTemperature(-40.0).ok());
  sim.setTime(5.5);
  const auto before = chamber->read();
  sim.setTime(60.0);
  const auto after = chamber->read();
  ASSERT_TRUE(before.ok() && after.ok());
  EXPECT_EQ(before->air_c, after->air_c);  // frozen while the air moves on
}

TEST(Faults, BadFaultSpecsAreRejectedWithTheKey) {
  EXPECT_THROW(sim::parseFaultSpec("drop=2"), std::invalid_argument);
  try {
    sim::parseFaultSpec("dorp=0.1");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown fault 'dorp'"), std::string::npos);
  }
  EXPECT_THROW(sim::parseFaultSpec("drop"), std::invalid_argument);
}

}  // namespace
}  // namespace tvac::drivers
