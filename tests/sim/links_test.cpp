// Links, part two (issue #28), on the simulators over real pseudo-terminals: a stalled instrument
// costs only its own readings; stale events and limit actions come within the bound and a tick;
// no reply of the right shape taken for another's reaches the record; the safe state is retried
// until the chamber confirms it; what the bench did not command is seen; and the Espec's
// defaults ride out what they should.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "bench/campaign_run.h"
#include "bench/sequencer.h"
#include "sim_fixture.h"

namespace tvac::bench {
namespace {

using campaign::Campaign;

std::string tmp(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / name).string();
}

// A profile of `soak_s` seconds at 20 °C, a 60 s ramp to -20 °C / 50 kPa, and 60 s there.
std::string profile(const std::string& name, double soak_s = 60.0) {
  const auto path = tmp("links-" + name + ".toml");
  std::ofstream(path) << "[profile]\nname = \"links\"\nstart_temperature_c = 20.0\n"
                         "start_pressure_kpa = 100.0\n[[segment]]\ntype = \"soak\"\n"
                         "duration_s = "
                      << soak_s
                      << "\n[[segment]]\ntype = \"ramp\"\ntemperature_c = -20.0\n"
                         "pressure_kpa = 50.0\nduration_s = 60\n[[segment]]\ntype = \"soak\"\n"
                         "duration_s = 60\n";
  return path;
}

struct LinkRun {
  Campaign c;
  Instruments in;
  Recorder rec;
  Control control;
  std::function<void(const Progress&)> on_progress;
  LinkRun(const testing::RunningSim& sim, const std::string& name, const std::string& extra,
          const std::map<std::string, std::string>& instruments = {}, double soak_s = 60.0)
      : c(campaign::parseCampaign(
            "[campaign]\nname = \"links\"\n" + testing::instrumentTables(sim, instruments) +
                "[[test]]\nprofile = \"" + profile(name, soak_s) + "\"\n" + extra,
            tmp(name + ".toml"))),
        in(makeInstruments(c)),
        rec(testing::freshDatabase(tmp(name + ".db"))) {}
  TestOutcome run(Clock& clock) {
    Sequencer seq(c, in, rec, clock, control, [this](const Progress& p) {
      if (on_progress) on_progress(p);
    });
    return seq.runTest(0);
  }
  double value(const std::string& sql) {
    rec.commit();
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(rec.handle(), sql.c_str(), -1, &s, nullptr);
    double v = NAN;
    if (sqlite3_step(s) == SQLITE_ROW && sqlite3_column_type(s, 0) != SQLITE_NULL)
      v = sqlite3_column_double(s, 0);
    sqlite3_finalize(s);
    return v;
  }
  std::vector<std::pair<double, double>> rows(const std::string& sql) {
    rec.commit();
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(rec.handle(), sql.c_str(), -1, &s, nullptr);
    std::vector<std::pair<double, double>> out;
    while (sqlite3_step(s) == SQLITE_ROW)
      out.emplace_back(sqlite3_column_double(s, 0), sqlite3_column_double(s, 1));
    sqlite3_finalize(s);
    return out;
  }
};

sim::SimOptions manual() {
  sim::SimOptions o;
  o.manual_clock = true;
  o.world.twin.mismatch = 0.0;
  return o;
}

// In real time (speed 1), a gauge that stops answering for 4 s while its driver waits a second
// for each reply: the tick does not wait in the gauge's timeout, so the chamber is read and the
// payload's frames are taken every tick all the while (with the loop waiting in each driver in
// turn, one tick in five). The gauge goes stale within its bound and a tick, on both clocks.
TEST(Links, AStalledGaugeInRealTimeCostsOnlyItsOwnReadings) {
  sim::SimOptions o;
  o.speed = 1.0;
  o.payload_rate_hz = 5.0;
  o.world.twin.mismatch = 0.0;
  o.faults["gauge"] = sim::parseFaultSpec("mute_at_s=4,mute_for_s=4");
  testing::RunningSim sim(o, "links-stall-realtime");
  LinkRun r(sim, "stall-realtime",
            "[run]\ntick_s = 0.2\npayload_period_s = 0.2\n[[safety]]\nquantity = \"pressure_kpa\"\n"
            "min = 15\naction = \"warn\"\n",
            {{"gauge", "reply_timeout_ms = 1000"}}, 1.0);
  RealClock clock(1.0);
  r.control.abort_reason = "enough";
  r.on_progress = [&](const Progress& p) {
    if (p.elapsed_s > 11.0) r.control.abort = true;
  };
  const auto out = r.run(clock);
  EXPECT_EQ(out.state, RunState::kAborted) << out.reason;
  // The run's clock started with the simulators' at 0: the mute is 4-8 s of both.
  const double mute_from = r.value(
                   "SELECT MAX(t_s) FROM readings WHERE device = 'gauge' AND "
                   "t_s < 8"),
               stale_at = r.value(
                   "SELECT t_s FROM events WHERE kind = 'stale' AND message LIKE 'gauge:%'");
  const double chamber = r.value(
      "SELECT COUNT(*) FROM readings WHERE device = 'chamber' AND quantity = 'air_c' AND t_s > "
      "4.5 AND t_s < 7.5");
  const double frames = r.value("SELECT COUNT(*) FROM samples WHERE t_s > 4.5 AND t_s < 7.5");
  // 3 s at 5 ticks a second: 15 of each. Waiting in the gauge's timeout would leave 3.
  EXPECT_GE(chamber, 12) << "the chamber was not read while the gauge stalled";
  EXPECT_GE(frames, 12) << "frames were not taken while the gauge stalled";
  const double bound = r.c.staleAfter("gauge");
  EXPECT_GT(stale_at - mute_from, bound);
  EXPECT_LE(stale_at - mute_from, bound + 0.2 + 0.2) << "a tick, and a tick of scheduling";
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM events WHERE kind = 'alarm' AND message LIKE "
                    "'%pressure_kpa >= 15 (warn) crossed: no fresh gauge reading%' AND abs(t_s - "
                    "(SELECT t_s FROM events WHERE kind = 'stale' AND message LIKE 'gauge:%')) "
                    "< 0.01"),
            1)
      << "the limit acts in the tick the gauge goes stale";
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM events WHERE kind = 'fresh' AND message LIKE "
                    "'gauge:%'"),
            1);
}

// In lockstep, a minute's stall of the gauge: stale exactly one tick past its bound, the limit's
// action in that tick, no gauge value recorded meanwhile, every other stream read every tick,
// and fresh again when it answers.
TEST(Links, AGaugeStalledForAMinuteIsStaleWithinItsBoundAndATickAndComesBack) {
  auto o = manual();
  o.faults["gauge"] = sim::parseFaultSpec("mute_at_s=80,mute_for_s=60");
  testing::RunningSim sim(o, "links-stall-minute");
  LinkRun r(sim, "stall-minute",
            "[[safety]]\nquantity = \"pressure_kpa\"\nmin = 15\naction = \"warn\"\n"
            "[run]\nride_out_s = 100\n",
            {{"gauge", "reply_timeout_ms = 40"}});
  LockstepClock clock([&](double t) { sim.advanceTo(t); });
  const auto out = r.run(clock);
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  const double last = r.value("SELECT MAX(t_s) FROM readings WHERE device = 'gauge' AND t_s < 90");
  const double stale_at =
      r.value("SELECT t_s FROM events WHERE kind = 'stale' AND message LIKE 'gauge:%'");
  const double bound = r.c.staleAfter("gauge");
  EXPECT_GT(stale_at - last, bound);
  EXPECT_LE(stale_at - last, bound + r.c.tick_s + 1e-9);
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM events WHERE kind = 'alarm' AND message LIKE "
                    "'%crossed: no fresh gauge reading%' AND t_s = " +
                    std::to_string(stale_at)),
            1);
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM readings WHERE device = 'gauge' AND t_s > 81 AND t_s "
                    "< 140"),
            0);
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM readings WHERE device = 'chamber' AND quantity = "
                    "'air_c' AND t_s > 81 AND t_s <= 140"),
            59);
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM samples WHERE t_s > 81 AND t_s <= 140"), 59);
  EXPECT_GE(r.value("SELECT MIN(t_s) FROM events WHERE kind = 'fresh' AND message LIKE "
                    "'gauge:%'"),
            140.0);
}

// Replies of the right shape in another's place on every instrument (one late by a request, and
// stray lines with another instant's value: the gauge's 1.5 times the pressure, the readout's 5 K
// off, the chamber's 99 °C): none reaches the record. The gauge is checked against the chamber's
// own pressure loop, the readout against its neighbours.
TEST(Links, NoReplyTakenForAnothersReachesTheRecord) {
  auto o = manual();
  for (const char* device : {"chamber", "gauge", "reference"})
    o.faults[device] = sim::parseFaultSpec("unsolicited=0.1,shift_at_s=100");
  testing::RunningSim sim(o, "links-shapes");
  LinkRun r(sim, "shapes", "");
  LockstepClock clock([&](double t) { sim.advanceTo(t); });
  const auto out = r.run(clock);
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  EXPECT_GT(r.in.gauge->counters().confirmed, 3u);
  EXPECT_GT(r.in.reference->counters().confirmed, 3u);
  EXPECT_GT(r.in.chamber->counters().confirmed, 3u);
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM readings WHERE device = 'chamber' AND quantity = "
                    "'air_c' AND value > 30"),
            0);
  // Each gauge reading against the chamber's pressure at the same tick (0.2 % noise).
  const auto pairs = r.rows(
      "SELECT g.value, c.value FROM readings g JOIN readings c ON c.t_s = g.t_s AND c.device = "
      "'chamber' AND c.quantity = 'pressure_kpa' WHERE g.device = 'gauge'");
  // (A reading whose confirmation disagrees is not taken: about half of them are, here.)
  ASSERT_GT(pairs.size(), 60u);
  for (const auto& [gauge, chamber] : pairs)
    EXPECT_NEAR(gauge, chamber, 0.01 * chamber + 0.1) << "gauge " << gauge;
  const auto reference =
      r.rows("SELECT t_s, value FROM readings WHERE device = 'reference' ORDER BY t_s");
  ASSERT_GT(reference.size(), 60u);
  for (std::size_t k = 1; k < reference.size(); ++k)
    EXPECT_LT(std::abs(reference[k].second - reference[k - 1].second), 2.0)
        << "reference at " << reference[k].first;
  // And so no sample either: the surface of the metric is the reference as read.
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM samples s WHERE s.reference_c IS NOT NULL AND NOT "
                    "EXISTS (SELECT 1 FROM readings x WHERE x.device = 'reference' AND x.value = "
                    "s.reference_c)"),
            0);
}

// After a power cycle with a 12 s warm-up the Espec refuses everything; an abort then gets its
// safe state only once the chamber is ready: it is tried again until it is confirmed.
TEST(Links, TheSafeStateIsRetriedUntilAWarmingUpChamberConfirmsIt) {
  auto o = manual();
  o.drivers["chamber"] = "espec";
  o.faults["chamber"] = sim::parseFaultSpec("power_cycle_at_s=100,warm_up_s=12");
  testing::RunningSim sim(o, "links-warmup");
  LinkRun r(sim, "warmup", "[safe_state]\ntemperature_c = 21.5\n",
            {{"chamber", "driver = \"espec\"\nreply_timeout_ms = 300"}});
  r.on_progress = [&](const Progress& p) {
    if (p.elapsed_s >= 101.0) r.control.abort = true;
  };
  LockstepClock clock([&](double t) { sim.advanceTo(t); });
  const auto out = r.run(clock);
  EXPECT_EQ(out.state, RunState::kAborted) << out.reason;
  EXPECT_TRUE(out.safe_state_confirmed);
  EXPECT_GE(r.value("SELECT COUNT(*) FROM events WHERE kind = 'error' AND message LIKE 'safe "
                    "state not written:%NOT READY%trying again in %'"),
            2);
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM events WHERE kind = 'safe_state' AND message = 'the "
                    "chamber reads back air set point 21.50 °C (CONSTANT)'"),
            1);
  // Confirmed once the warm-up was over (it began at 100 s, the abort at 101 s).
  EXPECT_GE(r.value("SELECT MAX(t_s) FROM events WHERE kind = 'safe_state'"), 112.0);
  EXPECT_EQ(r.value("SELECT value FROM run_counts WHERE name = 'safe_state_confirmed'"), 1.0);
}

// A profile started at the chamber's panel moves its working set point away from the bench's:
// an event; with [run] uncommanded = "abort", the run's end in the safe state.
TEST(Links, ASetPointTheBenchDidNotCommandIsSeenAndMayAbort) {
  for (const bool abort : {false, true}) {
    auto o = manual();
    o.faults["chamber"] = sim::parseFaultSpec("profile_at_s=90,end_action=user");
    testing::RunningSim sim(o, std::string("links-uncommanded-") + (abort ? "abort" : "warn"));
    LinkRun r(sim, std::string("uncommanded-") + (abort ? "abort" : "warn"),
              abort ? "[run]\nuncommanded = \"abort\"\n" : "");
    LockstepClock clock([&](double t) { sim.advanceTo(t); });
    const auto out = r.run(clock);
    const double seen = r.value(
        "SELECT MIN(t_s) FROM events WHERE kind = 'uncommanded' AND message LIKE 'the chamber "
        "follows a set point the bench did not command%air set point 15.00 °C%'");
    EXPECT_GE(seen, 90.0) << abort;
    EXPECT_LE(seen, 93.0) << abort;
    if (abort) {
      EXPECT_EQ(out.state, RunState::kAborted) << out.reason;
      EXPECT_NE(out.reason.find("did not command"), std::string::npos) << out.reason;
      EXPECT_TRUE(out.safe_state_confirmed);
    } else {
      EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
    }
  }
}

// The Espec waits 3 s for a reply; its stale bound is now 9 s (three ticks and twice that), so a
// reply late past its timeout is ridden out where the air's abort limit used to end the run.
TEST(Links, AnEspecRidesOutALateReplyOnItsDefaults) {
  auto o = manual();
  o.drivers["chamber"] = "espec";
  o.faults["chamber"] = sim::parseFaultSpec("late_at_s=100,late_ms=3500");
  testing::RunningSim sim(o, "links-espec-late");
  LinkRun r(sim, "espec-late", "[[safety]]\nquantity = \"air_c\"\nmin = -45\nmax = 60\n",
            {{"chamber", "driver = \"espec\""}});
  EXPECT_EQ(r.c.staleAfter("chamber"), 9.0);
  LockstepClock clock([&](double t) { sim.advanceTo(t); });
  const auto out = r.run(clock);
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  EXPECT_EQ(r.value("SELECT COUNT(*) FROM events WHERE kind = 'stale'"), 0);
  EXPECT_GE(r.in.chamber->counters().timeouts, 1u);
}

// A campaign run whose chamber is gone for good and cannot take its safe state: exit code 8, and
// the run's output says so after the tests and as its very last line.
TEST(Links, ASafeStateNeverConfirmedHasItsOwnExitCodeAndTheLastLine) {
  const auto path = tmp("links-unsafe-campaign.toml");
  std::ofstream(path) << "[campaign]\nname = \"unsafe\"\nresults = \"" << tmp("links-unsafe.db")
                      << "\"\n[instruments.chamber]\ndriver = \"watlow-f4t\"\nconnection = "
                         "\"/unused/chamber\"\n[instruments.gauge]\ndriver = \"pfeiffer-tpg\"\n"
                         "connection = \"/unused/gauge\"\n[instruments.reference]\ndriver = "
                         "\"fluke-1529\"\nconnection = \"/unused/reference\"\n"
                         "[instruments.payload]\ndriver = \"tvac-payload\"\nconnection = "
                         "\"/unused/payload\"\n[run]\nride_out_s = 10\n[safe_state]\nretry_s = 10\n"
                         "[[test]]\nprofile = \""
                      << profile("unsafe") << "\"\n";
  testing::freshDatabase(tmp("links-unsafe.db"));
  RunOptions o;
  o.campaign_path = path;
  o.simulate = true;
  o.start_simulators = [](const Campaign&, const SimulatorTiming&, std::uint64_t) {
    auto opts = manual();
    opts.faults["chamber"] = sim::parseFaultSpec("hangup_at_s=30,hangup_for_s=10000");
    auto sim = std::make_shared<testing::RunningSim>(opts, "links-unsafe");
    Simulators s;
    s.dir = std::filesystem::path(sim->link("chamber")).parent_path().string();
    s.advance = [sim](double t) { sim->advanceTo(t); };
    s.running = sim;
    return s;
  };
  Control control;
  std::ostringstream out;
  EXPECT_EQ(runCampaign(o, control, out), kExitSafeStateUnconfirmed) << out.str();
  auto text = out.str();
  while (!text.empty() && text.back() == '\n') text.pop_back();
  EXPECT_TRUE(text.substr(text.rfind('\n') + 1).starts_with("SAFE STATE NOT CONFIRMED:")) << text;
  EXPECT_NE(text.find("  error: SAFE STATE NOT CONFIRMED: chamber lost for more than 10 s"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace tvac::bench
