#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "analysis/identify_data.h"
#include "analysis/log_csv.h"
#include "analysis/offline.h"
#include "analysis/replay.h"
#include "common/input_error.h"
#include "estimator/dob_estimator.h"
#include "estimator/io/model_file.h"
#include "profiles/profile_file.h"

namespace tvac::analysis {
namespace {

std::string tempPath(const std::string& name) {
  return (std::filesystem::path(testing::TempDir()) / name).string();
}

std::string writeFile(const std::string& name, const std::string& text) {
  const auto path = tempPath(name);
  std::ofstream(path) << text;
  return path;
}

TEST(Log, WrittenLogReadsBackSampleForSample) {
  const auto model = estimator::defaultModelFile();
  const auto profile = profiles::loadProfile("builtin:test2");
  const twin::TwinConfig config;
  std::vector<twin::TwinSample> direct;
  twin::runTwin(profile, model.model, config,
                [&](const twin::TwinSample& s) { direct.push_back(s); });
  const auto path = tempPath("roundtrip.csv");
  EXPECT_EQ(simulateToLog(profile, "builtin:test2", model, config, path), direct.size());

  LogReader reader(path, 4);
  EXPECT_EQ(reader.metadata().at("profile"), "Test II");
  EXPECT_EQ(reader.metadata().at("sample_period_s"), "4");
  LogRow row;
  std::size_t i = 0;
  while (reader.next(row)) {
    ASSERT_LT(i, direct.size());
    EXPECT_NEAR(row.t_s, direct[i].t_s, 5e-4);
    EXPECT_EQ(row.segment, direct[i].segment);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(row.node_c[k], direct[i].node_c[k], 5e-5);
    EXPECT_NEAR(row.heater_w, direct[i].heater_w, 5e-5);
    EXPECT_NEAR(row.reference_c, direct[i].reference_c, 5e-5);
    ++i;
  }
  EXPECT_EQ(i, direct.size());
}

TEST(Log, ReplayEqualsAnIndependentComputationFromTheSamples) {
  const auto model = estimator::defaultModelFile();
  const auto path = tempPath("independent.csv");
  simulateToLog(profiles::loadProfile("builtin:test1"), "builtin:test1", model, twin::TwinConfig{},
                path);
  ReplayOptions options;
  options.settle_s = 300.0;
  const auto r = replayLog(path, model.model, options);

  // Independently: read every row, run the estimator, and compute the metrics in two passes.
  LogReader reader(path, 4);
  estimator::DobT4Estimator est(model.model, options.estimator, 4.0,
                                estimator::SensorVariant::kPhysical, "physical");
  std::vector<double> t, ref, raw, e_hat;
  LogRow row;
  while (reader.next(row)) {
    Eigen::Vector4d y(row.node_c[0], row.node_c[1], row.node_c[2], row.node_c[3]);
    t.push_back(row.t_s);
    ref.push_back(row.reference_c);
    raw.push_back(y[3]);
    e_hat.push_back(est.step(row.heater_w, y));
  }
  auto check = [&](const std::vector<double>& value, const estimator::ErrorMetrics& m,
                   double t_from) {
    double n = 0, sum = 0, sum2 = 0, mx = -1e300, mn = 1e300, mr = 0, mv = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] < t_from) continue;
      const double e = ref[i] - value[i];
      n += 1, sum += e, sum2 += e * e, mx = std::max(mx, e), mn = std::min(mn, e);
      mr += ref[i], mv += value[i];
    }
    mr /= n, mv /= n;
    double sxx = 0, sxy = 0, syy = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] < t_from) continue;
      sxx += (ref[i] - mr) * (ref[i] - mr);
      sxy += (ref[i] - mr) * (value[i] - mv);
      syy += (value[i] - mv) * (value[i] - mv);
    }
    EXPECT_EQ(m.count, static_cast<std::size_t>(n));
    EXPECT_NEAR(m.max_c, mx, 1e-12);
    EXPECT_NEAR(m.min_c, mn, 1e-12);
    EXPECT_NEAR(m.mean_c, sum / n, 1e-9);
    EXPECT_NEAR(m.rmse_c, std::sqrt(sum2 / n), 1e-9);
    EXPECT_NEAR(m.slope, sxy / sxx, 1e-9);
    EXPECT_NEAR(m.intercept_c, mv - sxy / sxx * mr, 1e-8);
    EXPECT_NEAR(m.r2, sxy * sxy / (sxx * syy), 1e-9);
  };
  check(raw, r.raw.whole, -1.0);
  check(e_hat, r.estimate.whole, -1.0);
  check(e_hat, r.estimate.settled, 300.0);
  EXPECT_EQ(r.samples, t.size());
  EXPECT_EQ(r.test_name, "Test I");
  EXPECT_EQ(r.segment_names.at(1), "ascent");
  // The estimate beats the raw surface reading on this test.
  EXPECT_LT(r.estimate.whole.rmse_c, r.raw.whole.rmse_c);
}

TEST(Log, ReplayWritesTheEstimateSeries) {
  const auto path = writeFile("tiny.csv",
                              "# tvac-log/1\n"
                              "t_s,T0_c,T1_c,T2_c,T3_c,heater_w,T4_ref_c\n"
                              "0,1,1,1,1,0,1\n4,1,1,1,1,0,1\n8,1,1,1,1,0,1\n");
  ReplayOptions o;
  o.series_path = tempPath("tiny-series.csv");
  const auto r = replayLog(path, estimator::ThermalModel::paperTable3(), o);
  EXPECT_EQ(r.samples, 3u);
  EXPECT_DOUBLE_EQ(r.period_s, 4.0);
  std::ifstream in(o.series_path);
  std::string line;
  int data = 0;
  while (std::getline(in, line)) data += !line.empty() && line[0] != '#' && line[0] != 't';
  EXPECT_EQ(data, 3);
  EXPECT_NEAR(r.estimate.whole.max_c, 0.0, 1e-9);  // constant 1 °C everywhere: exact
}

void expectLogError(const std::string& text, int line, const std::string& column,
                    const std::string& fragment) {
  const auto path = writeFile("bad.csv", text);
  try {
    replayLog(path, estimator::ThermalModel::paperTable3(), ReplayOptions{});
    FAIL() << "accepted: " << fragment;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), column) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Log, MalformedLogsNameLineAndColumn) {
  const std::string head = "t_s,T0_c,T1_c,T2_c,T3_c,heater_w,T4_ref_c\n";
  expectLogError(head + "0,1,1,1,1,0,1\n4,1,1,x,1,0,1\n", 3, "T2_c", "not a number: 'x'");
  expectLogError(head + "0,1,1,1,1,0,1\n4,1,1,1\n", 3, "", "truncated");
  expectLogError(head + "0,1,1,1,1,0,1,7\n", 2, "", "more fields");
  expectLogError("t_s,T0_c,T1_c,T2_c,heater_w,T4_ref_c\n0,1,1,1,0,1\n", 1, "T3_c",
                 "no such column");
  expectLogError(head + "0,1,1,1,1,0,1\n4,1,1,1,1,0,1\n3.5,1,1,1,1,0,1\n", 4, "t_s", "goes back");
  expectLogError(head + "0,1,1,1,1,0,1\n4,1,1,1,1,0,1\n4,1,1,2,1,0,1\n", 4, "t_s",
                 "two different rows at 4.000000 s");
  expectLogError(head + "0,1,1,1,1,0,1\n", 2, "", "one sample");
  expectLogError(head + "0,,1,1,1,0,1\n4,nan,1,1,1,0,1\n", 0, "T0_c", "never measured");
  expectLogError("", 0, "", "empty");
  expectLogError(head, 1, "", "no samples");
  expectLogError("# tvac-log/9\n" + head, 1, "", "unsupported log format");
}

// Regression: an empty field was refused ("'T0_c': not a number: ''"), and with nan written
// instead the DOB returned NaN from the first gap to the end of the log, exiting 0 unsaid.
TEST(Log, MissingValuesAndRowsAreEstimatedThroughAsLiveAndCounted) {
  const auto model = estimator::defaultModelFile();
  const auto full = tempPath("full.csv");
  simulateToLog(profiles::loadProfile("builtin:test1"), "builtin:test1", model, twin::TwinConfig{},
                full);
  // The same log with values missing (empty and nan) and a minute of rows left out.
  std::ifstream in(full);
  std::string text, line;
  int row = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.starts_with("t_s")) {
      text += line + "\n";
      continue;
    }
    ++row;
    if (row >= 100 && row < 115) continue;  // 15 rows, 60 s at 4 s
    std::vector<std::string> f;
    std::size_t start = 0;
    while (true) {
      const auto c = line.find(',', start);
      f.push_back(line.substr(start, c == std::string::npos ? std::string::npos : c - start));
      if (c == std::string::npos) break;
      start = c + 1;
    }
    if (row % 10 == 3) f[2] = "";     // T0_c empty
    if (row % 10 == 7) f[5] = "nan";  // T3_c nan
    if (row % 25 == 11) f[7] = "";    // no reference
    std::string out;
    for (std::size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    text += out + "\n";
  }
  const auto gappy = writeFile("gappy.csv", text);
  for (const std::string name : {"physical", "paper", "kalman", "rts"}) {
    SCOPED_TRACE(name);
    ReplayOptions o;
    o.estimator.name = name;
    const auto r = replayLog(gappy, model.model, o);
    EXPECT_EQ(r.missing_samples, 15u);
    EXPECT_GT(r.missing_values, 50u);
    EXPECT_TRUE(std::isfinite(r.estimate.whole.rmse_c));
    EXPECT_TRUE(std::isfinite(r.raw.whole.rmse_c));
    // Against the full log's own figure: the gaps cost little, and never poison the rest.
    const auto ref = replayLog(full, model.model, o);
    EXPECT_LE(r.estimate.settled.rmse_c, 1.15 * ref.estimate.settled.rmse_c + 0.2);
    EXPECT_GT(r.estimate.settled.count, ref.estimate.settled.count * 8 / 10);
  }
}

// Issue #32: a log as a real logger writes it (1 s frames each stamped up to 40 % of a period
// off its nominal instant, a few per cent of rows written twice, 2 s frames from half-way)
// replays with every estimator, says what it did, and scores as the same flight sampled evenly.
// Both logs are taken from one run of the twin at 0.1 s, so each row is what the payload read at
// its own time. The flight is noise-free: with noise, which rows a log takes moves the score by
// more than the bound (an even log 0.4 s later scores up to 1.2 K apart, the observer, and 0.5 K,
// the filter), so only a noise-free flight shows what the time stamps alone do.
TEST(Log, AJitteredLogWithRepeatsAndAPeriodSwitchScoresAsTheFlightSampledEvenly) {
  const auto model = estimator::defaultModelFile();
  twin::TwinConfig config;
  config.sample_period_s = 0.1;
  config.sensor_noise_c = config.sensor_quantum_c = config.probe_noise_c = 0.0;
  config.gauge_noise_fraction = 0.0;
  const auto fine_path = tempPath("fine.csv");
  simulateToLog(profiles::loadProfile("builtin:test1"), "builtin:test1", model, config, fine_path);
  std::ifstream in(fine_path);
  std::string head, line;
  std::vector<std::string> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.starts_with("t_s")) {
      head += line.starts_with("# sample_period_s") ? "# sample_period_s: 1\n" : line + "\n";
    } else {
      rows.push_back(line);
    }
  }
  ASSERT_GT(rows.size(), 10000u);
  // Nominal instants: every 1 s to half-way, every 2 s after; a row index is 10 per second.
  const int last = static_cast<int>(rows.size()) - 1;
  std::vector<int> nominal;
  for (int i = 0; i <= last; i += i < last / 2 ? 10 : 20) nominal.push_back(i);
  std::string even = head, jittered = head;
  std::uint64_t state = 12345;
  auto uniform = [&] {  // xorshift: the test's own generator, the same on every machine
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  std::size_t repeats = 0;
  int previous = -1;
  for (std::size_t k = 0; k < nominal.size(); ++k) {
    even += rows[static_cast<std::size_t>(nominal[k])] + "\n";
    const int period_rows = nominal[k] < last / 2 ? 10 : 20;
    int i = nominal[k] + static_cast<int>(std::lround((uniform() - 0.5) * 0.8 * period_rows));
    i = std::clamp(i, previous + 1, last);
    if (i <= previous) break;
    jittered += rows[static_cast<std::size_t>(i)] + "\n";
    if (uniform() < 0.03) {
      jittered += rows[static_cast<std::size_t>(i)] + "\n";
      ++repeats;
    }
    previous = i;
  }
  const auto even_path = writeFile("even.csv", even);
  const auto jittered_path = writeFile("jittered.csv", jittered);
  ASSERT_GT(repeats, 20u);
  for (const std::string name : {"physical", "paper", "kalman", "rts"}) {
    SCOPED_TRACE(name);
    ReplayOptions o;
    o.estimator.name = name;
    const auto a = replayLog(even_path, model.model, o);
    const auto b = replayLog(jittered_path, model.model, o);
    ReplayOptions forced = o;  // the control: the same log taken as evenly spaced 1 s steps
    forced.period_s = 1.0;
    const auto c = replayLog(jittered_path, model.model, forced);
    EXPECT_EQ(b.repeated_rows, repeats);
    EXPECT_EQ(b.missing_samples, 0u);
    EXPECT_LT(b.min_step_s, 0.45);
    EXPECT_GT(b.max_step_s, 2.5);
    EXPECT_NEAR(b.estimate.settled.rmse_c, a.estimate.settled.rmse_c, 0.05);
    EXPECT_NEAR(b.estimate.whole.rmse_c, a.estimate.whole.rmse_c, 0.05);
    if (name != "paper") {
      EXPECT_GT(c.estimate.settled.rmse_c, b.estimate.settled.rmse_c + 1.0);
    }
    std::printf(
        "%-8s RMSE whole / settled: even %.3f / %.3f, jittered %.3f / %.3f, jittered "
        "taken as even %.3f / %.3f K\n",
        name.c_str(), a.estimate.whole.rmse_c, a.estimate.settled.rmse_c, b.estimate.whole.rmse_c,
        b.estimate.settled.rmse_c, c.estimate.whole.rmse_c, c.estimate.settled.rmse_c);
  }
}

TEST(Log, AByteOrderMarkIsNotPartOfTheFirstColumnsName) {
  // Regression: "'t_s': the header has no such column".
  const auto path = writeFile(
      "bom.csv", "\xEF\xBB\xBFt_s,T0_c,T1_c,T2_c,T3_c,heater_w,T4_ref_c\n0,1,1,1,1,0,1\n");
  LogReader reader(path, 4);
  LogRow row;
  ASSERT_TRUE(reader.next(row));
  EXPECT_EQ(row.t_s, 0.0);
}

TEST(Log, AReaderThatRefusesItsFileClosesIt) {
  // Regression: 2000 bad opens left 2000 open descriptors.
  const auto path = writeFile("no-header.csv", "# only a comment\n");
  auto descriptors = [] {
    return std::distance(std::filesystem::directory_iterator("/proc/self/fd"),
                         std::filesystem::directory_iterator());
  };
  const auto before = descriptors();
  for (int i = 0; i < 2000; ++i) EXPECT_THROW(LogReader(path, 4), InputError);
  EXPECT_LE(descriptors(), before + 2);
}

TEST(Log, MissingLogNamesThePath) {
  EXPECT_THROW(replayLog("/nonexistent.csv", estimator::ThermalModel::paperTable3(), {}),
               InputError);
}

}  // namespace
}  // namespace tvac::analysis

namespace tvac::analysis {
namespace {

// The estimators side by side on the shipped Test I-III on the offline twin (model 20 % off,
// noise, quantisation, Test III's disturbances): the Kalman filter beats the paper's observer,
// the smoother beats both. Margins are a third of the measured gaps (docs/estimator.md).
TEST(Estimators, OnSimulatedTestsOneToThreeTheKalmanFilterBeatsTheObserverAndTheSmootherBoth) {
  OfflineOptions o;
  o.out_dir = (std::filesystem::path(::testing::TempDir()) / "estimators").string();
  const auto model = estimator::defaultModelFile();
  const auto logs = runOffline(o, model, [](const std::string&) {});
  auto average = [&](const std::string& name) {
    std::vector<estimator::ErrorMetrics> whole;
    for (const auto& r : logs) {
      ReplayOptions ro;
      ro.estimator.name = name;
      whole.push_back(replayLog(r.log_path, model.model, ro).estimate.whole);
    }
    return estimator::averageOverTests(whole);
  };
  const auto dob = average("physical"), kf = average("kalman"), rts = average("rts");
  EXPECT_LT(kf.rmse_c, dob.rmse_c - 1.5) << kf.rmse_c << " vs " << dob.rmse_c;
  EXPECT_GT(kf.r2, dob.r2 + 0.08) << kf.r2 << " vs " << dob.r2;
  EXPECT_LT(rts.rmse_c, kf.rmse_c - 1.0) << rts.rmse_c << " vs " << kf.rmse_c;
  EXPECT_GT(rts.r2, kf.r2 + 0.02) << rts.r2 << " vs " << kf.r2;
  std::printf("AVG RMSE / R²: observer %.2f / %.3f, Kalman %.2f / %.3f, smoother %.2f / %.3f\n",
              dob.rmse_c, dob.r2, kf.rmse_c, kf.r2, rts.rmse_c, rts.r2);
}

}  // namespace
}  // namespace tvac::analysis

namespace tvac::analysis {
namespace {

// A log with lost frames (20 % at random and a 120 s gap, written as empty fields) replays with
// every estimator to a finite estimate on every scored sample, as live: the observer holds the
// last readings, the filter and the smoother predict through; the summary counts the rows.
TEST(Log, ALogWithGapsReplaysToAFiniteEstimateWithEveryEstimator) {
  const auto model = estimator::defaultModelFile();
  const auto profile = profiles::loadProfile("builtin:test1");
  twin::TwinConfig config;
  config.mismatch = 0.05;
  config.faults.dropout_fraction = 0.2;
  config.faults.gap_from_s = 700.0;
  config.faults.gap_s = 120.0;
  const auto path = tempPath("gaps.csv");
  const auto rows = simulateToLog(profile, "builtin:test1", model, config, path);
  std::size_t empty_rows = 0;
  {
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) empty_rows += line.find(",,,,,") != std::string::npos;
  }
  EXPECT_GT(empty_rows, 30u + rows / 8);  // the gap's 30 frames and about a fifth of the rest
  for (const char* name : {"physical", "kalman", "rts"}) {
    ReplayOptions options;
    options.estimator.name = name;
    const auto r = replayLog(path, model.model, options);
    EXPECT_EQ(r.missing_values, empty_rows) << name;
    EXPECT_EQ(r.estimate.whole.count, rows) << name;  // every row scored: no NaN estimate
    EXPECT_TRUE(std::isfinite(r.estimate.whole.rmse_c)) << name;
    EXPECT_LT(r.estimate.settled.rmse_c, 25.0) << name;
  }
}

// Identification needs T4 at every sample: a reference missing for up to 30 samples (a late burst
// of frames found the reading stale: at --speed 400 a 30 ms stall of the bench is 13 samples) is
// bridged linearly and counted; a longer gap is left for
// identify to refuse by name; missing references at the end are dropped.
TEST(Log, IdentificationBridgesShortReferenceGapsOnlyAndSaysHowMany) {
  const auto model = estimator::defaultModelFile();
  const auto profile = profiles::loadProfile("builtin:test1");
  twin::TwinConfig config;
  const auto path = tempPath("reference-gaps.csv");
  simulateToLog(profile, "builtin:test1", model, config, path);
  // Blank the reference (column 8, T4_ref_c) on rows 100-104, 200-239 and the last 3.
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::size_t header = 0;
  while (lines[header].rfind("#", 0) == 0) ++header;
  const std::size_t rows = lines.size() - header - 1;
  auto blank = [&](std::size_t row) {
    auto& l = lines[header + 1 + row];
    std::size_t at = 0;
    for (int c = 0; c < 7; ++c) at = l.find(',', at) + 1;
    l.erase(at, l.find(',', at) - at);
  };
  for (std::size_t k = 100; k < 105; ++k) blank(k);
  for (std::size_t k = 200; k < 240; ++k) blank(k);
  for (std::size_t k = rows - 3; k < rows; ++k) blank(k);
  std::ofstream out(tempPath("reference-gaps-blanked.csv"));
  for (const auto& l : lines) out << l << "\n";
  out.close();
  const auto r = identificationRun(tempPath("reference-gaps-blanked.csv"), 0, 4);
  EXPECT_EQ(r.bridged_references, 5u);
  EXPECT_EQ(r.t4_c.size(), rows - 3);
  // Linear between the neighbours.
  EXPECT_NEAR(r.t4_c[102], r.t4_c[99] + 0.5 * (r.t4_c[105] - r.t4_c[99]), 1e-12);
  EXPECT_TRUE(std::isnan(r.t4_c[210]));  // forty samples: not bridged
}

}  // namespace
}  // namespace tvac::analysis
