// tvac-bench: the command line. Exit codes (docs/cli.md): 0 success, 1 runtime failure,
// 2 usage error, 3 bad input file.

#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include "apps/simulators.h"
#include "bench/campaign_run.h"
#include "bench/identify_data.h"
#include "bench/log_csv.h"
#include "bench/offline.h"
#include "bench/record_io.h"
#include "bench/replay.h"
#include "bench/settings.h"
#include "bench/tables.h"
#include "common/args.h"
#include "common/input_error.h"
#include "common/number_text.h"
#include "common/text_file.h"
#include "drivers/transport/serialport_transport.h"
#include "estimator/estimator.h"
#include "estimator/identify/identify.h"
#include "estimator/identify/tune.h"
#include "estimator/io/model_file.h"
#include "estimator/sensor_estimator.h"
#include "profiles/mission.h"
#include "profiles/profile_file.h"
#include "record/export.h"
#include "reports/report_writer.h"
#include "version.h"

namespace tvac::bench {
using tvac::Args;
using tvac::OptionSpec;
using tvac::UsageError;
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr int kExitBadInput = 3;

/// What a table a command prints may hold at most (profile and mission CSV).
constexpr double kMaxRows = 1e6;

using Argv = std::vector<std::string>;

std::vector<OptionSpec> estimatorOptions() {
  std::vector<OptionSpec> out = {
      {"model", "FILE", "thermal model file (default: builtin:table3, the paper's Table 3)"},
      {"estimator", "NAME",
       "physical (default) or paper (the DOB with that sensor estimator), kalman, or rts (the "
       "smoother: replay and offline only)"},
      {"gain", "G",
       "observer gain, W/(K s): one value, or one per node as G0,G1,.. (default 0.05)"},
      {"init", "POLICY", "observer start: measured (default) or zero (as the paper)"},
      {"settle", "S", "'after settling' metrics skip the first S seconds (default 300)"},
  };
  for (const auto& k : kalmanSettings()) out.push_back({std::string(k.flag), "X", helpText(k)});
  return out;
}

std::vector<OptionSpec> twinOptions() {
  return {
      {"seed", "N", "random seed of noise and model mismatch (default 1)"},
      {"mismatch", "M", "truth differs from the model by up to +-M per parameter (default 0.2)"},
      {"period", "S", "sample period, s (default 4, the paper's 0.25 Hz)"},
      {"noise", "K", "payload sensor noise, standard deviation in K (default 0.1)"},
      {"pressure-exponent", "N", "air conductance scales as (p/101.325 kPa)^N (default 0.317)"},
  };
}

std::vector<OptionSpec> concat(std::vector<OptionSpec> a, const std::vector<OptionSpec>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

estimator::ModelFile modelFrom(const Args& args) {
  return estimator::loadModelFile(args.value("model", "builtin:table3"));
}

Eigen::VectorXd gainFrom(const Args& args) {
  Eigen::VectorXd g;
  try {
    g = parseGain(args.value("gain", "0.05"));
  } catch (const std::invalid_argument& e) {
    args.fail(std::string("--") + e.what());
  }
  for (const double v : g) {
    if (!kGainRange.contains(v)) args.fail("--gain " + kGainRange.complaint(v));
  }
  return g;
}

/// One gain, or one per node of the model.
void checkGainFits(const Args& args, const Eigen::VectorXd& gain, const estimator::ModelFile& m) {
  if (gain.size() != 1 && gain.size() != m.model.size()) {
    args.fail("--gain has " + std::to_string(gain.size()) + " values; give one, or one per node (" +
              std::to_string(m.model.size()) + " for " + m.name + ")");
  }
}

ReplayOptions replayFrom(const Args& args) {
  ReplayOptions r;
  r.estimator.name = args.value("estimator", "physical");
  auto names = estimator::estimatorNames();
  names.push_back("rts");
  if (std::find(names.begin(), names.end(), r.estimator.name) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    args.fail("--estimator '" + r.estimator.name + "' is not one of: " + known);
  }
  if (args.value("gain")) r.estimator.gain_w_per_k_s = gainFrom(args);
  const auto init = args.value("init", "measured");
  if (init == "measured") {
    r.estimator.initial = estimator::InitialState::kFirstMeasurement;
  } else if (init == "zero") {
    r.estimator.initial = estimator::InitialState::kZero;
  } else {
    args.fail("--init takes 'measured' or 'zero', got '" + init + "'");
  }
  r.settle_s = args.number("settle", 300.0, Range{0.0, 86400.0, "s"});
  for (const auto& k : kalmanSettings()) {
    auto& field = r.estimator.kalman.*k.field;
    field = args.number(std::string(k.flag), field, k.range);
  }
  return r;
}

twin::TwinConfig twinFrom(const Args& args) {
  twin::TwinConfig c;
  const long seed = args.integer("seed", 1);
  if (seed < 0) args.fail("--seed must not be negative");
  c.seed = static_cast<std::uint64_t>(seed);
  c.mismatch = args.number("mismatch", c.mismatch);
  if (c.mismatch < 0.0 || c.mismatch >= 1.0) args.fail("--mismatch must be in [0, 1)");
  c.sample_period_s = args.number("period", c.sample_period_s);
  if (!(c.sample_period_s > 0.0)) args.fail("--period must be positive");
  c.sensor_noise_c = args.number("noise", c.sensor_noise_c);
  if (c.sensor_noise_c < 0.0) args.fail("--noise must not be negative");
  c.air_pressure_exponent = args.number("pressure-exponent", c.air_pressure_exponent);
  return c;
}

std::string initName(estimator::InitialState s) {
  return s == estimator::InitialState::kZero ? "zero" : "the first measurement";
}

void describeEstimator(std::ostream& out, const estimator::ModelFile& model,
                       const ReplayOptions& r) {
  out << "estimator: " << r.estimator.name << ", G = " << formatGain(r.estimator.gain_w_per_k_s)
      << " W/(K s), started from " << initName(r.estimator.initial) << "; model " << model.name
      << "\n";
}

int cmdOffline(const Argv& argv) {
  Args args(
      "tvac-bench offline",
      "The main job until the live bench lands: simulates Test I, II and III on the\n"
      "offline payload twin, writes each log, replays the estimator over it and prints the\n"
      "paper's Table 5 comparison of raw T3 and the estimate against the reference.",
      {},
      concat(concat({{"out", "DIR", "where logs and estimate series go (default out/offline)"},
                     {"profile", "SPEC",
                      "run this profile instead of Test I-III (file or builtin:NAME; repeatable)"},
                     {"json", "", "print the metrics as JSON instead of tables"}},
                    estimatorOptions()),
             twinOptions()));
  if (!args.parse(argv)) return kExitOk;
  OfflineOptions o;
  o.out_dir = args.value("out", o.out_dir);
  if (auto p = args.values("profile"); !p.empty()) o.profiles = p;
  o.twin = twinFrom(args);
  o.replay = replayFrom(args);
  const auto model = modelFrom(args);
  const bool json = args.flag("json");
  auto progress = [&](const std::string& line) {
    if (!json) std::cout << line << std::endl;
  };
  if (!json) {
    std::cout << "tvac-bench " << kVersion << " offline campaign on the payload twin: seed "
              << o.twin.seed << ", truth model off by up to +-" << o.twin.mismatch * 100
              << " %, sensor noise " << o.twin.sensor_noise_c << " K, sampled every "
              << o.twin.sample_period_s << " s\n";
    describeEstimator(std::cout, model, o.replay);
  }
  const auto results = runOffline(o, model, progress);
  if (json) {
    std::cout << toJson(results, o.replay.estimator, o.replay.settle_s);
    return kExitOk;
  }
  std::cout << "\n";
  printCampaignTable(std::cout, results);
  std::cout << "\nPer test, per segment and after settling: tvac-bench replay " << o.out_dir
            << "/test1.csv (and test2, test3).\nPaper, Table 5 AVG: RMSE 28.67 (raw T3) -> 15.76 "
               "(estimate), R² 0.02 -> 0.76.\n";
  return kExitOk;
}

int cmdSimulate(const Argv& argv) {
  Args args("tvac-bench simulate",
            "Runs one chamber profile on the offline payload twin and writes its sample log\n"
            "(CSV, docs/formats.md) to DIR/<profile>.csv.",
            {"PROFILE"},
            concat({{"out", "DIR", "output folder (default out/simulate)"},
                    {"model", "FILE", "thermal model the twin perturbs (default builtin:table3)"}},
                   twinOptions()));
  if (!args.parse(argv)) return kExitOk;
  const auto& spec = args.positional()[0];
  const auto profile = profiles::loadProfile(spec);
  const auto model = modelFrom(args);
  const auto config = twinFrom(args);
  const auto dir = args.value("out", "out/simulate");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir, 0, "", "cannot create the output folder: " + ec.message());
  std::string stem =
      spec.starts_with("builtin:") ? spec.substr(8) : std::filesystem::path(spec).stem().string();
  const auto log = (std::filesystem::path(dir) / (stem + ".csv")).string();
  const auto n = simulateToLog(profile, spec, model, config, log);
  std::cout << "wrote " << n << " samples of " << profile.name << " to " << log << "\n";
  return kExitOk;
}

bool isSqlite(const std::string& path) {
  checkInputFile(path, std::numeric_limits<std::uintmax_t>::max());  // a FIFO is never opened
  std::ifstream in(path, std::ios::binary);
  char head[16] = {};
  in.read(head, sizeof head);
  return in.gcount() == 16 && std::string(head, 15) == "SQLite format 3";
}

// A campaign record: every run re-estimated and compared with what was recorded live.
int replayDatabase(const Args& args, const std::string& db, const ReplayOptions& options) {
  const auto model = modelFrom(args);
  const auto runs = replayRecord(db, model.model, options.estimator, args.integer("run", 0));
  if (runs.empty()) {
    std::cerr << "error: " << db << ": no such run in this record\n";
    return kExitBadInput;
  }
  describeEstimator(std::cout, model, options);
  std::printf("%5s  %-12s %-12s %8s  %-24s %-24s %s\n", "run", "profile", "state", "samples",
              "recorded RMSE / R²", "replayed RMSE / R²", "max |replayed - recorded|");
  for (const auto& r : runs) {
    char rec[40], rep[40];
    std::snprintf(rec, sizeof rec, "%.2f / %.3f", r.recorded.rmse_c, r.recorded.r2);
    std::snprintf(rep, sizeof rep, "%.2f / %.3f", r.replayed.rmse_c, r.replayed.r2);
    std::printf("%5ld  %-12s %-12s %8zu  %-24s %-24s %.4f °C\n", r.run_id, r.profile.c_str(),
                r.state.c_str(), r.samples, rec, rep, r.max_abs_difference_c);
  }
  return kExitOk;
}

int cmdExport(const Argv& argv) {
  Args args(
      "tvac-bench export",
      "Writes recorded runs as CSV for MATLAB, Excel or pandas (columns and units in\n"
      "docs/record.md): one run to --out FILE, or every run to DIR/run-<id>.csv.",
      {"CAMPAIGN.db"},
      {{"run", "N", "only this run (default: every run)"},
       {"out", "PATH", "the CSV file (with --run) or folder (default: beside the database)"}});
  if (!args.parse(argv)) return kExitOk;
  const auto& db = args.positional()[0];
  const record::RecordReader record(db);
  const long run = args.integer("run", 0);
  if (run > 0) {
    const auto out = args.value("out", std::filesystem::path(db).replace_extension("").string() +
                                           "-run-" + std::to_string(run) + ".csv");
    const auto rows = record::exportRunCsv(record, run, out);
    std::cout << "run " << run << ": " << rows << " samples -> " << out << "\n";
    return kExitOk;
  }
  const auto dir = args.value("out", std::filesystem::path(db).parent_path().string());
  std::error_code ec;
  std::filesystem::create_directories(dir.empty() ? "." : dir, ec);
  for (const auto& r : record.runs()) {
    const auto id = r.id;
    const auto out =
        (std::filesystem::path(dir.empty() ? "." : dir) / ("run-" + std::to_string(id) + ".csv"))
            .string();
    const auto rows = record::exportRunCsv(record, id, out);
    std::cout << "run " << id << ": " << rows << " samples -> " << out << "\n";
  }
  return kExitOk;
}

int cmdReplay(const Argv& argv) {
  Args args(
      "tvac-bench replay",
      "Runs the estimator over a sample log and prints the Table 5 metrics of raw T3 and\n"
      "the estimate against the reference: whole test, after settling, per segment.\n"
      "Given a campaign database (CAMPAIGN.db), re-runs the estimator over each recorded run\n"
      "and compares it with the estimate recorded live.",
      {"LOG"},
      concat({{"json", "", "print the metrics as JSON"},
              {"run", "N", "with a database: only this run"},
              {"series", "FILE",
               "where the estimate series goes (default: LOG's name + -estimate.csv)"},
              {"no-series", "", "do not write the estimate series"}},
             estimatorOptions()));
  if (!args.parse(argv)) return kExitOk;
  auto options = replayFrom(args);
  const auto& log = args.positional()[0];
  if (isSqlite(log)) return replayDatabase(args, log, options);
  if (!args.flag("no-series")) {
    auto fallback = std::filesystem::path(log);
    fallback.replace_filename(fallback.stem().string() + "-estimate.csv");
    options.series_path = args.value("series", fallback.string());
  }
  const auto model = modelFrom(args);
  checkGainFits(args, options.estimator.gain_w_per_k_s, model);
  const auto result = replayLog(log, model.model, options);
  if (args.flag("json")) {
    std::cout << toJson({result}, options.estimator, options.settle_s);
    return kExitOk;
  }
  describeEstimator(std::cout, model, options);
  printTestTable(std::cout, result, options.settle_s);
  if (!options.series_path.empty()) std::cout << "estimate series: " << options.series_path << "\n";
  return kExitOk;
}

std::string fixed(double v, int decimals) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}

int cmdProfile(const Argv& argv) {
  if (argv.empty() || argv[0] != "show") {
    if (!argv.empty() && (argv[0] == "--help" || argv[0] == "-h")) {
      std::cout << "usage: tvac-bench profile show PROFILE [--csv] [--step S]\n\n"
                   "Prints a chamber profile's segments and total time. Built-in profiles:";
      for (const auto& b : profiles::builtinProfiles()) std::cout << " " << b;
      std::cout << "\n";
      return kExitOk;
    }
    throw UsageError(
        "tvac-bench profile: expected 'show PROFILE' (see 'tvac-bench profile --help')");
  }
  Args args(
      "tvac-bench profile show",
      "Prints a chamber profile's segments and total time, or with --csv its set points\n"
      "sampled in time (guaranteed soaks taken as met at once). PROFILE is a file or one of:\n" +
          [] {
            std::string s;
            for (const auto& b : profiles::builtinProfiles()) s += "  " + b;
            return s;
          }(),
      {"PROFILE"},
      {{"csv", "", "print t_s,segment,temperature_c,pressure_kpa sampled every --step"},
       {"step", "S", "sampling step for --csv, s (default 1)"}});
  if (!args.parse(Argv(argv.begin() + 1, argv.end()))) return kExitOk;
  const auto profile = profiles::loadProfile(args.positional()[0]);
  if (args.flag("csv")) {
    const double step = args.number("step", 1.0, Range{1e-3, 86400.0, "s"});
    // A bound on the output, not only on the step: at most a million rows.
    if (const double rows = profile.nominalDuration_s() / step; rows > kMaxRows) {
      args.fail("--step " + shortText(step) + " s would print " + shortText(rows) +
                " rows; at most " + shortText(kMaxRows) + ": use a step of at least " +
                shortText(profile.nominalDuration_s() / kMaxRows) + " s");
    }
    std::cout << "t_s,segment,temperature_c,pressure_kpa\n";
    for (const auto& [t, sp] : profiles::sampleNominal(profile, step)) {
      std::cout << fixed(t, 3) << "," << sp.segment << "," << fixed(sp.temperature_c, 3) << ","
                << fixed(sp.pressure_kpa, 3) << "\n";
    }
    return kExitOk;
  }
  std::cout
      << profile.name << (profile.description.empty() ? "" : ": " + profile.description)
      << "\nstart: " << profile.start_temperature_c << " °C, " << profile.start_pressure_kpa
      << " kPa\n\n  #  type             name                 T °C    p kPa   duration s  note\n";
  double t = 0.0;
  for (std::size_t i = 0; i < profile.segments.size(); ++i) {
    const auto& s = profile.segments[i];
    std::string note;
    if (s.kind == profiles::SegmentKind::kGuaranteedSoak)
      note = "timer runs within +-" + fixed(s.band_c, 1) + " °C";
    if (s.kind == profiles::SegmentKind::kHold) note = "waits for the operator";
    if (s.kind == profiles::SegmentKind::kRamp) {
      const double prev_t = i ? profile.segments[i - 1].temperature_c : profile.start_temperature_c;
      const double prev_p = i ? profile.segments[i - 1].pressure_kpa : profile.start_pressure_kpa;
      note = fixed(std::abs(s.temperature_c - prev_t) / s.duration_s * 60.0, 1) + " °C/min, " +
             fixed(std::abs(s.pressure_kpa - prev_p) / s.duration_s * 60.0, 1) + " kPa/min";
    }
    std::printf("%3zu  %-16s %-18s %7.1f  %7.1f  %11.0f  %s\n", i,
                profiles::segmentKindName(s.kind), s.name.c_str(), s.temperature_c, s.pressure_kpa,
                s.duration_s, note.c_str());
    t += s.duration_s;
  }
  std::cout << "\ntotal: " << fixed(t, 0) << " s (" << fixed(t / 60.0, 1)
            << " min) if every guaranteed soak is met at once\n";
  for (const auto& d : profile.disturbances) {
    std::cout << "disturbance: "
              << (d.kind == profiles::DisturbanceKind::kHeaterPower ? "heater forced to "
                                                                    : "unmodelled heat ")
              << d.power_w << " W" << (d.node.empty() ? "" : " into " + d.node) << " from "
              << d.start_s << " s for " << d.duration_s << " s\n";
  }
  return kExitOk;
}

int cmdMission(const Argv& argv) {
  Args args("tvac-bench mission",
            "Prints a UAV mission of the paper's Table 4 (I or II) as CSV: altitude against\n"
            "time and the ISA temperature and pressure it demands.",
            {"SCENARIO"}, {{"step", "S", "sampling step, s (default 10)"}});
  if (!args.parse(argv)) return kExitOk;
  const auto& which = args.positional()[0];
  profiles::MissionScenario s;
  if (which == "I" || which == "1")
    s = profiles::scenarioI();
  else if (which == "II" || which == "2")
    s = profiles::scenarioII();
  else
    args.fail("SCENARIO is I or II, got '" + which + "'");
  const double step = args.number("step", 10.0, Range{1e-3, 86400.0, "s"});
  if (s.total_s / step > kMaxRows) {
    args.fail("--step " + shortText(step) + " s would print more than " + shortText(kMaxRows) +
              " rows: use a step of at least " + shortText(s.total_s / kMaxRows) + " s");
  }
  const profiles::MissionTrajectory traj(s);
  std::cout << "# " << s.name << ": apogee " << s.apogee_m << " m at "
            << fixed(traj.apogeeTime_s(), 1) << " s, wings at " << s.wing_altitude_m
            << " m, ballistic " << s.ballistic_s << " s, total " << s.total_s
            << " s\nt_s,altitude_m,temperature_c,pressure_kpa\n";
  const auto steps = static_cast<long>(std::ceil(s.total_s / step));
  for (long k = 0; k <= steps; ++k) {
    const double t = std::min(s.total_s, static_cast<double>(k) * step);
    const auto d = traj.demand(t);
    std::cout << fixed(t, 1) << "," << fixed(d.altitude_m, 1) << "," << fixed(d.temperature_c, 2)
              << "," << fixed(d.pressure_kpa, 3) << "\n";
  }
  return kExitOk;
}

int cmdModel(const Argv& argv) {
  const std::string sub = argv.empty() ? "" : argv[0];
  if (sub == "save") {
    Args args("tvac-bench model save",
              "Writes a model file (default: the built-in Table 3 model) to FILE, to edit.",
              {"FILE"}, {{"model", "FILE", "model to write (default builtin:table3)"}});
    if (!args.parse(Argv(argv.begin() + 1, argv.end()))) return kExitOk;
    const auto model = modelFrom(args);
    estimator::saveModelFile(model, args.positional()[0]);
    std::cout << "wrote " << args.positional()[0] << "\n";
    return kExitOk;
  }
  if (sub != "show") {
    if (sub == "--help" || sub == "-h") {
      std::cout << "usage: tvac-bench model show [FILE] | tvac-bench model save FILE\n";
      return kExitOk;
    }
    throw UsageError(
        "tvac-bench model: expected 'show [FILE]' or 'save FILE' (see 'tvac-bench model --help')");
  }
  Args args(
      "tvac-bench model show",
      "Prints a thermal model's A, B, B_d (paper eq. 18), its time constants and the sensor\n"
      "estimator's weights. FILE defaults to builtin:table3.",
      {},
      {{"model", "FILE", "model file (default builtin:table3)"},
       {"gain", "G", "also print the observer's poles at this gain, W/(K s) (G or G0,G1,..)"}});
  Argv rest(argv.begin() + 1, argv.end());
  if (!rest.empty() && !rest[0].starts_with("--")) rest = {"--model", rest[0]};
  if (!args.parse(rest)) return kExitOk;
  const auto file = modelFrom(args);
  const auto& m = file.model;
  Eigen::IOFormat f(6, 0, "  ", "\n", "  [", "]");
  std::cout << "model " << file.name << " (" << file.source << "), " << m.size() << " nodes:";
  for (int i = 0; i < m.size(); ++i) std::cout << " " << m.nodeName(i);
  std::cout << "\nheater on " << m.nodeName(m.parameters().heater_node) << "\n\nA (1/s):\n"
            << m.continuous().a.format(f) << "\n\nB (K/J):\n"
            << m.continuous().b.transpose().format(f) << "\n\nB_d (K/J), diagonal:\n"
            << m.continuous().b_d.diagonal().transpose().format(f) << "\n\n";
  Eigen::EigenSolver<Eigen::MatrixXd> open(m.continuous().a);
  std::cout << "eig(A), 1/s:" << open.eigenvalues().real().transpose().format(f) << "\n";
  Eigen::EigenSolver<Eigen::MatrixXd> closed(m.closedAirMatrix());
  std::cout << "time constants with the air at a fixed temperature, s:";
  std::vector<double> taus;
  for (auto l : closed.eigenvalues()) taus.push_back(-1.0 / l.real());
  std::sort(taus.begin(), taus.end());
  for (double tau : taus) std::cout << " " << fixed(tau, 1);
  const auto s = estimator::makeSensorEstimator("physical", m);
  std::cout << "\nsum g_i4 = " << m.totalAirConductance() << " W/K; physical sensor estimator: "
            << "a = 1/sum g_i4 = " << s.disturbance_weight_k_per_w[0]
            << " K/W, node weights g_i4/sum g_i4 =" << s.temperature_weight.transpose().format(f)
            << "\n";
  if (args.value("gain")) {
    const auto gain = gainFrom(args);
    checkGainFits(args, gain, file);
    std::cout << "\nobserver poles at G = " << formatGain(gain)
              << " W/(K s) (envelope time constant, damping ratio):\n";
    for (const auto& p : estimator::observerPoles(m, gain)) {
      if (p.imag() < 0.0) continue;
      std::cout << "  " << fixed(p.real(), 6)
                << (p.imag() > 0 ? " ± " + fixed(p.imag(), 6) + "i" : "") << " 1/s: tau "
                << fixed(-1.0 / p.real(), 1) << " s, zeta " << fixed(-p.real() / std::abs(p), 3)
                << "\n";
    }
  }
  return kExitOk;
}

Control g_control;
extern "C" void onInterrupt(int) {
  g_control.abort_reason = "operator abort (interrupt)";
  g_control.abort = true;
}

extern "C" void onPauseToggle(int) { g_control.pause = !g_control.pause.load(); }

int cmdRun(const Argv& argv) {
  Args args(
      "tvac-bench run",
      "Runs a campaign: each test's pre-checks, then the profile on the chamber with the\n"
      "live estimator, recorded to the campaign's SQLite database, and the verdict against\n"
      "its acceptance limits. Ctrl-C aborts to the safe state. Exit codes: 0 passed, 4 failed\n"
      "acceptance, 5 aborted, 6 instrument error, 3 bad campaign file, 2 usage. SIGUSR1 pauses\n"
      "(set points and the profile timer hold) and resumes.",
      {"CAMPAIGN"},
      {{"simulate", "", "start the instrument simulators and point the campaign at them"},
       {"speed", "N", "with --simulate: simulated seconds per real second (default 100)"},
       {"seed", "N", "with --simulate: the simulators' seed (default 1)"},
       {"resume", "", "continue from the first test without a verdict (after a crash)"},
       {"db", "FILE", "record to FILE instead of the campaign's results path"},
       {"report-dir", "DIR", "write the reports to DIR (default: NAME-reports beside NAME.db)"},
       {"report-format", "LIST", "report formats, from pdf,html,json (default: all three)"},
       {"no-report", "", "write no reports (tvac-bench report writes them later)"}});
  if (!args.parse(argv)) return kExitOk;
  RunOptions o;
  if (!args.flag("no-report")) {
    reports::Formats formats;
    try {
      formats = reports::parseFormats(args.value("report-format", "pdf,html,json"));
    } catch (const std::invalid_argument& e) {
      args.fail(std::string("--report-format: ") + e.what());
    }
    reports::reportAsTestsEnd(o, formats, args.value("report-dir", ""));
  }
  o.campaign_path = args.positional()[0];
  o.simulate = args.flag("simulate");
  o.start_simulators = apps::startSimulators;
  o.speed = args.number("speed", 100.0, kSpeedRange);
  const long seed = args.integer("seed", 1);
  if (seed < 0) args.fail("--seed must not be negative");
  o.seed = static_cast<std::uint64_t>(seed);
  o.resume = args.flag("resume");
  o.db_path = args.value("db", "");
  o.progress_line = isatty(STDOUT_FILENO) != 0;
  std::signal(SIGINT, onInterrupt);
  std::signal(SIGTERM, onInterrupt);
  std::signal(SIGHUP, onInterrupt);     // a closed terminal: abort to the safe state, clean up
  std::signal(SIGUSR1, onPauseToggle);  // kill -USR1 <pid> pauses, again resumes
  return runCampaign(o, g_control, std::cout);
}

int cmdReport(const Argv& argv) {
  Args args("tvac-bench report",
            "Writes acceptance reports from a campaign record: for each run (or --run N) a report\n"
            "with the header, the verdict against the campaign's acceptance limits, the Table 5\n"
            "metrics (whole test, per segment, settled) and the plots; and the campaign summary\n"
            "(the latest run of each test, and the AVG column). Formats: PDF (A4, for signing),\n"
            "self-contained HTML, JSON (every number; docs/reports.md). Reads the record only.",
            {"CAMPAIGN.db"},
            {{"run", "N", "only this run, and no summary (default: every run and the summary)"},
             {"out", "DIR", "the report folder (default: NAME-reports beside NAME.db)"},
             {"format", "LIST", "from pdf,html,json (default: all three)"}});
  if (!args.parse(argv)) return kExitOk;
  const auto& db = args.positional()[0];
  reports::Formats formats;
  try {
    formats = reports::parseFormats(args.value("format", "pdf,html,json"));
  } catch (const std::invalid_argument& e) {
    args.fail(std::string("--format: ") + e.what());
  }
  const auto dir = args.value("out", reports::defaultReportDir(db));
  const long run = args.integer("run", 0);
  if (args.flag("run") && run <= 0) args.fail("--run must be a run id (1, 2, ...)");
  const std::vector<long> runs = run > 0 ? std::vector<long>{run} : recordedRuns(db);
  if (runs.empty()) throw InputError(db, 0, "runs", "the record holds no runs: nothing to report");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto files = reports::writeTestReport(db, runs[i], dir, formats);
    std::cout << "run " << runs[i] << " (" << i + 1 << "/" << runs.size() << "):";
    for (const auto& f : files) std::cout << " " << f;
    std::cout << "\n" << std::flush;
  }
  if (run <= 0) {
    std::cout << "summary:";
    for (const auto& f : reports::writeCampaignReport(db, dir, formats)) std::cout << " " << f;
    std::cout << "\n";
  }
  return kExitOk;
}

// ---- identify ----

/// The runs named by `first` and by every --`option` DATA; a bad spec is a usage error.
std::vector<estimator::IdentificationRun> runsFrom(const Args& args, std::vector<std::string> first,
                                                   const std::string& option, int nodes) {
  for (const auto& v : args.values(option)) first.push_back(v);
  std::vector<estimator::IdentificationRun> out;
  try {
    for (const auto& spec : first) {
      auto more = identificationRuns(spec, nodes);
      out.insert(out.end(), more.begin(), more.end());
    }
  } catch (const UsageError& e) {
    args.fail(e.what());
  }
  return out;
}

int cmdIdentify(const Argv& argv) {
  Args args(
      "tvac-bench identify",
      "Fits the payload's heat capacities, conductances and air conductances (and the air\n"
      "conductances' pressure exponent) to recorded runs with T4 measured, by bounded\n"
      "nonlinear least squares (Ceres Solver): the model simulated from each run's first\n"
      "reading with the recorded heater power and reference T4 as inputs, against the node\n"
      "temperatures. Prints the fit (RMSE per node, each parameter with its standard\n"
      "deviation), validates on --holdout runs, and writes the fitted model.\n"
      "DATA is a log (tvac-log CSV), a campaign record (every run), or RECORD.db:N (run N).",
      {"DATA"},
      {{"also", "DATA", "more runs to fit (repeatable)"},
       {"holdout", "DATA", "runs to validate on, not fitted (repeatable)"},
       {"model", "FILE", "starting model (default builtin:table3); its links are the ones fitted"},
       {"out", "FILE", "write the fitted model here (default: print only)"},
       {"fixed-exponent", "N", "keep the pressure exponent at N instead of fitting it"},
       {"bound", "F", "each parameter stays within [start / F, start * F] (default 5)"},
       {"reference-lag", "S",
        "reference probe lag, s: fit to T_ref + S dT_ref/dt (default 0; tvac-sim: 8)"}});
  if (!args.parse(argv)) return kExitOk;
  const auto start = modelFrom(args);
  const int nodes = start.model.size();
  auto fit = runsFrom(args, {args.positional()[0]}, "also", nodes);
  auto holdout = runsFrom(args, {}, "holdout", nodes);
  const double lag_s = args.number("reference-lag", 0.0);
  if (!(lag_s >= 0.0)) args.fail("--reference-lag must not be negative");
  for (auto* runs : {&fit, &holdout})
    for (auto& r : *runs) r = estimator::withProbeLagRemoved(r, lag_s);
  estimator::IdentificationOptions o;
  if (args.value("fixed-exponent")) {
    o.fit_pressure_exponent = false;
    o.pressure_exponent = args.number("fixed-exponent", 0.317);
  }
  o.bound_factor = args.number("bound", 5.0);
  if (!(o.bound_factor > 1.0)) args.fail("--bound must be above 1");
  std::size_t samples = 0;
  for (const auto& r : fit) samples += r.node_c.size();
  std::cout << "fitting " << start.name << " to " << fit.size() << " run(s), " << samples
            << " samples...\n"
            << std::flush;
  const auto t0 = std::chrono::steady_clock::now();
  estimator::IdentificationResult result;
  try {
    result = estimator::identifyModel(start.model, fit, o);
  } catch (const std::invalid_argument& e) {
    throw InputError(args.positional()[0], 0, "", e.what());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << result.solver_report << "\n"
            << "took " << std::fixed << std::setprecision(2) << seconds << " s\n\n";
  std::printf("%-32s %12s %12s %12s\n", "parameter", "start", "fitted", "sd");
  for (const auto& e : result.estimates) {
    std::printf("%-32s %12.5g %12.5g %12.2g\n", e.name.c_str(), e.start, e.value, e.sd);
  }
  std::printf("\nsimulation RMSE over the fitted runs: %.3f -> %.3f K\n", result.start_rmse_c,
              result.final_rmse_c);
  const auto& names = start.model.parameters().node_names;
  for (int i = 0; i < nodes; ++i)
    std::printf("  %-14s %.3f K\n", names[static_cast<std::size_t>(i)].c_str(),
                result.fit_rmse_c[i]);
  for (const auto& h : holdout) {
    const auto before = estimator::simulationRmse(start.model.parameters(), o.pressure_exponent, h);
    const auto after = estimator::simulationRmse(result.parameters, result.pressure_exponent, h);
    std::printf("held out %s: RMSE per node", h.name.c_str());
    for (int i = 0; i < nodes; ++i) std::printf(" %.3f->%.3f", before[i], after[i]);
    std::printf(" K\n");
  }
  std::printf(
      "pressure exponent %.4f (set pressure_exponent in the campaign's [estimator] for the "
      "Kalman filter)\n",
      result.pressure_exponent);
  if (auto out = args.value("out")) {
    estimator::ModelFile file{"identified", "tvac-bench identify from " + args.positional()[0],
                              estimator::ThermalModel(result.parameters)};
    estimator::saveModelFile(file, *out);
    std::cout << "model written to " << *out << "\n";
  }
  return kExitOk;
}

int cmdTune(const Argv& argv) {
  Args args(
      "tvac-bench tune",
      "Picks the estimator's gains that minimise J = the mean over the runs of the RMSE of\n"
      "(T4 reference - estimate) after --settle seconds: the observer gain G (--estimator\n"
      "physical or paper) or the Kalman filter's process noises (--estimator kalman), by\n"
      "NLopt's bounded derivative-free BOBYQA (COBYLA for the single G) in log space. Prints J\n"
      "before and after (never worse) and writes the [estimator] settings to --out.\n"
      "DATA is a log (tvac-log CSV), a campaign record (every run), or RECORD.db:N (run N).",
      {"DATA"},
      concat({{"also", "DATA", "more runs to tune on (repeatable)"},
              {"holdout", "DATA", "runs to check the tuned settings on, not tuned on (repeatable)"},
              {"out", "FILE", "write the tuned [estimator] settings (TOML) here"},
              {"max-evaluations", "N", "cost evaluations at most (default 200)"}},
             estimatorOptions()));
  if (!args.parse(argv)) return kExitOk;
  const auto model = modelFrom(args);
  const auto ro = replayFrom(args);
  const auto runs = runsFrom(args, {args.positional()[0]}, "also", model.model.size());
  const auto holdout = runsFrom(args, {}, "holdout", model.model.size());
  estimator::TuneOptions o;
  o.settle_s = ro.settle_s;
  o.max_evaluations = static_cast<int>(args.integer("max-evaluations", 200));
  std::cout << "tuning " << ro.estimator.name << " on " << runs.size() << " run(s)...\n"
            << std::flush;
  const auto t0 = std::chrono::steady_clock::now();
  estimator::TuneResult r;
  try {
    r = estimator::tuneEstimator(model.model, ro.estimator, runs, o);
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("J (mean RMSE after %.0f s): %.3f -> %.3f K in %d evaluations, %.1f s\n", o.settle_s,
              r.start_cost_c, r.cost_c, r.evaluations, seconds);
  if (!holdout.empty()) {
    std::printf("held out, %zu run(s): J %.3f -> %.3f K\n", holdout.size(),
                estimator::tuningCost(model.model, ro.estimator, holdout, o.settle_s),
                estimator::tuningCost(model.model, r.settings, holdout, o.settle_s));
  }
  std::ostringstream toml;
  toml << "# tuned by tvac-bench tune on " << args.positional()[0] << ": J " << r.start_cost_c
       << " -> " << r.cost_c << " K\n[estimator]\nname = \"" << ro.estimator.name << "\"\n";
  if (auto m = args.value("model")) toml << "model = \"" << *m << "\"\n";
  if (ro.estimator.name == "kalman") {
    toml << "pressure_exponent = " << ro.estimator.kalman.pressure_exponent << "\n"
         << "sensor_noise_c = " << ro.estimator.kalman.sensor_noise_c << "\n";
  }
  for (std::size_t i = 0; i < r.names.size(); ++i) {
    std::printf("  %-22s %.4g -> %.4g\n", r.names[i].c_str(), r.start[i], r.value[i]);
    toml << r.names[i] << " = " << std::setprecision(6) << r.value[i] << "\n";
  }
  if (auto out = args.value("out")) {
    std::ofstream f(*out);
    f << toml.str();
    if (!f) throw InputError(*out, 0, "", "cannot write the tuned settings");
    std::cout << "settings written to " << *out << " (paste into the campaign's [estimator])\n";
  }
  return kExitOk;
}

int cmdPorts(const Argv& argv) {
  Args args("tvac-bench ports",
            "Lists this machine's serial ports through libserialport: name, description, and USB\n"
            "vendor:product where known. Simulated instruments live on pseudo-terminals, which\n"
            "are not listed (tvac-sim prints their paths).",
            {}, {});
  if (!args.parse(argv)) return kExitOk;
  const auto ports = drivers::listSerialPorts();
  if (!ports) {
    std::cerr << "error: " << ports.error().message << "\n";
    return kExitFailure;
  }
  if (ports->empty()) {
    std::cout << "no serial ports found\n";
    return kExitOk;
  }
  std::printf("%-20s %-10s %-10s %s\n", "port", "transport", "VID:PID", "description");
  for (const auto& p : *ports) {
    char vidpid[16] = "-";
    if (p.usb_vid >= 0) std::snprintf(vidpid, sizeof vidpid, "%04x:%04x", p.usb_vid, p.usb_pid);
    std::printf("%-20s %-10s %-10s %s%s\n", p.name.c_str(), p.transport.c_str(), vidpid,
                p.description.c_str(),
                p.usb_serial.empty() ? "" : (" (serial " + p.usb_serial + ")").c_str());
  }
  return kExitOk;
}

void printUsage(std::ostream& out) {
  out << "usage: tvac-bench COMMAND [options]   (tvac-bench COMMAND --help for each)\n\n"
         "commands:\n"
         "  offline     simulate Test I-III on the payload twin and print the Table 5 comparison\n"
         "  simulate    run one chamber profile on the payload twin and write its log\n"
         "  replay      run the estimator over a log and print its metrics\n"
         "  profile     show a chamber profile (segments, total time, or sampled as CSV)\n"
         "  mission     print a UAV mission of Table 4 with its ISA demand\n"
         "  model       show or save a thermal model\n"
         "  ports       list the machine's serial ports\n"
         "  run         run a campaign (optionally on simulators it starts) and record it\n"
         "  export      write recorded runs as CSV\n"
         "  report      write acceptance reports (PDF, HTML, JSON) from a campaign record\n"
         "  identify    fit the payload's thermal parameters to recorded runs\n"
         "  tune        pick the observer's or the Kalman filter's gains on recorded runs\n"
         "  --version   print the version\n";
}

int dispatch(const Argv& argv) {
  if (argv.empty() || argv[0] == "--help" || argv[0] == "-h" || argv[0] == "help") {
    printUsage(argv.empty() ? std::cerr : std::cout);
    return argv.empty() ? kExitUsage : kExitOk;
  }
  if (argv[0] == "--version") {
    std::cout << "tvac-bench " << kVersion << "\n";
    return kExitOk;
  }
  const Argv rest(argv.begin() + 1, argv.end());
  const auto& cmd = argv[0];
  if (cmd == "offline") return cmdOffline(rest);
  if (cmd == "simulate") return cmdSimulate(rest);
  if (cmd == "replay") return cmdReplay(rest);
  if (cmd == "profile") return cmdProfile(rest);
  if (cmd == "mission") return cmdMission(rest);
  if (cmd == "model") return cmdModel(rest);
  if (cmd == "ports") return cmdPorts(rest);
  if (cmd == "run") return cmdRun(rest);
  if (cmd == "export") return cmdExport(rest);
  if (cmd == "report") return cmdReport(rest);
  if (cmd == "identify") return cmdIdentify(rest);
  if (cmd == "tune") return cmdTune(rest);
  throw UsageError("tvac-bench: unknown command '" + cmd + "' (see 'tvac-bench --help')");
}

}  // namespace
}  // namespace tvac::bench

int main(int argc, char** argv) {
  using namespace tvac::bench;
  using tvac::UsageError;
  try {
    return dispatch(Argv(argv + 1, argv + argc));
  } catch (const UsageError& e) {
    std::cerr << e.what() << "\n";
    return kExitUsage;
  } catch (const tvac::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitFailure;
  }
}
