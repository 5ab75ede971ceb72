// Each driver against its simulator over a real pseudo-terminal.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "drivers/registry.h"
#include "drivers/watlow_f4t/instrument.h"
#include "payload_formats/format.h"
#include "sim_fixture.h"

namespace tvac::drivers {
namespace {

using namespace std::chrono_literals;

// The simulators' clock is driven by the test: nothing waits on real time.
sim::SimOptions manual() {
  sim::SimOptions o;
  o.manual_clock = true;
  o.payload_rate_hz = 5.0;
  return o;
}

TEST(DriversAgainstSimulators, F4tReadsWritesAndIsRefusedOutOfRange) {
  testing::RunningSim sim(manual(), "f4t");
  auto chamber = makeChamber("watlow-f4t", sim.link("chamber"));
  const auto id = chamber->configure();
  ASSERT_TRUE(id.ok()) << id.error().message;
  EXPECT_EQ(id->model, "F4T");
  ASSERT_TRUE(chamber->activate().ok());
  auto r = chamber->read();
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->air_c, 20.0, 1.0);
  EXPECT_NEAR(r->pressure_kpa, 100.0, 1.0);
  ASSERT_TRUE(chamber->setTemperature(-40.0).ok());
  ASSERT_TRUE(chamber->setPressure(20.0).ok());
  r = chamber->read();
  ASSERT_TRUE(r.ok());
  EXPECT_FLOAT_EQ(static_cast<float>(r->air_setpoint_c), -40.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(r->pressure_setpoint_kpa), 20.0f);
  const auto refused = chamber->setTemperature(500.0);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::kDevice);
  EXPECT_NE(refused.error().message.find("illegal data value"), std::string::npos)
      << refused.error().message;
  EXPECT_EQ(chamber->state(), LifecycleState::kActive);  // a refusal is not a broken link
  EXPECT_TRUE(chamber->profile(ProfileAction::kStart).ok());
  EXPECT_TRUE(chamber->profile(ProfileAction::kTerminate).ok());
}

TEST(DriversAgainstSimulators, F4tStartsTheProfileAndStepItIsToldTo) {
  // Regression: profile start wrote only 16562 and ran whatever profile the panel had chosen.
  testing::RunningSim sim(manual(), "f4t-profile");
  WatlowF4t chamber(makeTransport(parseConnection(sim.link("chamber"))));
  ASSERT_TRUE(chamber.configure().ok());
  const auto other = chamber.profile(ProfileAction::kStart, 2, 1);  // the simulator stores one
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.error().message.find("register 16558"), std::string::npos)
      << other.error().message;
  EXPECT_EQ(*chamber.readRegister(16568), 0);                        // nothing started
  EXPECT_FALSE(chamber.profile(ProfileAction::kStart, 41, 1).ok());  // refused before the wire
  ASSERT_TRUE(chamber.profile(ProfileAction::kStart, 1, 1).ok());
  EXPECT_EQ(*chamber.readRegister(16558), 1);
  EXPECT_EQ(*chamber.readRegister(16560), 1);
  EXPECT_EQ(*chamber.readRegister(16568), 149);      // running
  EXPECT_FLOAT_EQ(*chamber.readFloat(2782), 15.0f);  // its step's set point
}

TEST(DriversAgainstSimulators, ChamberAirFollowsTheSetPointInTheSharedWorld) {
  testing::RunningSim sim(manual(), "follow");
  auto chamber = makeChamber("watlow-f4t", sim.link("chamber"));
  ASSERT_TRUE(chamber->configure().ok());
  ASSERT_TRUE(chamber->setTemperature(0.0).ok());
  auto ref = makeThermometer("fluke-1529", sim.link("reference"));
  ASSERT_TRUE(ref->configure().ok());
  // The chamber air: lag 20 s, at most 1 °C/s. Ten seconds in it has moved 10 °C at most.
  sim.setTime(10.0);
  auto r = chamber->read();
  ASSERT_TRUE(r.ok());
  EXPECT_GE(r->air_c, 10.0 - 0.01);
  EXPECT_LT(r->air_c, 19.0);
  // After 200 s it has arrived (20 K e^{-190/20} is far below 0.01 K) and so has the probe.
  sim.setTime(200.0);
  r = chamber->read();
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->air_c, 0.0, 0.01);
  auto t = ref->read(1);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_NEAR(t->temperature_c, 0.0, 0.3);  // probe noise 0.05 K
}

TEST(DriversAgainstSimulators, F4tRampsItsWorkingSetPointAtTheRampRate) {
  testing::RunningSim sim(manual(), "ramp");
  WatlowF4t chamber(makeTransport(parseConnection(sim.link("chamber"))));
  ASSERT_TRUE(chamber.configure().ok());
  ASSERT_TRUE(chamber.setRamp(1, 6.0).ok());  // 6 °C per minute
  ASSERT_TRUE(chamber.setTemperature(-40.0).ok());
  sim.setTime(100.0);  // 10 °C of ramp
  auto r = chamber.read();
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->air_setpoint_c, 10.0, 0.05);
  sim.setTime(1000.0);  // the ramp has arrived
  r = chamber.read();
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->air_setpoint_c, -40.0, 1e-6);
  ASSERT_TRUE(chamber.setRamp(1, std::nullopt).ok());
  ASSERT_TRUE(chamber.setTemperature(0.0).ok());
  r = chamber.read();
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->air_setpoint_c, 0.0, 1e-6);  // without a ramp: at once
}

TEST(DriversAgainstSimulators, EspecDialect) {
  auto o = manual();
  o.drivers["chamber"] = "espec";
  testing::RunningSim sim(o, "espec");
  auto chamber = makeChamber("espec", sim.link("chamber"));
  ASSERT_TRUE(chamber->configure().ok());
  ASSERT_TRUE(chamber->activate().ok());
  ASSERT_TRUE(chamber->setTemperature(-20.0).ok());
  const auto r = chamber->read();
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r->air_setpoint_c, -20.0);
  EXPECT_FALSE(chamber->controlsPressure());
  EXPECT_EQ(chamber->setPressure(20.0).error().code, ErrorCode::kDevice);
  const auto refused = chamber->setTemperature(-100.0);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("DATA OUT OF RANGE"), std::string::npos);
  EXPECT_TRUE(chamber->deactivate().ok());
}

TEST(DriversAgainstSimulators, TpgFlushesThePowerUpStreamAndReadsKilopascals) {
  testing::RunningSim sim(manual(), "tpg");
  // The controller streams a reading every second from power-up until it hears a character.
  sim.setTime(3.0);
  {
    auto raw = makeTransport(parseConnection(sim.link("gauge")));
    ASSERT_TRUE(raw->open().ok());
    LineReader lines;
    const auto streamed = lines.readLine(*raw, 1000ms);
    ASSERT_TRUE(streamed.ok()) << streamed.error().message;
    EXPECT_EQ(streamed->substr(0, 3), "0,+") << *streamed;
  }
  auto gauge = makePressureGauge("pfeiffer-tpg", sim.link("gauge"));
  const auto id = gauge->configure();
  ASSERT_TRUE(id.ok()) << id.error().message;
  EXPECT_NE(id->serial.find("PKR"), std::string::npos);
  for (int i = 0; i < 5; ++i) {
    const auto r = gauge->read();
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->status_text, "ok");
    EXPECT_NEAR(r->pressure_kpa, 100.0, 2.0);  // 1000 mbar
  }
}

TEST(DriversAgainstSimulators, Fluke1529MarksRepeatedReadingsStale) {
  testing::RunningSim sim(manual(), "fluke");
  auto ref = makeThermometer("fluke-1529", sim.link("reference"));
  const auto id = ref->configure();
  ASSERT_TRUE(id.ok()) << id.error().message;
  EXPECT_EQ(id->model, "1529");
  const auto a = ref->read(1);
  const auto b = ref->read(1);  // the same simulated instant: no new measurement
  sim.setTime(1.0);             // the 1529 measures about once a second
  const auto c = ref->read(1);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_TRUE(a->fresh);
  EXPECT_FALSE(b->fresh);
  EXPECT_TRUE(c->fresh);
  EXPECT_NEAR(a->temperature_c, 20.0, 0.5);
  EXPECT_EQ(ref->read(5).error().code, ErrorCode::kDevice);
}

// The line instruments on the LAN: the 1529 and the TPG speak their own ASCII protocol over a raw
// socket (a SCPI instrument's port 5025, a serial-to-Ethernet converter), the same driver code
// as on a serial line; a simulated payload streams its frames over TCP as well.
TEST(DriversAgainstSimulators, TheLineInstrumentsSpeakTheirProtocolsOverARawSocket) {
  auto o = manual();
  o.tcp_ports = {{"reference", 0}, {"gauge", 0}, {"payload", 0}};
  testing::RunningSim sim(o, "raw-socket");
  ASSERT_TRUE(sim.link("reference").starts_with("tcp://127.0.0.1:"));
  auto ref = makeThermometer("fluke-1529", sim.link("reference"));
  const auto id = ref->configure();
  ASSERT_TRUE(id.ok()) << id.error().message;
  EXPECT_EQ(id->model, "1529");
  auto r = ref->read(1);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->temperature_c, 20.0, 0.5);
  auto gauge = makePressureGauge("pfeiffer-tpg", sim.link("gauge"));
  ASSERT_TRUE(gauge->configure().ok());
  const auto p = gauge->read();
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_NEAR(p->pressure_kpa, 100.0, 2.0);
  auto link = makePayloadLink("tvac-payload", sim.link("payload"));
  ASSERT_TRUE(link->configure().ok());
  std::vector<payload::Frame> frames;
  for (int i = 1; i <= 50 && frames.size() < 5; ++i) {
    sim.setTime(0.2 * i);
    auto f = link->read(100ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    frames.insert(frames.end(), f->begin(), f->end());
  }
  ASSERT_GE(frames.size(), 5u);
  EXPECT_EQ(link->stats().bad_crc + link->stats().malformed, 0u);
  // reconnect() closes the socket and connects again; the simulator takes the new client.
  EXPECT_TRUE(ref->reconnect().ok());
  EXPECT_TRUE(ref->read(1).ok());
}

// The thermocouple scanner as the reference, on the LAN (SCPI's raw socket): the driver
// configures its channel (a thermocouple, the scan list, the reading format), checks the error
// queue, and reads each scan; a channel the scanner has no module for is refused with the
// instrument's own error.
TEST(DriversAgainstSimulators, TheDaq970aScannerReadsItsThermocoupleOverTheLan) {
  auto o = manual();
  o.drivers["reference"] = "keysight-daq970a";
  o.tcp_ports["reference"] = 0;
  testing::RunningSim sim(o, "daq970a");
  auto ref = makeThermometer("keysight-daq970a", sim.link("reference"));
  const auto id = ref->configure();
  ASSERT_TRUE(id.ok()) << id.error().message;
  EXPECT_EQ(id->model, "DAQ970A");
  auto r = ref->read(101);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->temperature_c, 20.0, 0.5);
  EXPECT_TRUE(r->fresh);
  const auto other = ref->read(102);  // reconfigured: another thermocouple, the chamber's air
  ASSERT_TRUE(other.ok()) << other.error().message;
  EXPECT_NEAR(other->temperature_c, 20.1, 0.5);
  const auto missing = ref->read(121);  // a DAQM901A has 20 channels
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::kDevice);
  EXPECT_NE(missing.error().message.find("-221 Settings conflict"), std::string::npos)
      << missing.error().message;
  EXPECT_EQ(ref->read(401).error().code, ErrorCode::kDevice);
  EXPECT_TRUE(ref->read(101).ok());  // back on its own channel
}

// configure() flushes what queued before it and waits for a fresh frame: the clock moves on
// while it waits. Returns the simulated time it stopped at (NaN if configure failed).
double configurePayload(testing::RunningSim& sim, PayloadLink& link) {
  std::atomic<bool> configured{false};
  std::atomic<int> ticks{0};
  std::thread ticker([&] {
    for (int k = 1; !configured; ++k) {
      sim.setTime(0.2 * k);
      ticks = k;
      std::this_thread::sleep_for(2ms);
    }
  });
  const auto id = link.configure();
  configured = true;
  ticker.join();
  EXPECT_TRUE(id.ok()) << id.error().message;
  return id.ok() ? 0.2 * ticks : std::nan("");
}

TEST(DriversAgainstSimulators, PayloadFramesArriveInSequence) {
  testing::RunningSim sim(manual(), "payload");
  auto link = makePayloadLink("tvac-payload", sim.link("payload"));
  const double t_configured = configurePayload(sim, *link);
  ASSERT_FALSE(std::isnan(t_configured));
  std::vector<payload::Frame> frames;
  // On from where the ticker left the clock (a jump of minutes would be thousands of frames into
  // a pty nobody reads: the line keeps the newest, and the sequence jumps).
  const double t0 = t_configured;
  for (int i = 1; i <= 100 && frames.size() < 20; ++i) {
    sim.setTime(t0 + 0.2 * i);
    auto r = link->read(100ms);
    ASSERT_TRUE(r.ok()) << r.error().message;
    frames.insert(frames.end(), r->begin(), r->end());
  }
  ASSERT_GE(frames.size(), 20u);
  for (std::size_t i = 1; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].sequence, frames[i - 1].sequence + 1);
    EXPECT_EQ(frames[i].payload_time_ms - frames[i - 1].payload_time_ms, 200u);  // 5 Hz
  }
  EXPECT_NEAR(frames.back().node_c[3], 20.0, 1.0);
  EXPECT_EQ(link->stats().bad_crc + link->stats().malformed, 0u);
}

// The simulator's encoder against the golden frames of tests/drivers/payload_format_test.cpp
// (bytes and checksums computed by Python, not by our code).
TEST(DriversAgainstSimulators, TheSimulatorWritesEachShippedFormatsGoldenFrame) {
  sim::PayloadValues v;
  v.sequence = 1042;
  v.time_ms = 4168000;
  const double precise[4] = {31.25, 4.875, 2.188, -12.625};
  std::copy(precise, precise + 4, v.node_c);
  v.heater_w = 1.5;
  auto encode = [&](const std::string& name) {
    return sim::encodePayloadFrame(payload_format::loadFormat("builtin:" + name), v);
  };
  EXPECT_EQ(encode("tvp"), "$TVP,1042,4168000,31.250,4.875,2.188,-12.625,1.500,0000*D9F1\r\n");
  v.status = payload::kHeaterSaturated | payload::kSensor0Fault | payload::kSensor1Fault;
  EXPECT_EQ(encode("csv"), "PL,1042,4168.00,304.400,278.025,275.338,260.525,0.3750,49\n");
  v.status = payload::kHeaterSaturated;
  const auto json = encode("json-lines");
  ASSERT_EQ(json.back(), '\n');
  EXPECT_EQ(
      nlohmann::json::parse(json),
      nlohmann::json::parse(R"({"seq":1042,"time_ms":4168000,"temp":{"heater":31.25,"board":4.875,)"
                            R"("air":2.188,"skin":-12.625},"heater_mw":1500,"status":"0020"})"));
  v.status = 0;
  const double rounded[4] = {31.25, 4.88, 2.19, -12.63};
  std::copy(rounded, rounded + 4, v.node_c);
  EXPECT_EQ(encode("nmea-kv"),
            "$PLKV,N=1042,T=4168000,H=31.25,B=4.88,A=2.19,S=-12.63,P=37.5,F=0*26\r\n");
  // MAVLink 2 (tests/drivers/mavlink_golden.py): a heartbeat, then the frame's packets.
  const double exact[4] = {31.25, 4.875, 2.1875, -12.625};
  std::copy(exact, exact + 4, v.node_c);
  v.status = payload::kHeaterSaturated;
  EXPECT_EQ(
      encode("mavlink"),
      std::string(
          "\xFD\x09\x00\x00\x00\x01\x19\x00\x00\x00\x00\x00\x00\x00\x12\x08\x00\x04\x03\xA2\xEB"
          "\xFD\x1D\x00\x00\x01\x01\x19\x1C\xD4\x00\x40\x99\x3F\x00\x12\x04\x00\x00\x00\x00\xFA"
          "\x41\x00\x00\x9C\x40\x00\x00\x0C\x40\x00\x00\x4A\xC1\x00\x00\xC0\x3F\x20\xAB\x81",
          62));
  const auto named = encode("mavlink-named");
  EXPECT_EQ(named.size(), 139u);
  EXPECT_EQ(
      named.substr(named.size() - 26),  // HEARTBEAT ... the HEATER value, last
      std::string("\xFD\x0E\x00\x00\x05\x01\x19\xFB\x00\x00\x40\x99\x3F\x00\x00\x00\xC0\x3F\x48"
                  "\x45\x41\x54\x45\x52\x56\xC2",
                  26));
  v.status = 0;
  std::copy(rounded, rounded + 4, v.node_c);
  EXPECT_EQ(encode("binary"),
            std::string("\xAA\x55\x14\x12\x04\x00\x00\x40\x99\x3F\x00\x35\x0C\xE8\x01\xDB"
                        "\x00\x11\xFB\xDC\x05\x00\x00\x2B\x31",
                        25));
}

// Every shipped payload format, written by the simulator's own encoder and read by the driver's
// decoder over a real pty: the frames arrive in sequence at the payload's rate, every byte taken
// (nothing malformed, no checksum failed, no garbage), the plant's 20 °C in every unit.
TEST(DriversAgainstSimulators, EveryShippedPayloadFormatCarriesThePayloadsFrames) {
  for (const auto& spec : payload_format::builtinFormatNames()) {
    SCOPED_TRACE(spec);
    auto o = manual();
    o.payload_format =
        std::make_shared<const payload_format::Format>(payload_format::loadFormat(spec));
    testing::RunningSim sim(o, "payload");
    DriverOptions d;
    d.payload_format = o.payload_format;
    auto link = makePayloadLink("tvac-payload", sim.link("payload"), d);
    const double t0 = configurePayload(sim, *link);
    ASSERT_FALSE(std::isnan(t0));
    EXPECT_EQ(link->identity().firmware, "frames " + o.payload_format->name);
    std::vector<payload::Frame> frames;
    for (int i = 1; i <= 100 && frames.size() < 10; ++i) {
      sim.setTime(t0 + 0.2 * i);
      auto r = link->read(100ms);
      ASSERT_TRUE(r.ok()) << r.error().message;
      frames.insert(frames.end(), r->begin(), r->end());
    }
    ASSERT_GE(frames.size(), 10u);
    for (std::size_t i = 1; i < frames.size(); ++i) {
      EXPECT_EQ(frames[i].sequence, frames[i - 1].sequence + 1);
      EXPECT_EQ(frames[i].payload_time_ms - frames[i - 1].payload_time_ms, 200u);
    }
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(frames.back().node_c[k], 20.0, 1.0);
    EXPECT_EQ(link->stats().bad_crc + link->stats().malformed + link->stats().garbage_bytes, 0u);
  }
}

// The command frame, from the driver to the simulated payload over a real pty (the simulator
// checks the CRC with its own code): HEAT holds the heater at its power, reported in the frames
// with status bit 6, for its duration, then the payload's loop takes over; LOAD runs the test
// load (status bit 7) without touching the reported heater power; a corrupted line is ignored.
TEST(DriversAgainstSimulators, PayloadObeysHeatAndLoadCommandsAndReportsThemInItsStatus) {
  testing::RunningSim sim(manual(), "payload");
  auto link = makePayloadLink("tvac-payload", sim.link("payload"));
  double t = configurePayload(sim, *link);
  ASSERT_FALSE(std::isnan(t));
  auto framesFor = [&](double seconds) {
    std::vector<payload::Frame> frames;
    for (double end = t + seconds; t < end;) {
      t += 0.2;
      sim.setTime(t);
      auto r = link->read(100ms);
      EXPECT_TRUE(r.ok());
      if (r.ok()) frames.insert(frames.end(), r->begin(), r->end());
    }
    return frames;
  };
  auto before = framesFor(2.0);
  ASSERT_FALSE(before.empty());
  EXPECT_EQ(before.back().status & payload::kHeaterCommanded, 0);
  // The payload's own loop keeps a 20 °C payload's heater off (its set point is 5 °C).
  EXPECT_DOUBLE_EQ(before.back().heater_w, 0.0);

  ASSERT_TRUE(link->command({payload::Command::Kind::kHeat, 2.5, 3.0}).ok());
  auto during = framesFor(2.0);
  ASSERT_GE(during.size(), 5u);
  const auto& held = during.back();
  EXPECT_DOUBLE_EQ(held.heater_w, 2.5);
  EXPECT_NE(held.status & payload::kHeaterCommanded, 0);
  auto after = framesFor(2.0);
  EXPECT_DOUBLE_EQ(after.back().heater_w, 0.0);
  EXPECT_EQ(after.back().status & payload::kHeaterCommanded, 0);

  ASSERT_TRUE(link->command({payload::Command::Kind::kLoad, 1.0, 2.0}).ok());
  auto loaded = framesFor(1.0);
  ASSERT_FALSE(loaded.empty());
  EXPECT_NE(loaded.back().status & payload::kTestLoadOn, 0);
  EXPECT_DOUBLE_EQ(loaded.back().heater_w, 0.0);  // unknown heat: not in the report

  // Out of range: refused by the driver, nothing sent.
  EXPECT_EQ(link->command({payload::Command::Kind::kHeat, 50.0, 1.0}).error().code,
            ErrorCode::kDevice);
  EXPECT_THROW(payload::encodeCommand(0, {payload::Command::Kind::kHeat, 1.0, -1.0}),
               std::invalid_argument);
  // The line's CRC covers what lies between '$' and '*' (the check string of the CRC in the
  // protocol tests); one flipped digit and the simulator ignores the line.
  const auto line = payload::encodeCommand(7, {payload::Command::Kind::kHeat, 1.5, 10.0});
  EXPECT_EQ(line.substr(0, 23), "$TVC,7,HEAT,1.500,10.0*");
  const std::string body = line.substr(1, line.find('*') - 1);
  char crc[8];
  std::snprintf(crc, sizeof crc, "%04X",
                payload::crc16CcittFalse(
                    std::span(reinterpret_cast<const std::uint8_t*>(body.data()), body.size())));
  EXPECT_EQ(line.substr(line.find('*') + 1, 4), crc);
  // The same line with one CRC digit changed, written onto the line beside the driver: ignored.
  std::string bad = line;
  bad[line.find('*') + 1] = bad[line.find('*') + 1] == '0' ? '1' : '0';
  const int fd = ::open(sim.link("payload").c_str(), O_WRONLY | O_NOCTTY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::write(fd, bad.data(), bad.size()), static_cast<ssize_t>(bad.size()));
  ::close(fd);
  auto ignored = framesFor(1.0);
  ASSERT_FALSE(ignored.empty());
  EXPECT_EQ(ignored.back().status & payload::kHeaterCommanded, 0);
  EXPECT_DOUBLE_EQ(ignored.back().heater_w, 0.0);
  // And the intact line by the same way is obeyed: the path reaches the payload.
  const int fd2 = ::open(sim.link("payload").c_str(), O_WRONLY | O_NOCTTY);
  ASSERT_GE(fd2, 0);
  ASSERT_EQ(::write(fd2, line.data(), line.size()), static_cast<ssize_t>(line.size()));
  ::close(fd2);
  auto obeyed = framesFor(1.0);
  ASSERT_FALSE(obeyed.empty());
  EXPECT_NE(obeyed.back().status & payload::kHeaterCommanded, 0);
  EXPECT_DOUBLE_EQ(obeyed.back().heater_w, 1.5);
}

}  // namespace
}  // namespace tvac::drivers
