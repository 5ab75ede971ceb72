// Independent peers: mbpoll (a libmodbus client, Debian package) against the simulated F4T.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "common/run_command.h"
#include "drivers/registry.h"
#include "sim_fixture.h"

namespace tvac::drivers {
namespace {

// mbpoll's defaults are 19200 baud, even parity and 1-based references (PROTOCOLS.md).
tvac::testing::CommandResult mbpoll(const std::string& args) {
  return tvac::testing::runCommand(std::string(TVAC_MBPOLL_EXE) +
                                   " -m rtu -b 9600 -P none -0 -a 1 " + args);
}

sim::SimOptions manual() {
  sim::SimOptions o;
  o.manual_clock = true;
  return o;
}

TEST(Peers, MbpollReadsTheSimulatedF4tProcessValue) {
  testing::RunningSim sim(manual(), "mbpoll-read");
  const auto out = mbpoll("-r 2820 -c 1 -t 4:float -1 " + sim.link("chamber"));
  EXPECT_EQ(out.code, 0) << out.output;
  EXPECT_NE(out.output.find("[2820]: \t20"), std::string::npos) << out.output;  // the air at start
}

// The F4T on the LAN: the simulator serves it on a loopback port in Modbus TCP; mbpoll (libmodbus's
// TCP client) writes a set point there, our driver reads it back over tcp://, and the air, and a
// refusal, as over RTU.
TEST(Peers, MbpollAndTheDriverTalkModbusTcpToTheSimulatedF4t) {
  auto o = manual();
  o.tcp_ports["chamber"] = 0;
  testing::RunningSim sim(o, "mbpoll-tcp");
  const auto link = sim.link("chamber");
  ASSERT_TRUE(link.starts_with("tcp://127.0.0.1:")) << link;
  const auto port = link.substr(link.rfind(':') + 1);
  auto tcp = [&](const std::string& args) {
    return tvac::testing::runCommand(std::string(TVAC_MBPOLL_EXE) + " -m tcp -p " + port +
                                     " -0 -a 1 " + args);
  };
  auto out = tcp("-r 2820 -c 1 -t 4:float -1 127.0.0.1");
  EXPECT_EQ(out.code, 0) << out.output;
  EXPECT_NE(out.output.find("[2820]: \t20"), std::string::npos) << out.output;
  out = tcp("-r 2782 -t 4:float 127.0.0.1 -- -35.5");
  ASSERT_EQ(out.code, 0) << out.output;
  auto chamber = makeChamber("watlow-f4t", link);
  const auto id = chamber->configure();
  ASSERT_TRUE(id.ok()) << id.error().message;
  ASSERT_TRUE(chamber->activate().ok());
  auto r = chamber->read();
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_DOUBLE_EQ(r->air_setpoint_c, -35.5);
  EXPECT_NEAR(r->air_c, 20.0, 1.0);
  ASSERT_TRUE(chamber->setPressure(20.0).ok());
  r = chamber->read();
  ASSERT_TRUE(r.ok());
  EXPECT_FLOAT_EQ(static_cast<float>(r->pressure_setpoint_kpa), 20.0f);
  const auto refused = chamber->setTemperature(500.0);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("illegal data value"), std::string::npos);
  EXPECT_EQ(chamber->counters().bad_replies, 0u);
  // A reconnect (the chamber's link cut and made again) finds the controller where it was.
  ASSERT_TRUE(chamber->reconnect().ok());
  r = chamber->read();
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FLOAT_EQ(static_cast<float>(r->pressure_setpoint_kpa), 20.0f);
}

TEST(Peers, MbpollWritesASetPointTheDriverReadsBack) {
  testing::RunningSim sim(manual(), "mbpoll-write");
  const auto out = mbpoll("-r 2782 -t 4:float " + sim.link("chamber") + " -- -35.5");
  ASSERT_EQ(out.code, 0) << out.output;
  EXPECT_NE(out.output.find("Written 1 references"), std::string::npos) << out.output;
  auto chamber = makeChamber("watlow-f4t", sim.link("chamber"));
  ASSERT_TRUE(chamber->configure().ok());
  const auto r = chamber->read();
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r->air_setpoint_c, -35.5);
}

TEST(Peers, MbpollSeesAnExceptionForAnUnknownRegister) {
  testing::RunningSim sim(manual(), "mbpoll-exception");
  const auto out = mbpoll("-r 9999 -c 1 -t 4 -1 " + sim.link("chamber"));
  EXPECT_NE(out.code, 0);
  EXPECT_NE(out.output.find("Illegal data address"), std::string::npos) << out.output;
}

}  // namespace
}  // namespace tvac::drivers
