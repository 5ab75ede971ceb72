// Every driver through every line upset tvac-sim makes (PROTOCOLS.md, "How the instruments
// misbehave on a live line"), on real pseudo-terminals and the simulators' manual clock: a reply
// later than the driver's timeout (then the late reply arrives), a line nobody asked for (of the
// right shape, with a wrong value), a restart with the line still connected, a device that keeps
// its line open and says nothing, one that answers garbage, and a reply late by one request
// (arriving in the next one's place). The driver recovers within two requests, and no reply is ever
// taken for another request's: every value a driver returns is checked against what that request
// must answer (a set point the test wrote, a pressure the test commanded, a time stamp of the
// simulated instant).

#include <gtest/gtest.h>

#include <chrono>
#include <functional>

#include "drivers/registry.h"
#include "drivers/watlow_f4t/instrument.h"
#include "sim_fixture.h"

namespace tvac::drivers {
namespace {

using namespace std::chrono_literals;

constexpr Millis kTimeout{300};    // ample for a reply on a busy machine
constexpr double kLateMs = 510.0;  // past the timeout, within the next request's wait
constexpr int kSteps = 10;
constexpr int kUpsetStep = 5;
constexpr double kStep_s = 100.0;  // simulated seconds between requests: time to settle

double stepTime(int k) { return kStep_s * (k + 1); }

struct Upset {
  std::string name;
  std::string spec;     // with UPSET for the simulated time it strikes
  double window_s = 0;  // simulated seconds after it strikes during which requests may all fail
};

std::string at(const Upset& u) {
  std::string s = u.spec;
  const auto pos = s.find("UPSET");
  return s.replace(pos, 5, std::to_string(stepTime(kUpsetStep)));
}

const std::vector<Upset>& upsets() {
  static const std::vector<Upset> kUpsets = {
      {"late", "late_at_s=UPSET,late_ms=" + std::to_string(kLateMs), 0},
      {"unsolicited", "unsolicited_at_s=UPSET", 0},
      {"power_cycle", "power_cycle_at_s=UPSET", 50},  // the Espec warms up for 5 s
      {"mute", "mute_at_s=UPSET,mute_for_s=150", 150},
      {"garbage", "garbage_at_s=UPSET,garbage_for_s=150", 150},
      // A reply late by one request: held back, then sent just before the next request's own,
      // in its place and of its shape.
      {"shift", "shift_at_s=UPSET", 0},
  };
  return kUpsets;
}

/// One device under test: the requests of step k, each checking its own answer.
struct Probe {
  std::string device;
  /// Called before simulated time moves to step k (stimuli through clean instruments).
  std::function<void(int k)> prepare = [](int) {};
  /// The requests of step k: each returns its Result (a wrong value is a test failure).
  std::vector<std::function<Result<void>(int k)>> requests;
  std::function<const LinkCounters&()> counters;
};

// An upset that puts a reply of the right shape in another's place makes the link suspect: the
// reading after it is taken only once a second request agrees (docs/protocols.md, "Confirmed
// reads").
void expectConfirmed(const Upset& u, const LinkCounters& c, const std::string& device) {
  if (u.name == "shift" || u.name == "unsolicited" || u.name == "late") {
    EXPECT_GE(c.confirmed, 1u) << device << " " << u.name;
  }
}

// Distinct values per step: a reply taken for the wrong request shows.
double airSetpoint(int k) { return -30.0 + 7.0 * k; }  // one decimal, never 17.0 (a stale echo)
double pressureSetpoint(int k) { return k % 2 == 0 ? 95.0 - 8.0 * k : 25.0 + 6.0 * k; }

// Runs the steps and checks recovery: outside the upset's window, a step needs at most two
// failed requests before each request succeeds.
void runSteps(testing::RunningSim& sim, Probe& p, const Upset& u) {
  const double strike = stepTime(kUpsetStep);
  int failures_outside = 0, worst_run = 0;
  for (int k = 0; k < kSteps; ++k) {
    p.prepare(k);
    sim.advanceTo(stepTime(k));
    const bool in_window = stepTime(k) >= strike && stepTime(k) < strike + u.window_s;
    for (auto& request : p.requests) {
      int failed = 0;
      for (; failed < 3; ++failed) {
        if (request(k)) break;
        if (in_window) break;  // the device is away: no point in asking again now
      }
      if (in_window) continue;
      worst_run = std::max(worst_run, failed);
      failures_outside += failed;
      EXPECT_LE(failed, 2) << p.device << " " << u.name << ": step " << k
                           << " needed more than two retries";
    }
  }
  EXPECT_LE(worst_run, 2) << p.device << " " << u.name;
  // A one-shot upset costs at most the two requests it struck.
  if (u.window_s == 0) {
    EXPECT_LE(failures_outside, 2) << p.device << " " << u.name;
  }
}

sim::SimOptions withUpset(const std::string& device, const Upset& u) {
  sim::SimOptions o;
  o.manual_clock = true;
  o.world.twin.mismatch = 0.0;
  o.faults[device] = sim::parseFaultSpec(at(u));
  return o;
}

class LineUpsets : public ::testing::TestWithParam<std::size_t> {
 protected:
  const Upset& upset() const { return upsets()[GetParam()]; }
};

TEST_P(LineUpsets, F4tChamberReadsBackWhatWasWrittenThroughEachUpset) {
  auto o = withUpset("chamber", upset());
  testing::RunningSim sim(o, "upset-f4t-" + upset().name);
  F4tSettings s;
  s.reply_timeout = kTimeout;
  WatlowF4t chamber(makeTransport(parseConnection(sim.link("chamber"))), s);
  ASSERT_TRUE(chamber.configure().ok());
  ASSERT_TRUE(chamber.activate().ok());
  Probe p;
  p.device = "F4T";
  p.requests = {
      [&](int k) { return chamber.setTemperature(airSetpoint(k)); },
      [&](int k) { return chamber.setPressure(pressureSetpoint(k)); },
      [&](int k) -> Result<void> {
        auto r = chamber.read();
        if (!r) return r.error();
        // Each of the four registers of a read is its own request: a late reply taken for the
        // next one would put one loop's value into another field.
        EXPECT_FLOAT_EQ(static_cast<float>(r->air_setpoint_c), static_cast<float>(airSetpoint(k)))
            << upset().name << " step " << k;
        EXPECT_FLOAT_EQ(static_cast<float>(r->pressure_setpoint_kpa),
                        static_cast<float>(pressureSetpoint(k)))
            << upset().name << " step " << k;
        return {};
      }};
  runSteps(sim, p, upset());
  expectConfirmed(upset(), chamber.counters(), "F4T");
  if (upset().name == "late") {
    EXPECT_EQ(chamber.counters().late_replies, 1u);
  }
  if (upset().name == "unsolicited") {
    // Another slave's frame: skipped whole where its length is ours, else refused by its CRC
    // and the request asked again.
    EXPECT_EQ(chamber.counters().foreign_lines + chamber.counters().bad_replies, 1u);
  }
}

TEST_P(LineUpsets, EspecChamberConfirmsOnlyItsOwnSetPointThroughEachUpset) {
  auto o = withUpset("chamber", upset());
  o.drivers["chamber"] = "espec";
  testing::RunningSim sim(o, "upset-espec-" + upset().name);
  DriverOptions d;
  d.reply_timeout = kTimeout;
  auto chamber = makeChamber("espec", sim.link("chamber"), d);
  ASSERT_TRUE(chamber->configure().ok());
  ASSERT_TRUE(chamber->activate().ok());
  Probe p;
  p.device = "Espec";
  p.requests = {[&](int k) { return chamber->setTemperature(airSetpoint(k)); },
                [&](int k) -> Result<void> {
                  auto r = chamber->read();
                  if (!r) return r.error();
                  EXPECT_NEAR(r->air_setpoint_c, airSetpoint(k), 1e-9)
                      << upset().name << " step " << k;
                  return {};
                }};
  runSteps(sim, p, upset());
  expectConfirmed(upset(), chamber->counters(), "Espec");
  if (upset().name == "power_cycle") {
    // It came back in STANDBY; the driver put it back in CONSTANT, once.
    EXPECT_EQ(chamber->counters().reasserted, 1u);
  }
  if (upset().name == "unsolicited") {
    EXPECT_GE(chamber->counters().foreign_lines, 1u);
  }
}

TEST_P(LineUpsets, TpgGaugeReadsThePressureOfItsOwnInstantThroughEachUpset) {
  auto o = withUpset("gauge", upset());
  testing::RunningSim sim(o, "upset-tpg-" + upset().name);
  auto chamber = makeChamber("watlow-f4t", sim.link("chamber"));  // a clean line: the stimulus
  ASSERT_TRUE(chamber->configure().ok());
  DriverOptions d;
  d.reply_timeout = kTimeout;
  auto gauge = makePressureGauge("pfeiffer-tpg", sim.link("gauge"), d);
  ASSERT_TRUE(gauge->configure().ok());
  Probe p;
  p.device = "TPG";
  // The chamber pumps to step k's pressure in the 100 s before it (at most 100 kPa/min, lag
  // 5 s: settled to far below the gauge's 0.2 % noise).
  p.prepare = [&](int k) { ASSERT_TRUE(chamber->setPressure(pressureSetpoint(k)).ok()); };
  p.requests = {[&](int k) -> Result<void> {
    auto r = gauge->read();
    if (!r) return r.error();
    EXPECT_NEAR(r->pressure_kpa, pressureSetpoint(k), 0.01 * pressureSetpoint(k))
        << upset().name << " step " << k;
    return {};
  }};
  runSteps(sim, p, upset());
  expectConfirmed(upset(), gauge->counters(), "TPG");
  if (upset().name == "power_cycle") {
    EXPECT_EQ(gauge->counters().reasserted, 1u);
  }
}

TEST_P(LineUpsets, Fluke1529ReadsTheStampOfItsOwnInstantThroughEachUpset) {
  auto o = withUpset("reference", upset());
  testing::RunningSim sim(o, "upset-1529-" + upset().name);
  DriverOptions d;
  d.reply_timeout = kTimeout;
  auto ref = makeThermometer("fluke-1529", sim.link("reference"), d);
  ASSERT_TRUE(ref->configure().ok());
  // The simulated readout's clock reads 2026-12-13 14:00:00 at simulated time 0.
  using namespace std::chrono;
  const double base = static_cast<double>(
      duration_cast<seconds>(sys_days{year{2026} / December / 13}.time_since_epoch() + hours(14))
          .count());
  Probe p;
  p.device = "1529";
  p.requests = {[&](int k) -> Result<void> {
    auto r = ref->read(1);
    if (!r) return r.error();
    EXPECT_EQ(r->device_time_s, base + stepTime(k)) << upset().name << " step " << k;
    return {};
  }};
  runSteps(sim, p, upset());
  expectConfirmed(upset(), ref->counters(), "1529");
  if (upset().name == "power_cycle") {
    EXPECT_EQ(ref->counters().reasserted, 1u);
  }
  if (upset().name == "late") {
    EXPECT_EQ(ref->counters().late_replies, 1u);
  }
}

// The F4T on the LAN (Modbus TCP on a loopback port): a reply in another's place is told by its
// transaction id, so the values are always the request's own without a confirming second read.
TEST_P(LineUpsets, F4tOverModbusTcpReadsBackWhatWasWrittenThroughEachUpset) {
  auto o = withUpset("chamber", upset());
  o.tcp_ports["chamber"] = 0;
  testing::RunningSim sim(o, "upset-f4t-tcp-" + upset().name);
  F4tSettings s;
  s.reply_timeout = kTimeout;
  s.modbus_tcp = true;
  WatlowF4t chamber(makeTransport(parseConnection(sim.link("chamber"))), s);
  ASSERT_TRUE(chamber.configure().ok());
  ASSERT_TRUE(chamber.activate().ok());
  Probe p;
  p.device = "F4T/TCP";
  p.requests = {
      [&](int k) { return chamber.setTemperature(airSetpoint(k)); },
      [&](int k) { return chamber.setPressure(pressureSetpoint(k)); },
      [&](int k) -> Result<void> {
        auto r = chamber.read();
        if (!r) return r.error();
        EXPECT_FLOAT_EQ(static_cast<float>(r->air_setpoint_c), static_cast<float>(airSetpoint(k)))
            << upset().name << " step " << k;
        EXPECT_FLOAT_EQ(static_cast<float>(r->pressure_setpoint_kpa),
                        static_cast<float>(pressureSetpoint(k)))
            << upset().name << " step " << k;
        return {};
      }};
  runSteps(sim, p, upset());
  if (upset().name == "late" || upset().name == "shift" || upset().name == "unsolicited") {
    // Dropped by their transaction ids (the unsolicited one's nobody sent).
    EXPECT_GE(chamber.counters().late_replies, 1u) << upset().name;
  }
}

// The thermocouple scanner: the chamber (a clean line) holds step k's air, the scanner's
// reference channel must read it (a reading of another step is 7 K off, the unsolicited one 5 K);
// after a restart the
// scanner has lost its configuration and scan list, and the driver sets them again.
TEST_P(LineUpsets, Daq970aScannerReadsTheAirOfItsOwnStepThroughEachUpset) {
  auto o = withUpset("reference", upset());
  o.drivers["reference"] = "keysight-daq970a";
  testing::RunningSim sim(o, "upset-daq-" + upset().name);
  auto chamber = makeChamber("watlow-f4t", sim.link("chamber"));
  ASSERT_TRUE(chamber->configure().ok());
  ASSERT_TRUE(chamber->activate().ok());
  DriverOptions d;
  d.reply_timeout = kTimeout;
  auto ref = makeThermometer("keysight-daq970a", sim.link("reference"), d);
  ASSERT_TRUE(ref->configure().ok());
  Probe p;
  p.device = "DAQ970A";
  p.prepare = [&](int k) { ASSERT_TRUE(chamber->setTemperature(airSetpoint(k)).ok()); };
  p.requests = {[&](int k) -> Result<void> {
    auto r = ref->read(101);
    if (!r) return r.error();
    // Within 2 K (the first step is still coming down from 20 °C, 1 K off after 100 s; the
    // steps are 7 K apart, the unsolicited scan 5 K off).
    EXPECT_NEAR(r->temperature_c, airSetpoint(k), 2.0) << upset().name << " step " << k;
    return {};
  }};
  runSteps(sim, p, upset());
  expectConfirmed(upset(), ref->counters(), "DAQ970A");
}

INSTANTIATE_TEST_SUITE_P(Upsets, LineUpsets, ::testing::Range<std::size_t>(0, 6),
                         [](const ::testing::TestParamInfo<std::size_t>& param) {
                           return upsets()[param.param].name;
                         });

}  // namespace
}  // namespace tvac::drivers
