// The sequencer against the simulators on real ptys, on a stepped clock that drives the
// simulators' manual clock: a 5-minute test runs in well under a second, and nothing sleeps.

#include "bench/sequencer.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>

#include "bench/campaign.h"
#include "bench/record_io.h"
#include "common/input_error.h"
#include "drivers/transport/connection.h"
#include "drivers/watlow_f4t/instrument.h"
#include "sim_fixture.h"

namespace tvac::bench {
namespace {

std::string tmp(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / name).string();
}

// A short profile: 60 s soak, 60 s ramp to -20 °C / 50 kPa, 120 s soak.
std::string shortProfile() {
  const auto path = tmp("short-profile.toml");
  std::ofstream(path) << R"(
[profile]
name = "short"
start_temperature_c = 20.0
start_pressure_kpa = 100.0
[[segment]]
type = "soak"
name = "ground"
duration_s = 60
[[segment]]
type = "ramp"
name = "cool"
temperature_c = -20.0
pressure_kpa = 50.0
duration_s = 60
[[segment]]
type = "soak"
name = "cold"
duration_s = 120
)";
  return path;
}

Campaign makeCampaign(const testing::RunningSim& sim, const std::string& extra) {
  const std::string text = "[campaign]\nname = \"seq\"\n" + testing::instrumentTables(sim) +
                           "[[test]]\nprofile = \"" + shortProfile() + "\"\n" + extra;
  return parseCampaign(text, tmp("seq.toml"));
}

std::string fresh(const std::string& db) { return testing::freshDatabase(db); }

struct Bench {
  testing::RunningSim& sim;
  Campaign c;
  Instruments in;
  Recorder rec;
  SteppedClock clock;
  Control control;
  std::function<void(const Progress&)> on_progress;
  Bench(testing::RunningSim& s, const std::string& extra, const std::string& db)
      : sim(s),
        c(makeCampaign(s, extra)),
        in(makeInstruments(c)),
        rec(fresh(db)),
        clock([this](double t) { sim.advanceTo(t); }) {}
  TestOutcome run() {
    Sequencer seq(c, in, rec, clock, control, [this](const Progress& p) {
      if (on_progress) on_progress(p);
    });
    return seq.runTest(0);
  }
};

sim::SimOptions manual(double mismatch = 0.2) {
  sim::SimOptions o;
  o.manual_clock = true;
  o.world.twin.mismatch = mismatch;
  return o;
}

long count(Recorder& rec, const std::string& sql) {
  rec.commit();
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(rec.handle(), sql.c_str(), -1, &s, nullptr);
  long n = -1;
  if (sqlite3_step(s) == SQLITE_ROW) n = sqlite3_column_int64(s, 0);
  sqlite3_finalize(s);
  return n;
}

TEST(Sequencer, RunsATestRecordsItAndPassesItsLimits) {
  testing::RunningSim sim(manual(), "seq-pass");
  Bench b(sim, "[[limit]]\nmetric = \"rmse_c\"\nmax = 30\n", tmp("pass.db"));
  const auto o = b.run();
  EXPECT_EQ(o.state, RunState::kPassed) << o.reason;
  // 240 s at 1 frame/s; a frame can still be in flight when the profile ends.
  EXPECT_GE(o.samples, 230u);
  EXPECT_LE(o.samples, 242u);
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM samples"), static_cast<long>(o.samples));
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'segment'"), 3);
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM runs WHERE state = 'passed'"), 1);
  EXPECT_GT(count(b.rec, "SELECT COUNT(*) FROM metrics WHERE scope = 'whole'"), 0);
  // the chamber followed the profile: the last samples sit near -20 °C, 50 kPa
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM samples WHERE t_s > 230 AND abs(air_c + 20) < 1 "
                  "AND abs(pressure_kpa - 50) < 2"),
            count(b.rec, "SELECT COUNT(*) FROM samples WHERE t_s > 230"));
  // and every aligned sample kept the raw time stamps of its streams
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM samples WHERE reference_t_s > t_s OR "
                  "pressure_t_s > t_s OR air_t_s > t_s"),
            0);
}

TEST(Sequencer, AReplayOfTheRecordReproducesTheLiveEstimateAndExportsIt) {
  testing::RunningSim sim(manual(), "seq-replay");
  const auto db = tmp("replay.db");
  long samples = 0;
  {
    Bench b(sim, "", db);
    const auto o = b.run();
    ASSERT_EQ(o.state, RunState::kPassed) << o.reason;
    samples = static_cast<long>(o.samples);
    b.rec.commit();
  }
  const auto same = replayRecord(db, estimator::ThermalModel::paperTable3(), {});
  ASSERT_EQ(same.size(), 1u);
  EXPECT_EQ(static_cast<long>(same[0].samples), samples);
  EXPECT_LT(same[0].max_abs_difference_c, 1e-9);
  EXPECT_DOUBLE_EQ(same[0].replayed.rmse_c, same[0].recorded.rmse_c);
  estimator::EstimatorSettings other;
  other.gain_w_per_k_s = Eigen::VectorXd::Constant(1, 0.02);
  const auto changed = replayRecord(db, estimator::ThermalModel::paperTable3(), other);
  EXPECT_GT(changed[0].max_abs_difference_c, 0.01);

  const auto csv = tmp("replay-run.csv");
  EXPECT_EQ(exportRunCsv(db, same[0].run_id, csv), static_cast<std::size_t>(samples));
  std::ifstream in(csv);
  std::string line, header;
  long rows = 0;
  while (std::getline(in, line)) {
    if (line.rfind("t_s,", 0) == 0)
      header = line;
    else if (!line.empty() && line[0] != '#')
      ++rows;
  }
  EXPECT_EQ(rows, samples);
  EXPECT_NE(header.find("reference_c,reference_t_s"), std::string::npos) << header;
  EXPECT_THROW(exportRunCsv(db, 99, csv), InputError);
}

TEST(Recorder, RefusesAStaleWriteAheadLogBesideAMissingDatabase) {
  const auto db = fresh(tmp("stale.db"));
  std::ofstream(db + "-wal") << "stale";
  try {
    Recorder r(db);
    FAIL() << "opened over a stale log";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stale.db-wal"), std::string::npos) << e.what();
  }
  fresh(db);
}

TEST(Sequencer, ALimitItCannotMeetFailsTheTest) {
  testing::RunningSim sim(manual(), "seq-fail");
  Bench b(sim, "[[limit]]\nmetric = \"rmse_c\"\nmax = 0.001\n", tmp("fail.db"));
  const auto o = b.run();
  EXPECT_EQ(o.state, RunState::kFailed);
  ASSERT_EQ(o.limits.size(), 1u);
  EXPECT_FALSE(o.limits[0].passed);
  EXPECT_GT(o.limits[0].value, 0.001);
}

TEST(Sequencer, AbortPutsTheChamberInItsSafeStateAndRecordsWhy) {
  testing::RunningSim sim(manual(), "seq-abort");
  Bench b(sim, "[safe_state]\ntemperature_c = 22.0\npressure_kpa = 101.0\n", tmp("abort.db"));
  b.on_progress = [&](const Progress& p) {
    if (p.elapsed_s >= 100.0) b.control.abort = true;  // mid-ramp, set points near 0 °C
  };
  const auto o = b.run();
  EXPECT_EQ(o.state, RunState::kAborted);
  EXPECT_EQ(o.reason, "operator abort");
  // The simulated F4T now holds the safe set points.
  drivers::WatlowF4t probe(drivers::makeTransport(drivers::parseConnection(sim.link("chamber"))));
  ASSERT_TRUE(probe.configure().ok());
  const auto r = probe.read();
  ASSERT_TRUE(r.ok());
  EXPECT_FLOAT_EQ(static_cast<float>(r->air_setpoint_c), 22.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(r->pressure_setpoint_kpa), 101.0f);
  EXPECT_EQ(
      count(b.rec,
            "SELECT COUNT(*) FROM runs WHERE state = 'aborted' AND reason = 'operator abort'"),
      1);
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'safe_state'"), 1);
  EXPECT_GT(count(b.rec, "SELECT COUNT(*) FROM samples"), 90);  // what was recorded stays
}

TEST(Sequencer, ASafetyLimitAbortsToTheSafeState) {
  testing::RunningSim sim(manual(), "seq-safety");
  Bench b(sim, "[[safety]]\nquantity = \"air_c\"\nmin = -10.0\naction = \"abort\"\n",
          tmp("safety.db"));
  const auto o = b.run();
  EXPECT_EQ(o.state, RunState::kAborted);
  EXPECT_NE(o.reason.find("air_c >= -10"), std::string::npos) << o.reason;
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'alarm'"), 1);
}

TEST(Sequencer, AWarnLimitRecordsAnAlarmAndTheTestGoesOn) {
  testing::RunningSim sim(manual(), "seq-warn");
  Bench b(sim, "[[safety]]\nquantity = \"air_c\"\nmin = 0.0\naction = \"warn\"\n", tmp("warn.db"));
  const auto o = b.run();
  EXPECT_EQ(o.state, RunState::kPassed) << o.reason;
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'alarm'"), 1);
  EXPECT_GT(count(b.rec, "SELECT COUNT(*) FROM readings WHERE device = 'gauge'"), 200);
}

TEST(Sequencer, APauseLimitHoldsTheProfile) {
  testing::RunningSim sim(manual(), "seq-pause");
  Bench b(sim, "[[safety]]\nquantity = \"pressure_kpa\"\nmin = 75.0\naction = \"pause\"\n",
          tmp("pause.db"));
  std::string last_segment;
  b.on_progress = [&](const Progress& p) {
    last_segment = p.segment_name;
    if (p.elapsed_s > 400.0) b.control.abort = true;  // paused for good below 75 kPa
  };
  const auto o = b.run();
  EXPECT_EQ(o.state, RunState::kAborted);
  EXPECT_EQ(last_segment, "cool");  // the 60 s ramp never finished: the profile held
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE message = 'paused'"), 1);
}

TEST(Sequencer, APayloadHangUpIsRiddenOut) {
  auto o = manual();
  o.faults["payload"] = sim::parseFaultSpec("hangup_at_s=100,hangup_for_s=10");
  testing::RunningSim sim(o, "seq-rideout");
  Bench b(sim, "[run]\nride_out_s = 30\n", tmp("rideout.db"));
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE message = 'payload is back'"), 1);
  EXPECT_GE(b.in.payload->counters().reconnects, 1u);
  EXPECT_GE(out.samples, 215u);  // about ten seconds of frames are lost with the link
}

// A payload that stops talking for a minute in the middle of the ramp: its frames are lost (it
// streams into the void), the bench records the gap and keeps the Kalman filter on its time base
// through it (predicting, nothing measured: tests/estimator/kalman_test.cpp measures that this
// beats holding the last frame), and the estimate goes on when the frames come back.
TEST(Sequencer, AMinuteWithoutPayloadFramesIsRecordedAndTheKalmanFilterGoesOn) {
  auto o = manual();
  o.faults["payload"] = sim::parseFaultSpec("hangup_at_s=100,hangup_for_s=60");
  testing::RunningSim sim(o, "seq-kalman-gap");
  Bench b(sim, "[estimator]\nname = \"kalman\"\n[run]\nride_out_s = 90\n", tmp("kalman-gap.db"));
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'fault' AND message LIKE "
                  "'payload: 6_ frame(s) missing'"),
            1);
  // The outage is one fault event (the hang-up), not one a second, and one link event back.
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'fault'"), 2);
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE message = 'payload is back'"), 1);
  const auto series = loadRunSeries(tmp("kalman-gap.db"), 1);
  std::size_t after = 0;
  for (std::size_t k = 0; k < series.t.size(); ++k) {
    if (series.t[k] > 100.0 && series.t[k] < 158.0) ADD_FAILURE() << "a sample at " << series.t[k];
    if (series.t[k] > 165.0) {
      ++after;
      EXPECT_TRUE(std::isfinite(series.estimate[k])) << series.t[k];
    }
  }
  EXPECT_GE(after, 70u);
}

TEST(Sequencer, AHangUpPastItsLimitAbortsSafely) {
  auto o = manual();
  o.faults["chamber"] = sim::parseFaultSpec("hangup_at_s=100,hangup_for_s=1000");
  testing::RunningSim sim(o, "seq-lost");
  Bench b(sim, "[run]\nride_out_s = 20\n", tmp("lost.db"));
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kError);
  EXPECT_NE(out.reason.find("chamber lost for more than 20"), std::string::npos) << out.reason;
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'safe_state'"), 1);
}

// What real payloads do, on the simulators: one sensor sticks for a minute while the heater node
// moves, then the heater breaks while the payload keeps reporting its command. The Kalman filter
// notices both, and the bench records each as an estimator event while the test goes on.
TEST(Sequencer, AStuckSensorAndABrokenHeaterOnThePayloadAreRecordedAsEstimatorEvents) {
  auto o = manual();
  o.world.twin.heater.setpoint_c = 30.0;  // the heater works hard from the start
  o.faults["payload"] =
      sim::parseFaultSpec("stuck_at_s=30,stuck_sensor=2,stuck_for_s=60,heater_fail_at_s=120");
  testing::RunningSim sim(o, "seq-payload-faults");
  Bench b(sim, "[estimator]\nname = \"kalman\"\n", tmp("payload-faults.db"));
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  auto events = [&](const std::string& like) {
    return count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'estimator' AND message LIKE '" +
                            like + "'");
  };
  EXPECT_EQ(events("sensor enclosed_air stuck at%"), 1);
  EXPECT_EQ(events("sensor enclosed_air moves again%"), 1);
  EXPECT_EQ(events("heater delivers about%"), 1);
  // Nothing else was stuck, and the flags came after the faults began.
  EXPECT_EQ(events("sensor heater%") + events("sensor mainboard%") + events("sensor surface%"), 0);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'estimator' AND message LIKE "
                  "'heater delivers about%' AND t_s < 150"),
            0);
}

TEST(Sequencer, ASilentInstrumentFailsThePreCheck) {
  auto o = manual();
  o.faults["gauge"] = sim::parseFaultSpec("drop=1");
  testing::RunningSim sim(o, "seq-precheck");
  Bench b(sim, "", tmp("precheck.db"));
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kError);
  EXPECT_NE(out.reason.find("pre-check failed: gauge"), std::string::npos) << out.reason;
  EXPECT_EQ(out.samples, 0u);
}

}  // namespace
}  // namespace tvac::bench
