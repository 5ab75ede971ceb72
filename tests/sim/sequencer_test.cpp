// The sequencer against the simulators on real ptys, on a lockstep clock that drives the
// simulators' manual clock: a 5-minute test runs in well under a second, and nothing sleeps.

#include "bench/sequencer.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>

#include "analysis/record_io.h"
#include "analysis/soak_offsets.h"
#include "campaign/campaign.h"
#include "common/input_error.h"
#include "common/run_command.h"
#include "drivers/transport/connection.h"
#include "drivers/watlow_f4t/instrument.h"
#include "estimator/io/model_file.h"
#include "estimator/sensor_offsets.h"
#include "record/export.h"
#include "record/reader.h"
#include "sim_fixture.h"

namespace tvac::bench {
namespace {

using campaign::parseCampaign;

using analysis::loadRunSeries;
using analysis::replayRecord;
using campaign::Campaign;

std::string tmp(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / name).string();
}

// A short profile: 60 s soak, 60 s ramp to -20 °C / 50 kPa, 120 s soak. One file per test:
// ctest runs tests in parallel processes that share the temporary folder.
std::string shortProfile() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "-" + info->name();
  std::replace(name.begin(), name.end(), '/', '_');  // parameterised tests: Suite/Name/0
  const auto path = tmp("short-profile-" + name + ".toml");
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

Campaign makeCampaign(const testing::RunningSim& sim, const std::string& extra,
                      const std::map<std::string, std::string>& instruments = {}) {
  const std::string text = "[campaign]\nname = \"seq\"\n" +
                           testing::instrumentTables(sim, instruments) + "[[test]]\nprofile = \"" +
                           shortProfile() + "\"\n" + extra;
  return parseCampaign(text, tmp("seq.toml"));
}

std::string fresh(const std::string& db) { return testing::freshDatabase(db); }

struct Bench {
  testing::RunningSim& sim;
  Campaign c;
  Instruments in;
  Recorder rec;
  LockstepClock clock;
  Control control;
  std::function<void(const Progress&)> on_progress;
  Bench(testing::RunningSim& s, const std::string& extra, const std::string& db,
        const std::map<std::string, std::string>& instruments = {})
      : sim(s),
        c(makeCampaign(s, extra, instruments)),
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
  Bench b(sim, "[[limit]]\nmetric = \"rmse_c\"\nmax = 30\n", tmp("seq-pass.db"));
  const auto o = b.run();
  EXPECT_EQ(o.state, RunState::kPassed) << o.reason;
  // 240 s at 1 frame/s; a frame can still be in flight when the profile ends.
  EXPECT_GE(o.samples, 230u);
  EXPECT_LE(o.samples, 242u);
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM samples"), static_cast<long>(o.samples));
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'segment'"), 3);
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM runs WHERE state = 'passed'"), 1);
  EXPECT_GT(count(b.rec, "SELECT COUNT(*) FROM metric_values WHERE scope = 'whole'"), 0);
  // The verdict as judged at the close is in the record.
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM limits WHERE passed = 1 AND metric = 'rmse_c'"), 1);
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
  const record::RecordReader reader(db);
  EXPECT_EQ(record::exportRunCsv(reader, same[0].run_id, csv), static_cast<std::size_t>(samples));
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
  EXPECT_THROW(record::exportRunCsv(reader, 99, csv), InputError);
}

// Issue #32: a payload whose clock runs 1 % fast and whose frames are taken up to 40 % of a period
// off their instants: the bench fits the drift against its own time, records it, steps the
// estimator by the stamps on the bench's time, and scores as with a perfect payload clock. The
// replay of the record places the frames the same way (the live estimate again, exactly).
TEST(Sequencer, APayloadClockThatDriftsAndJittersIsFittedRecordedAndScoresAsAPerfectOne) {
  auto run = [](const std::string& fault, const std::string& name) {
    auto o = manual();
    if (!fault.empty()) o.faults["payload"] = sim::parseFaultSpec(fault);
    testing::RunningSim sim(o, "seq-" + name);
    const auto db = tmp(name + ".db");
    Bench b(sim, "[estimator]\nname = \"kalman\"\n", db);
    const auto out = b.run();
    EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
    EXPECT_EQ(out.frames_missing, 0u);
    b.rec.commit();
    const auto replay = replayRecord(db, estimator::ThermalModel::paperTable3(), b.c.estimator);
    EXPECT_LT(replay.at(0).max_abs_difference_c, 1e-9);
    const long events = count(b.rec,
                              "SELECT COUNT(*) FROM events WHERE kind = 'fault' AND message LIKE "
                              "'payload clock runs +1.0_ _ against the bench%'");
    return std::make_pair(out, events);
  };
  const auto [nominal, nominal_events] = run("", "clock-nominal");
  const auto [drifting, drifting_events] = run("clock_drift=0.01,clock_jitter=0.4", "clock-drift");
  EXPECT_NEAR(nominal.payload_clock_drift, 0.0, 1e-4);
  EXPECT_NEAR(drifting.payload_clock_drift, 0.01, 1e-3);
  EXPECT_EQ(nominal_events, 0);
  EXPECT_EQ(drifting_events, 1);
  // Within 6 %: 7.04 against 6.73 K (whole run, the corner included). The filter whose
  // manoeuvre ends by itself follows the air faster and the 40 % jitter with it (with a
  // manoeuvre that holds its rate: 8.63 against 8.73 K).
  EXPECT_NEAR(drifting.estimate.whole.rmse_c, nominal.estimate.whole.rmse_c,
              0.06 * nominal.estimate.whole.rmse_c);
  std::printf("RMSE: nominal %.3f, drifting and jittered %.3f K; drift fitted %+.4f %%\n",
              nominal.estimate.whole.rmse_c, drifting.estimate.whole.rmse_c,
              100.0 * drifting.payload_clock_drift);
}

// docs/estimator.md 8.11: a simulated payload whose sensors read off by known amounts, on the
// real ptys: the record's opening soak tells each offset within its sd, `model offsets` writes
// them into a model, and the replay on that model reads the record as the clean payload's.
TEST(Sequencer, TheRecordsSoakTellsThePayloadsSensorOffsets) {
  const Eigen::Vector4d injected(0.3, -0.3, 0.25, -0.2);
  auto run = [](const std::string& fault, const std::string& name) {
    auto o = manual(0.0);
    if (!fault.empty()) o.faults["payload"] = sim::parseFaultSpec(fault);
    testing::RunningSim sim(o, "seq-" + name);
    const auto db = tmp(name + ".db");
    Bench b(sim, "[estimator]\nname = \"kalman\"\n", db);
    const auto out = b.run();
    EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
    b.rec.commit();
    return db;
  };
  const auto biased = run("offset0_c=0.3,offset1_c=-0.3,offset2_c=0.25,offset3_c=-0.2", "offsets");
  const auto clean = run("", "no-offsets");
  const auto model = estimator::ThermalModel::paperTable3();
  const auto told = analysis::recordSoakOffsets(biased, model);
  ASSERT_EQ(told.size(), 1u);
  const auto& o = told[0].offsets;
  ASSERT_TRUE(o.measured()) << o.problem;
  EXPECT_GE(o.samples, 55u);  // the 60 s soak at 1 s frames, those with a fresh reference
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(o.offset_c[i], injected[i], 3.0 * o.sd_c[i]) << i;
    EXPECT_GT(std::abs(o.applied_c[i]), 0.15) << i;
  }
  // The clean payload's soak: nothing worth taking off.
  const auto none = analysis::recordSoakOffsets(clean, model).at(0).offsets;
  ASSERT_TRUE(none.measured()) << none.problem;
  EXPECT_LT(none.applied_c.cwiseAbs().maxCoeff(), 0.05) << none.text(model);

  // The replay on the model with the offsets: the biased record read as the clean one's
  // (the same plant and noise, the offsets taken off: within the offsets' own error).
  const auto corrected = estimator::withSensorOffsets(model, o);
  estimator::EstimatorSettings kalman;
  kalman.name = "kalman";
  kalman.soak_offsets = false;  // the model's offsets only
  const auto on_clean = replayRecord(clean, model, kalman).at(0).replayed.rmse_c;
  const auto as_is = replayRecord(biased, model, kalman).at(0).replayed.rmse_c;
  const auto taken_off = replayRecord(biased, corrected, kalman).at(0).replayed.rmse_c;
  // Live, the bench took them off from the soak's end on (the default): its replay gives the
  // live estimate again, the soak's event with it.
  kalman.soak_offsets = true;
  const auto live = replayRecord(biased, model, kalman).at(0);
  EXPECT_LT(live.max_abs_difference_c, 1e-9);
  EXPECT_LT(std::abs(live.recorded.rmse_c - on_clean), 0.6 * std::abs(as_is - on_clean));
  ASSERT_FALSE(live.events.empty());
  EXPECT_NE(live.events.front().second.find("sensor offsets from the soak"), std::string::npos);
  {
    const record::RecordReader reader(biased);
    const auto events = reader.run(live.run_id).events;
    EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const record::Event& e) {
      return e.kind == "estimator" &&
             e.message.find("sensor offsets from the soak") != std::string::npos;
    }));
  }
  std::printf("RMSE: clean %.3f, with offsets %.3f, offsets taken off %.3f K\n", on_clean, as_is,
              taken_off);
  // 6.41 clean, 6.98 as it is, 6.66 K with the offsets taken off: a 60 s soak tells them to
  // about 0.015 K, and the filter reads the air from the nodes' differences about fifteen times
  // amplified, so a quarter of a kelvin stays (the suite's 120-300 s soaks do better, 8.11).
  EXPECT_LT(std::abs(taken_off - on_clean), 0.6 * std::abs(as_is - on_clean));
  std::printf("%s\n", o.text(model).c_str());

  // The command: per run, over all, the model written with them (and read back).
  const auto out = tmp("offsets-model.toml");
  std::filesystem::remove(out);
  const auto cli = tvac::testing::runCommand(std::string(TVAC_BENCH_EXE) + " model offsets " +
                                             biased + " --out " + out);
  EXPECT_EQ(cli.code, 0) << cli.output;
  EXPECT_NE(cli.output.find("over 1 run(s): sensor offsets from the soak"), std::string::npos)
      << cli.output;
  const auto written = estimator::loadModelFile(out);
  EXPECT_NEAR(written.model.parameters().sensor_offset_c[0], o.applied_c[0], 1e-12);
  const auto shown = tvac::testing::runCommand(std::string(TVAC_BENCH_EXE) + " model show " + out);
  EXPECT_NE(shown.output.find("sensor offsets (taken off the readings)"), std::string::npos)
      << shown.output;
  const auto missing = tvac::testing::runCommand(std::string(TVAC_BENCH_EXE) + " model offsets " +
                                                 biased + " --run 7");
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.output.find("7"), std::string::npos) << missing.output;
}

// Issue #24 item 3: the fixed-lag smoother as a live companion. Each frame gets its estimate
// lag_s later, recorded at the frame it is for (one row per sample, in sample order, the last
// lag_s from the frames there are at the test's end), scored then against that frame's
// reference; a replay of the record with the same estimator gives the same figures.
TEST(Sequencer, ALaggedCompanionRecordsEachEstimateAtTheFrameItIsFor) {
  testing::RunningSim sim(manual(), "seq-lagged");
  const auto db = tmp("seq-lagged.db");
  Bench b(sim,
          "[estimator]\nname = \"kalman\"\n[[companion]]\nname = \"kalman-lag\"\n"
          "label = \"lag30\"\nlag_s = 30\n",
          db);
  const auto out = b.run();
  ASSERT_EQ(out.state, RunState::kPassed) << out.reason;
  b.rec.commit();
  const record::RecordReader reader(db);
  const auto run = reader.run(1);
  const auto& lagged = run.companions.at("lag30");
  ASSERT_EQ(lagged.size(), run.samples.size());
  for (std::size_t k = 0; k < lagged.size(); ++k) {
    EXPECT_EQ(lagged[k].first, run.samples[k].t_s) << k;
    EXPECT_TRUE(std::isfinite(lagged[k].second)) << k;
  }
  // The companion's live figures: what a replay of the record with it gives.
  estimator::EstimatorSettings lag;
  lag.name = "kalman-lag";
  lag.kalman.lag_s = 30.0;
  lag.envelope_min_c = b.c.estimator.envelope_min_c;
  lag.envelope_max_c = b.c.estimator.envelope_max_c;
  const auto replay = replayRecord(db, b.c.model.model, lag).at(0);
  const auto& live = out.companions.at("lag30");
  EXPECT_NEAR(live.whole.rmse_c, replay.replayed.rmse_c, 1e-9);
  // A smoother over 30 s beats the live filter over the corner.
  std::printf("whole-run RMSE: kalman %.3f, lag 30 s %.3f K\n", out.estimate.whole.rmse_c,
              live.whole.rmse_c);
  EXPECT_LT(live.whole.rmse_c, out.estimate.whole.rmse_c);
}

// docs/estimator.md 8.12: a chamber that goes no colder than the profile's -20 °C, so the
// filter's overshoot at the corner leaves its envelope (-30 °C; -29.6 °C with the default
// filter, whose manoeuvre ends by itself, so the old one is flown): the estimate recorded at the
// edge, the events say so, and a replay of the record (its run settings' [chamber]) gives the
// live estimate again.
TEST(Sequencer, AnEstimateBeyondTheChambersRangeIsRecordedAtItsEdgeAndReplayedSo) {
  testing::RunningSim sim(manual(), "seq-envelope");
  const auto db = tmp("seq-envelope.db");
  // The filter whose manoeuvre holds its rate (the old default) overshoots the corner more.
  Bench b(sim,
          "[estimator]\nname = \"kalman\"\nmanoeuvre_rate_decay_s = 0\n[chamber]\n"
          "min_temperature_c = -20\n",
          db);
  const auto out = b.run();
  ASSERT_EQ(out.state, RunState::kPassed) << out.reason;
  b.rec.commit();
  EXPECT_EQ(b.c.estimator.envelope_min_c, -30.0);
  const record::RecordReader reader(db);
  const auto run = reader.run(1);
  double lowest = 0.0;
  for (const auto& x : run.samples) lowest = std::min(lowest, x.estimate_c);
  const auto left = std::count_if(run.events.begin(), run.events.end(), [](const auto& e) {
    return e.message.find("outside what the chamber can make") != std::string::npos;
  });
  ASSERT_GE(left, 1) << "the estimate never left the envelope: the test proves nothing (lowest "
                     << lowest << " °C)";
  EXPECT_EQ(lowest, -30.0);
  // The replay's settings without an envelope: it comes from the recorded campaign.
  auto kalman = b.c.estimator;
  kalman.envelope_min_c = kalman.envelope_max_c = std::numeric_limits<double>::quiet_NaN();
  const auto replay = replayRecord(db, b.c.model.model, kalman).at(0);
  EXPECT_LT(replay.max_abs_difference_c, 1e-9);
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

// A run's rows come back in the order they were written and only its own, however the runs'
// rows lie in the tables (the reader reads along the rowids between the run's first and last).
TEST(Recorder, AReaderGivesARunsOwnRowsInTheOrderTheyWereWritten) {
  const auto db = fresh(tmp("interleaved.db"));
  {
    Recorder rec(db);
    rec.setCampaign("interleaved", "", "", "", "", "");
    const auto a = rec.beginRun(0, "A", "builtin:test1", "", "", "", "kalman");
    const auto b = rec.beginRun(1, "B", "builtin:test1", "", "", "", "kalman");
    for (int k = 0; k < 30; ++k) {
      AlignedSample s;
      s.t_s = 100.0 - k;  // time runs backwards: rowid order is not time order
      s.reference_c = k;
      rec.sample(k % 3 == 0 ? b : a, s);
      rec.estimate(k % 3 == 0 ? b : a, s.t_s, "physical", 1000.0 + k);
    }
    rec.endRun(a, RunState::kPassed, "");
    rec.endRun(b, RunState::kPassed, "");
  }
  const record::RecordReader reader(db);
  for (const std::int64_t run : {1, 2}) {
    std::vector<double> seen, estimates;
    reader.forEachSample(run, [&](const record::Sample& x) { seen.push_back(x.reference_c); });
    reader.forEachEstimate(run, {}, [&](const record::RecordReader::EstimateRow& e) {
      estimates.push_back(e.estimate_c - 1000.0);
    });
    std::vector<double> want;
    for (int k = 0; k < 30; ++k) {
      if ((k % 3 == 0) == (run == 2)) want.push_back(k);
    }
    EXPECT_EQ(seen, want) << "run " << run;
    EXPECT_EQ(estimates, want) << "run " << run;
    EXPECT_EQ(reader.companionEstimates(run).at("physical").size(), want.size());
    // From the middle on, as the lab's sync asks: after a rowid, and after an offset.
    std::vector<double> rest;
    reader.forEachSample(
        run, [&](const record::Sample& x) { rest.push_back(x.reference_c); },
        record::RowsFrom{4, 0});
    EXPECT_EQ(rest, std::vector<double>(want.begin() + 4, want.end())) << "run " << run;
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
  // Why, then what the chamber reads back.
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'safe_state'"), 2);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'safe_state' AND message = 'the "
                  "chamber reads back air set point 22.00 °C, pressure set point 101.00 kPa "
                  "(loop 1 auto, loop 2 auto)'"),
            1);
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
  Bench b(sim, "[run]\nride_out_s = 20\n[safe_state]\nretry_s = 20\n", tmp("lost.db"));
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kError);
  EXPECT_NE(out.reason.find("chamber lost for more than 20"), std::string::npos) << out.reason;
  // The chamber is gone, so its safe state cannot be confirmed: said first, never silent.
  EXPECT_TRUE(out.reason.starts_with("SAFE STATE NOT CONFIRMED")) << out.reason;
  EXPECT_TRUE(out.safe_state_needed);
  EXPECT_FALSE(out.safe_state_confirmed);
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'safe_state'"), 1);
  // Tried at 0, 1, 3, 7 and 15 s after the abort (the back-off doubles), then given up at 20 s.
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'error' AND message LIKE 'safe state "
                  "not written: the chamber does not answer%trying again in %'"),
            4);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'error' AND message LIKE 'SAFE STATE "
                  "NOT CONFIRMED after 5 tries over 15 s: not written: the chamber does not "
                  "answer%'"),
            1);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM run_counts WHERE name = 'safe_state_confirmed' AND value "
                  "= 0"),
            1);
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

// The profile's disturbances act live: the heater override goes to the payload as HEAT (the
// frames report it: a known input), unknown heat on the mainboard as LOAD on its test load (not
// reported); a heat load on a node without a test load is not applied and says so. A companion
// estimator runs beside the primary on every frame.
TEST(Sequencer, TheProfilesDisturbancesAreCommandedToThePayloadAndACompanionRunsBeside) {
  testing::RunningSim sim(manual(), "seq-disturbances");
  Bench b(sim, "[[companion]]\nname = \"kalman\"\n", tmp("disturbances.db"));
  auto& d = b.c.tests.at(0).profile.disturbances;
  d.push_back({profiles::DisturbanceKind::kHeaterPower, "", 90.0, 30.0, 2.0, 0});
  d.push_back({profiles::DisturbanceKind::kHeatLoad, "mainboard", 150.0, 40.0, 1.0, 0});
  d.push_back({profiles::DisturbanceKind::kHeatLoad, "surface", 200.0, 10.0, 1.0, 0});
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'disturbance' AND message LIKE "
                  "'heater held at 2.00 W for 30 s%'"),
            1);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'disturbance' AND message LIKE "
                  "'test load on the mainboard at 1.00 W for 40 s%'"),
            1);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'fault' AND message LIKE "
                  "'heat_load on ''surface'' not applied%'"),
            1);
  // While held, every frame reports 2 W and the commanded bit; outside, the payload's own loop.
  const long held = count(b.rec, "SELECT COUNT(*) FROM samples WHERE t_s >= 92 AND t_s < 119");
  EXPECT_GT(held, 20);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM samples WHERE t_s >= 92 AND t_s < 119 AND "
                  "heater_w = 2.0 AND (status & 64) != 0"),
            held);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM samples WHERE (t_s < 89 OR t_s > 122) AND "
                  "(status & 64) != 0"),
            0);
  const long loaded = count(b.rec, "SELECT COUNT(*) FROM samples WHERE t_s >= 152 AND t_s < 189");
  EXPECT_GT(loaded, 30);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM samples WHERE t_s >= 152 AND t_s < 189 AND "
                  "(status & 128) != 0 AND heater_w != 1.0"),
            loaded);
  // The companion: one estimate per sample, its metrics beside the primary's.
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM estimates WHERE estimator = 'kalman'"),
            count(b.rec, "SELECT COUNT(*) FROM samples"));
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM metric_values WHERE series = 'estimate:kalman' AND "
                  "metric = 'rmse_c'"),
            2);
  ASSERT_EQ(out.companions.count("kalman"), 1u);
  EXPECT_GT(out.companions.at("kalman").whole.count, 100u);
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

// ---- freshness: a stream with no fresh, good reading is lost, whatever the reason ----

double real(Recorder& rec, const std::string& sql) {
  rec.commit();
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(rec.handle(), sql.c_str(), -1, &st, nullptr);
  double v = std::numeric_limits<double>::quiet_NaN();
  if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_type(st, 0) != SQLITE_NULL)
    v = sqlite3_column_double(st, 0);
  sqlite3_finalize(st);
  return v;
}

// Regression: a reference that answered garbage kept its last good value (10.653 °C from t = 90 s
// while the air fell to 2.7 °C) in the safety limits and the metrics, and the run never ended.
TEST(Sequencer, AReferenceAnsweringGarbageGoesStaleItsLimitActsAndTheRunEndsSafely) {
  auto o = manual();
  o.faults["reference"] = sim::parseFaultSpec("garbage_at_s=60");
  testing::RunningSim sim(o, "seq-ref-garbage");
  Bench b(sim,
          "[run]\nride_out_s = 10\n[[safety]]\nquantity = \"reference_c\"\nmin = -80\n"
          "action = \"warn\"\n",
          tmp("ref-garbage.db"), {{"reference", "reply_timeout_ms = 100"}});
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kError);  // exit 6
  EXPECT_NE(out.reason.find("reference without a fresh reading for more than 10 s"),
            std::string::npos)
      << out.reason;
  const double last = real(b.rec, "SELECT MAX(t_s) FROM readings WHERE device = 'reference'");
  EXPECT_NEAR(last, 60.0, 1.01);
  // Stale once its bound (3 s) has passed, seen at the next tick.
  const double stale_at =
      real(b.rec, "SELECT t_s FROM events WHERE kind = 'stale' AND message LIKE 'reference:%'");
  EXPECT_GT(stale_at, last + 3.0);
  EXPECT_LE(stale_at, last + 3.0 + 1.0 + 1e-9);
  // The limit on the reference acts on a value it no longer has.
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'alarm' AND message LIKE "
                  "'safety limit reference_c >= -80 (warn) crossed: no fresh reference reading%'"),
            1);
  // Ridden out for ride_out_s, then the safe state, confirmed by the chamber.
  const double end_at = real(b.rec, "SELECT MAX(t_s) FROM events WHERE kind = 'safe_state'");
  EXPECT_GT(end_at, last + 10.0);
  EXPECT_LE(end_at, last + 10.0 + 1.0 + 1e-9);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'safe_state' AND message LIKE "
                  "'the chamber reads back air set point 20.00 °C%'"),
            1);
  // No stale reference entered a sample (and so the metrics).
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM samples WHERE reference_c IS NOT NULL AND "
                  "t_s - reference_t_s > 3.0"),
            0);
  EXPECT_EQ(static_cast<long>(out.estimate.whole.count),
            count(b.rec, "SELECT COUNT(*) FROM samples WHERE reference_c IS NOT NULL"));
  EXPECT_GE(b.in.reference->counters().bad_replies, 3u);
}

// Regression: a chamber whose readings stopped at t = 24 s never caused an abort.
TEST(Sequencer, AChamberThatStallsWithItsLineOpenIsLostAndTheRunEndsInAnError) {
  auto o = manual();
  o.faults["chamber"] = sim::parseFaultSpec("mute_at_s=60");
  testing::RunningSim sim(o, "seq-chamber-mute");
  Bench b(sim,
          "[run]\nride_out_s = 8\n[safe_state]\nretry_s = 5\n[[safety]]\nquantity = "
          "\"air_c\"\nmin = -60\naction = \"warn\"\n",
          tmp("chamber-mute.db"), {{"chamber", "reply_timeout_ms = 50"}});
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kError);
  EXPECT_NE(out.reason.find("chamber without a fresh reading for more than 8 s"), std::string::npos)
      << out.reason;
  // The chamber cannot confirm a safe state it does not hear: said, as an error, never silent.
  EXPECT_TRUE(out.reason.starts_with("SAFE STATE NOT CONFIRMED")) << out.reason;
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'error' AND message LIKE "
                  "'SAFE STATE NOT CONFIRMED after % tries%: not written:%'"),
            1);
  const double last = real(b.rec, "SELECT MAX(t_s) FROM readings WHERE device = 'chamber'");
  const double stale_at =
      real(b.rec, "SELECT t_s FROM events WHERE kind = 'stale' AND message LIKE 'chamber:%'");
  EXPECT_GT(stale_at, last + 3.0);
  EXPECT_LE(stale_at, last + 4.0 + 1e-9);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'alarm' AND message LIKE "
                  "'%air_c >= -60 (warn) crossed: no fresh chamber reading%'"),
            1);
  const double end_at = real(b.rec, "SELECT MAX(t_s) FROM events WHERE kind = 'safe_state'");
  EXPECT_LE(end_at, last + 8.0 + 1.0 + 1e-9);
}

TEST(Sequencer, APayloadThatStopsSendingWithItsLineOpenIsLost) {
  auto o = manual();
  o.faults["payload"] = sim::parseFaultSpec("mute_at_s=100");
  testing::RunningSim sim(o, "seq-payload-mute");
  Bench b(sim, "[run]\nride_out_s = 10\n", tmp("payload-mute.db"));
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kError);
  EXPECT_NE(out.reason.find("payload without a fresh reading for more than 10 s"),
            std::string::npos)
      << out.reason;
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'stale' AND message LIKE "
                  "'payload: no fresh reading for%'"),
            1);
}

// An upset that clears: stale, then fresh, the run goes on and passes, and the metrics hold
// exactly the samples whose reference was fresh.
TEST(Sequencer, AReferenceUpsetThatClearsIsFreshAgainAndNoStaleValueEntersTheMetrics) {
  auto o = manual();
  o.faults["reference"] = sim::parseFaultSpec("garbage_at_s=100,garbage_for_s=12");
  testing::RunningSim sim(o, "seq-ref-clears");
  Bench b(sim, "[run]\nride_out_s = 30\n", tmp("ref-clears.db"),
          {{"reference", "reply_timeout_ms = 100"}});
  std::vector<Progress> seen;
  b.on_progress = [&](const Progress& p) { seen.push_back(p); };
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'stale'"), 1);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'fresh' AND message LIKE "
                  "'reference: fresh again after%'"),
            1);
  // Samples from the bound after the upset struck until it cleared carry no reference.
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM samples WHERE t_s > 103.5 AND t_s < 112 AND "
                  "reference_c IS NOT NULL"),
            0);
  EXPECT_GT(count(b.rec,
                  "SELECT COUNT(*) FROM samples WHERE t_s > 114 AND "
                  "reference_c IS NOT NULL"),
            100);
  // The metrics are those of the samples with a reference: recomputed here from the record.
  EXPECT_EQ(static_cast<long>(out.estimate.whole.count),
            count(b.rec, "SELECT COUNT(*) FROM samples WHERE reference_c IS NOT NULL"));
  const double rmse = std::sqrt(
      real(b.rec,
           "SELECT AVG((reference_c - estimate_c) * (reference_c - estimate_c)) FROM samples WHERE "
           "reference_c IS NOT NULL"));
  EXPECT_NEAR(out.estimate.whole.rmse_c, rmse, 1e-9);
  // The operator saw it: the progress named the stale instrument while it lasted.
  bool shown = false;
  for (const auto& p : seen) {
    for (const auto& st : p.instruments) {
      if (st.role == "reference" && st.stale)
        shown = p.stale == std::vector<std::string>{"reference"};
    }
  }
  EXPECT_TRUE(shown);
}

TEST(Sequencer, ARestartedGaugeAndReadoutHaveTheirSettingsRestoredAndTheRunPasses) {
  auto o = manual();
  o.faults["gauge"] = sim::parseFaultSpec("power_cycle_at_s=80");
  o.faults["reference"] = sim::parseFaultSpec("power_cycle_at_s=150");
  testing::RunningSim sim(o, "seq-power-cycle");
  Bench b(sim, "", tmp("power-cycle.db"));
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'link' AND message LIKE "
                  "'gauge: the device had lost its settings%'"),
            1);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'link' AND message LIKE "
                  "'reference: the device had lost its settings%'"),
            1);
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM events WHERE kind = 'stale'"), 0);
}

// ---- the safe state, against each Profile End Action of the F4T ----

class SafeStateEndAction : public ::testing::TestWithParam<std::string> {};

TEST_P(SafeStateEndAction, TheSafeSetPointsAreWhatTheChamberReadsBack) {
  auto o = manual();
  o.faults["chamber"] = sim::parseFaultSpec("end_action=" + GetParam());
  testing::RunningSim sim(o, "seq-end-" + GetParam());
  {
    // An operator left the controller's own profile 1 running (15 °C, 90 kPa).
    drivers::WatlowF4t f4t(drivers::makeTransport(drivers::parseConnection(sim.link("chamber"))));
    ASSERT_TRUE(f4t.configure().ok());
    ASSERT_TRUE(f4t.profile(drivers::ProfileAction::kStart, 1, 1).ok());
  }
  Bench b(sim, "[safe_state]\ntemperature_c = 22.0\npressure_kpa = 101.0\n",
          tmp("end-" + GetParam() + ".db"));
  b.on_progress = [&](const Progress& p) {
    if (p.elapsed_s >= 30.0) b.control.abort = true;
  };
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kAborted) << out.reason;
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'safe_state' AND message = 'the "
                  "chamber reads back air set point 22.00 °C, pressure set point 101.00 kPa "
                  "(loop 1 auto, loop 2 auto)'"),
            1);
  drivers::WatlowF4t probe(drivers::makeTransport(drivers::parseConnection(sim.link("chamber"))));
  ASSERT_TRUE(probe.configure().ok());
  EXPECT_FLOAT_EQ(*probe.readFloat(2782), 22.0f);
  EXPECT_FLOAT_EQ(*probe.readFloat(2942), 101.0f);
  EXPECT_EQ(*probe.readRegister(2730), 10);  // auto
  EXPECT_EQ(*probe.readRegister(2890), 10);
  EXPECT_EQ(*probe.readRegister(16568), 0);  // no profile running
}

// The trap the order avoids, on the same simulated controller: set points first, then the
// profile terminated, and its end action decides what the chamber holds.
TEST_P(SafeStateEndAction, SetPointsWrittenBeforeTheProfileEndsAreOverriddenByItsEndAction) {
  auto o = manual();
  o.faults["chamber"] = sim::parseFaultSpec("end_action=" + GetParam());
  testing::RunningSim sim(o, "end-trap-" + GetParam());
  drivers::WatlowF4t f4t(drivers::makeTransport(drivers::parseConnection(sim.link("chamber"))));
  ASSERT_TRUE(f4t.configure().ok());
  ASSERT_TRUE(f4t.activate().ok());
  ASSERT_TRUE(f4t.setTemperature(-5.0).ok());
  ASSERT_TRUE(f4t.profile(drivers::ProfileAction::kStart, 1, 1).ok());
  ASSERT_TRUE(f4t.setTemperature(22.0).ok());
  ASSERT_TRUE(f4t.profile(drivers::ProfileAction::kTerminate).ok());
  const float sp = *f4t.readFloat(2782);
  const auto mode = *f4t.readRegister(2730);
  if (GetParam() == "user") {
    EXPECT_FLOAT_EQ(sp, -5.0f);  // back to before the profile
  } else if (GetParam() == "hold") {
    EXPECT_FLOAT_EQ(sp, 15.0f);  // the profile's last set point
  } else {
    EXPECT_EQ(mode, 62);  // control off
  }
}

INSTANTIATE_TEST_SUITE_P(EndActions, SafeStateEndAction, ::testing::Values("user", "off", "hold"));

TEST(Sequencer, AnEspecChamberIsLeftInConstantAtTheSafeSetPointAndSaysSo) {
  auto o = manual();
  o.drivers["chamber"] = "espec";
  testing::RunningSim sim(o, "seq-espec-safe");
  Bench b(sim, "[safe_state]\ntemperature_c = 21.5\n", tmp("espec-safe.db"),
          {{"chamber", "driver = \"espec\""}});
  b.on_progress = [&](const Progress& p) {
    if (p.elapsed_s >= 20.0) b.control.abort = true;
  };
  const auto out = b.run();
  EXPECT_EQ(out.state, RunState::kAborted) << out.reason;
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'safe_state' AND message = "
                  "'the chamber reads back air set point 21.50 °C (CONSTANT)'"),
            1);
}

// ---- falling behind: a run the bench cannot follow is not a pass ----

/// A lockstep clock on which every tick's work takes `work_s` of bench time: past tick_s, the
/// bench cannot follow its schedule.
class BusyClock final : public Clock {
 public:
  BusyClock(double work_s, std::function<void(double)> on_advance)
      : work_s_(work_s), on_advance_(std::move(on_advance)) {}
  double now_s() const override { return t_s_; }
  void sleepUntil(double t_s) override {
    t_s_ = std::max(t_s, t_s_ + work_s_);
    on_advance_(t_s_);
  }
  double realSecondsUntil(double) const override { return 0.0; }
  double realNow_s() const override { return t_s_; }
  bool lockstep() const override { return true; }

 private:
  double work_s_;
  std::function<void(double)> on_advance_;
  double t_s_ = 0.0;
};

TEST(Sequencer, ARunTheBenchCannotFollowIsInvalidNeverAPassNorAnInstrumentError) {
  // Regression: above about 2000x the profile stretched in simulated time (2.8x at 5000x) and
  // every test still passed; then it ended as an instrument error (exit 6), which it is not.
  testing::RunningSim sim(manual(), "seq-behind");
  Bench b(sim, "[[limit]]\nmetric = \"rmse_c\"\nmax = 100\n", tmp("behind.db"));
  BusyClock clock(1.05, [&](double t) { sim.advanceTo(t); });  // 5 % more work than a tick
  Sequencer seq(b.c, b.in, b.rec, clock, b.control, {});
  const auto out = seq.runTest(0);
  EXPECT_EQ(out.state, RunState::kInvalid);
  EXPECT_NEAR(out.stretch, 0.05, 0.005);
  EXPECT_NE(out.reason.find("invalid (overload): the bench fell behind its clock: the profile "
                            "took 5.0 % longer"),
            std::string::npos)
      << out.reason;
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM events WHERE kind = 'fault' AND message LIKE "
                  "'the bench is % s behind its schedule%'"),
            1);
  // The record keeps what it counted: how far behind, and the frames its time should have had.
  EXPECT_EQ(count(b.rec, "SELECT COUNT(*) FROM runs WHERE state = 'invalid'"), 1);
  EXPECT_EQ(count(b.rec,
                  "SELECT COUNT(*) FROM run_counts WHERE name = 'stretch' AND value BETWEEN "
                  "0.045 AND 0.055"),
            1);
  EXPECT_EQ(count(b.rec, "SELECT value FROM run_counts WHERE name = 'frames_expected'"),
            static_cast<long>(out.frames_expected));
  EXPECT_GE(out.frames_expected, out.samples);
}

TEST(Sequencer, ATickThatTakesMostOfItsTimeIsStillFollowed) {
  testing::RunningSim sim(manual(), "seq-busy");
  Bench b(sim, "[[limit]]\nmetric = \"rmse_c\"\nmax = 100\n", tmp("busy.db"));
  BusyClock clock(0.9, [&](double t) { sim.advanceTo(t); });
  Sequencer seq(b.c, b.in, b.rec, clock, b.control, {});
  const auto out = seq.runTest(0);
  EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
  EXPECT_EQ(out.stretch, 0.0);
}

}  // namespace
}  // namespace tvac::bench

namespace tvac::bench {
namespace {

// A glitch with a valid checksum (one frame's surface reading 15 K off) is gated by the live
// Kalman filter: one event when it is left out, one when the sensor is taken again, both in the
// record; the replay of the record gates it the same way and lists both. Against the same run
// without the glitch, the gated estimate moves by at most 3 K (one surface reading fewer in the
// middle of the ascent), the ungated one (gate_sd = 0) by several times that.
TEST(Sequencer, AGlitchOnOneFrameIsGatedLiveRecordedAndGatedAgainInReplay) {
  auto run = [](const std::string& fault, const std::string& name, const std::string& extra = "") {
    auto o = manual();
    if (!fault.empty()) o.faults["payload"] = sim::parseFaultSpec(fault);
    testing::RunningSim sim(o, "seq-" + name);
    Bench b(sim, "[estimator]\nname = \"kalman\"\n" + extra, tmp(name + ".db"));
    const auto out = b.run();
    EXPECT_EQ(out.state, RunState::kPassed) << out.reason;
    return tmp(name + ".db");
  };
  const auto db = run("spike_at_s=200,spike_sensor=3,spike_c=15", "payload-spike");
  const auto clean = run("", "payload-no-spike");
  const auto ungated =
      run("spike_at_s=200,spike_sensor=3,spike_c=15", "payload-spike-ungated", "gate_sd = 0\n");
  sqlite3* rec = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &rec), SQLITE_OK);
  auto query = [&](const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(rec, sql.c_str(), -1, &st, nullptr);
    long n = -1;
    if (sqlite3_step(st) == SQLITE_ROW) n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return n;
  };
  auto events = [&](const std::string& like) {
    return query("SELECT COUNT(*) FROM events WHERE kind = 'estimator' AND message LIKE '" + like +
                 "'");
  };
  EXPECT_EQ(events("reading of surface % sd off its prediction: left out (gated)%"), 1);
  EXPECT_EQ(events("surface taken again after 1 gated reading%"), 1);
  for (const auto& [path, alias] : {std::pair{clean, "clean"}, std::pair{ungated, "ungated"}}) {
    ASSERT_EQ(sqlite3_exec(rec, ("ATTACH DATABASE '" + path + "' AS " + alias).c_str(), nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
  }
  // The largest departure from the clean run, K x 1000 (the query returns a whole number).
  auto departure = [&](const std::string& schema) {
    return query("SELECT CAST(1000 * max(abs(a.estimate_c - b.estimate_c)) AS INTEGER) FROM " +
                 schema + ".samples a JOIN clean.samples b ON b.t_s = a.t_s");
  };
  const long gated_mk = departure("main"), ungated_mk = departure("ungated");
  EXPECT_LE(gated_mk, 3000);
  EXPECT_GE(ungated_mk, 3 * gated_mk) << "gated " << gated_mk << " mK, ungated " << ungated_mk;
  EXPECT_EQ(query("SELECT COUNT(*) FROM ungated.events WHERE kind = 'estimator' AND message LIKE "
                  "'%gated%'"),
            0);
  sqlite3_close(rec);
  // Replay re-runs the filter over the recorded frames: the same two events.
  const auto r = tvac::testing::runCommand(std::string(TVAC_BENCH_EXE) + " replay " + db +
                                           " --estimator kalman");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("left out (gated)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("surface taken again after 1 gated reading"), std::string::npos)
      << r.output;
  // An export of the record replays as a log: the same glitch, gated the same way.
  const auto dir = tmp("payload-spike-export");
  std::filesystem::remove_all(dir);
  const auto e =
      tvac::testing::runCommand(std::string(TVAC_BENCH_EXE) + " export " + db + " --out " + dir);
  ASSERT_EQ(e.code, 0) << e.output;
  const auto l = tvac::testing::runCommand(std::string(TVAC_BENCH_EXE) + " replay " + dir +
                                           "/run-1.csv --estimator kalman");
  EXPECT_EQ(l.code, 0) << l.output;
  EXPECT_NE(l.output.find("surface taken again after 1 gated reading"), std::string::npos)
      << l.output;
}

}  // namespace
}  // namespace tvac::bench
