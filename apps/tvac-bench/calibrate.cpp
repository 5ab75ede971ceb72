// tvac-bench calibrate: identify + tune on the suite, and the calibration report.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "analysis/calibration.h"
#include "analysis/suite_tune.h"
#include "apps/tvac-bench/shared.h"
#include "campaign/campaign.h"
#include "common/input_error.h"
#include "common/number_text.h"
#include "common/utc_text.h"
#include "estimator/registry.h"
#include "identify/identify.h"
#include "reports/report_writer.h"
#include "version.h"

namespace tvac::apps {
namespace {

namespace fs = std::filesystem;

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Each fitted run's residuals per node (reading - simulation), decimated for the plots.
std::vector<reports::CalibrationReport::RunResiduals> residuals(
    const estimator::ThermalParameters& fitted,
    const std::vector<estimator::IdentificationRun>& runs) {
  std::vector<reports::CalibrationReport::RunResiduals> out;
  for (const auto& run : runs) {
    const auto sim = estimator::simulatedNodes(fitted, *fitted.air_law, run);
    const double t1 = run.period_s * static_cast<double>(run.node_c.size());
    reports::CalibrationReport::RunResiduals r;
    r.run = run.name;
    r.nodes = fitted.node_names;
    for (std::size_t i = 0; i < fitted.node_names.size(); ++i) {
      reports::Decimator d(0.0, t1, 600, 10.0 * run.period_s);
      for (std::size_t k = 0; k < sim.size(); ++k) {
        d.add(run.period_s * static_cast<double>(k),
              run.node_c[k][static_cast<Eigen::Index>(i)] - sim[k][static_cast<Eigen::Index>(i)]);
      }
      r.traces.push_back(d.finish());
    }
    out.push_back(std::move(r));
  }
  return out;
}

/// Writes the report and says the verdict; the exit code.
int finish(reports::CalibrationReport& report, const std::string& dir,
           const reports::Formats& formats, bool accepted, const std::string& detail) {
  report.accepted = accepted;
  report.verdict_detail = detail;
  const auto files = reports::writeCalibrationReport(report, dir, formats);
  std::cout << (accepted            ? "calibrated: "
                : report.prior_kept ? "PRIOR KEPT: "
                                    : "REFUSED: ")
            << detail << "\n";
  for (const auto& f : files) std::cout << "report: " << f << "\n";
  return accepted ? cli::kExitOk : cli::kExitFailure;
}

struct Identified {
  estimator::IdentificationResult result;
  analysis::HeldOutCheck check;
};

/// Step 1: identify on the fitted runs from the prior, and predict the held-out ones.
Identified identifyStep(const std::string& data, const estimator::ModelFile& prior,
                        const std::vector<estimator::IdentificationRun>& fit,
                        const std::vector<estimator::IdentificationRun>& holdout, double lag_s,
                        reports::CalibrationReport& report) {
  std::cout << "1. identify " << prior.name << " on " << fit.size() << " run(s)...\n" << std::flush;
  const auto t0 = std::chrono::steady_clock::now();
  estimator::IdentificationOptions io;
  Identified out;
  try {
    out.result = estimator::identifyModel(prior.model, fit, io);
  } catch (const std::invalid_argument& e) {
    throw InputError(data, 0, "", e.what());
  }
  const auto& result = out.result;
  const double identify_s = secondsSince(t0);
  out.check =
      analysis::checkHeldOut(result, prior.model.parameters(), io.pressure_exponent, fit, holdout);
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.3f -> %.3f K over the fitted runs, %.1f s", result.start_rmse_c,
                result.final_rmse_c, identify_s);
  report.facts.push_back({"Simulation RMSE", buf});
  report.facts.push_back({"Air law", result.law_choice});
  std::snprintf(buf, sizeof buf,
                "%.4f K (residuals correlated over %.1f samples: %.0f effective samples)",
                result.noise_sd_c, result.autocorrelation_samples, result.effective_samples);
  report.facts.push_back({"Data noise as weighted", buf});
  if (lag_s > 0.0) report.facts.push_back({"Reference lag removed", shortText(lag_s) + " s"});
  for (const auto& e : result.estimates)
    report.parameters.push_back({e.name, e.start, e.prior_sd, e.value, e.sd, e.flag});
  report.nodes = out.check.record.nodes;
  report.residuals = residuals(result.parameters, fit);
  std::printf("   fit %.3f -> %.3f K, %s, %.1f s\n", result.start_rmse_c, result.final_rmse_c,
              result.law_choice.c_str(), identify_s);
  for (const auto& e : result.estimates)
    if (!e.flag.empty()) std::printf("   %s: %s\n", e.name.c_str(), e.flag.c_str());
  return out;
}

/// Step 2: tune the Kalman filter on the suite flown by payloads drawn around the fit.
analysis::SuiteTuneResult tuneStep(const Options& args, const estimator::ModelFile& identified,
                                   const std::vector<estimator::IdentificationRun>& recorded,
                                   double settle_s, reports::CalibrationReport& report) {
  const auto to = suiteTuneFrom(args, settle_s);
  std::cout << "2. tune the Kalman filter on the scenario suite...\n" << std::flush;
  const auto t0 = std::chrono::steady_clock::now();
  const auto tuned = analysis::tuneOnSuite(
      identified.model, identified.fit, estimator::kalmanFilterSettings(), recorded, to,
      [](const std::string& line) { std::cerr << "   " << line << std::endl; });
  const double tune_s = secondsSince(t0);
  report.suite_payloads = tuned.payloads;
  for (const auto& row : tuned.rows) report.suite.push_back({row.name, row.before_c, row.after_c});
  for (std::size_t i = 0; i < tuned.tune.names.size(); ++i)
    report.settings.push_back({tuned.tune.names[i], tuned.tune.start[i],
                               tuned.refused ? tuned.tune.start[i] : tuned.tune.value[i]});
  char buf[256];
  std::snprintf(buf, sizeof buf, "J %.3f -> %.3f K over %zu flights, %d evaluations, %.1f s%s",
                tuned.tune.start_cost_c, tuned.tune.cost_c, tuned.flights, tuned.tune.evaluations,
                tune_s,
                tuned.refused ? (" (refused: " + tuned.why + "; defaults kept)").c_str() : "");
  report.facts.push_back({"Tune on the suite", buf});
  std::printf("   %s\n", buf);
  return tuned;
}

/// Step 3: the model and the campaign's [estimator] table into `dir`; their paths.
std::vector<std::string> writeStep(const std::string& dir, const estimator::ModelFile& identified,
                                   const estimator::EstimatorSettings& settings) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, 0, "", "cannot create the folder: " + ec.message());
  const auto model_path = fs::absolute(fs::path(dir) / "model.toml").string();
  const auto settings_path = (fs::path(dir) / "estimator.toml").string();
  estimator::saveModelFile(identified, model_path);
  std::ofstream f(settings_path);
  f << "# tvac-bench calibrate: the identified model and the settings tuned on the suite\n"
    << campaign::estimatorToml(settings, model_path, true);
  f.close();
  if (!f) throw InputError(settings_path, 0, "", "cannot write the settings");
  return {model_path, settings_path};
}

int calibrate(const Options& args) {
  if (!args.given("out")) args.fail("--out DIR is required");
  const auto dir = *args.value("out");
  reports::Formats formats;
  try {
    formats = reports::parseFormats(args.value("formats", "pdf,html,json"));
  } catch (const std::invalid_argument& e) {
    args.fail(std::string("--formats: ") + e.what());
  }
  const auto prior = modelFrom(args);
  const int nodes = prior.model.size();
  const auto recorded = runsFrom(args, {args.positional(0)}, "also", nodes);
  auto fit = recorded;
  auto holdout = runsFrom(args, {}, "holdout", nodes);
  const double lag_s = args.number("reference-lag", 0.0, Range{0.0, 3600.0, "s"});
  for (auto* runs : {&fit, &holdout})
    for (auto& r : *runs) r = estimator::withProbeLagRemoved(r, lag_s);
  const double settle_s = args.number("settle", 300.0, Range{0.0, 86400.0, "s"});

  reports::CalibrationReport report;
  report.prior_model = prior.name;
  report.created_utc = utcNowText();
  report.software_version = std::string("tvac-bench ") + kVersion;
  for (const auto& r : fit) report.runs.push_back(r.name);
  for (const auto& r : holdout) report.holdout.push_back(r.name);

  const auto id = identifyStep(args.positional(0), prior, fit, holdout, lag_s, report);
  if (!id.check.worse.empty() && !args.flag("accept-worse")) {
    // The fit refused: the prior kept, the filter tuned on it (a tune worse than the defaults
    // on any scenario is refused in turn), so the result is never worse than no calibration.
    std::string why = "held-out nodes predicted worse than by the prior:";
    for (const auto& w : id.check.worse) why += " " + w + ";";
    std::fprintf(stderr, "identification refused (%s); the prior model is kept\n", why.c_str());
    estimator::ModelFile kept = prior;
    kept.source = "the prior " + prior.name + ", kept by tvac-bench calibrate: identification on " +
                  args.positional(0) + " refused (" + why + ")";
    const auto tuned = tuneStep(args, kept, recorded, settle_s, report);
    report.files = writeStep(dir, kept, tuned.settings);
    report.prior_kept = true;
    report.facts.push_back({"Identification", "refused: " + why + " the prior model kept"});
    finish(report, dir, formats, false,
           "identification refused (" + why +
               " fit on runs that excite these nodes, or pass --accept-worse); the prior model "
               "and the settings tuned on it written (paste estimator.toml into the campaign)");
    return cli::kExitOk;  // usable files, never worse than no calibration; the output says so
  }
  const estimator::ModelFile identified{
      "identified", "tvac-bench calibrate from " + args.positional(0),
      estimator::ThermalModel(id.result.parameters), id.check.record};
  const auto tuned = tuneStep(args, identified, recorded, settle_s, report);
  report.files = writeStep(dir, identified, tuned.settings);
  return finish(report, dir, formats, true,
                "model and [estimator] settings written (paste estimator.toml into the campaign)");
}

}  // namespace

Command calibrateCommand() {
  return {
      {"calibrate"},
      "identify the payload, tune the filter on the suite, and write the calibration report",
      "The calibration a test engineer files with the payload (docs/estimator.md, section 7.4):\n"
      "1. identify on DATA (and --also) from --model as the prior, with --holdout runs\n"
      "   predicted per node against the prior (a worse node refuses the fit unless\n"
      "   --accept-worse: the prior model is kept then, and the steps below run on it);\n"
      "   2. tune the Kalman filter on the scenario suite flown by payloads\n"
      "   drawn from the fit's uncertainty, plus the fitted runs (a scenario worse by more than\n"
      "   0.3 K refuses the tune; the default settings are kept then); 3. write into --out the\n"
      "   model (model.toml, with its air law and fit), the campaign's [estimator] table\n"
      "   (estimator.toml) and the report (calibration.pdf, .html, .json: parameters with\n"
      "   prior, fit and sd, residual plots per node, held-out per node, the suite before and\n"
      "   after). Exit 0 with files written, also with the prior kept (the output says\n"
      "   PRIOR KEPT, the report why, its JSON \"prior_kept\": true); 1 on a failure.\n"
      "DATA is a log (tvac-log CSV), a campaign record (every run), or RECORD.db:N (run N).",
      [](Options& o) {
        o.positional("DATA", "a log, a campaign record, or RECORD.db:N");
        o.repeatable("also", "DATA", "more runs to fit");
        o.repeatable("holdout", "DATA", "runs to validate on, not fitted");
        o.option("out", "DIR", "where the model, the settings and the report go (required)");
        o.option("model", "FILE", "the prior (default builtin:table3)");
        o.option("reference-lag", "S",
                 "reference probe lag, s, removed before fitting (default 0; tvac-sim: 8)");
        o.flag("accept-worse",
               "go on even if a held-out node is predicted worse than by the prior");
        declareSuiteTune(o, "the tune on the suite: ");
        o.option("max-evaluations", "N", "the tune's cost evaluations at most (default 60)");
        o.option("formats", "LIST", "report formats, any of pdf,html,json (default all three)");
        o.option("settle", "S", "'after settling' skips the first S seconds (default 300)");
      },
      calibrate};
}

}  // namespace tvac::apps
