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
