// tvac-bench identify: the payload's thermal parameters fitted to recorded runs.

#include "identify/identify.h"

#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>

#include "analysis/calibration.h"
#include "apps/tvac-bench/shared.h"
#include "common/input_error.h"

namespace tvac::apps {

namespace {

/// The fit's options from the command line.
estimator::IdentificationOptions identificationFrom(const Options& args) {
  estimator::IdentificationOptions o;
  if (args.given("fixed-exponent")) {
    o.fit_pressure_exponent = false;
    o.pressure_exponent = args.number("fixed-exponent", 0.317, Range{0.0, 2.0, ""});
  }
  const auto law = args.value("law", "choose");
  if (law == "power") {
    o.law = estimator::AirLawForm::kPower;
  } else if (law == "floor") {
    o.law = estimator::AirLawForm::kFloor;
  } else if (law != "choose") {
    args.fail("--law: '" + law + "' is not one of power, floor, choose");
  }
  o.prior_sd_log = args.number("prior-sd", 0.3, Range{0.0, 10.0, ""});
  o.bound_factor = args.number("bound", 5.0, Range{1.0, 1e6, "", true});
  return o;
}

/// Each parameter with prior, fit and sd, the air laws, the noise and the RMSE per node; the
/// parameters the runs did not pin.
std::vector<std::string> printFit(const estimator::IdentificationResult& result,
                                  const std::vector<std::string>& node_names) {
  std::printf("%-32s %12s %12s %12s %12s\n", "parameter", "prior", "prior sd", "fitted", "sd");
  std::vector<std::string> flagged;
  for (const auto& e : result.estimates) {
    std::printf("%-32s %12.5g %12.2g %12.5g %12.2g%s%s\n", e.name.c_str(), e.start, e.prior_sd,
                e.value, e.sd, e.flag.empty() ? "" : "  <- ", e.flag.c_str());
    if (!e.flag.empty()) flagged.push_back(e.name + " " + e.flag);
  }
  std::printf("\nair law: %s\n", result.law_choice.c_str());
  for (const auto& l : result.laws)
    std::printf("  %-16s n %.4f, f %.4f: RMSE %.4f K\n", estimator::airLawFormName(l.form),
                l.law.exponent, l.law.floor, l.rmse_c);
  std::printf(
      "data noise as weighted %.4f K (residuals correlated over %.1f samples: %.0f "
      "effective samples)\n",
      result.noise_sd_c, result.autocorrelation_samples, result.effective_samples);
  std::printf("simulation RMSE over the fitted runs: %.3f -> %.3f K\n", result.start_rmse_c,
              result.final_rmse_c);
  for (std::size_t i = 0; i < node_names.size(); ++i)
    std::printf("  %-14s %.3f K\n", node_names[i].c_str(),
                result.fit_rmse_c[static_cast<Eigen::Index>(i)]);
  return flagged;
}

/// The held-out runs node by node, what the runs did not pin, and the nodes predicted worse.
void printCheck(const analysis::HeldOutCheck& check,
                const std::vector<estimator::IdentificationRun>& holdout, int nodes,
                const std::vector<std::string>& flagged) {
  for (std::size_t k = 0; k < holdout.size(); ++k) {
    const auto& [b, a] = check.per_run[k];
    std::printf("held out %s: RMSE per node, prior -> fitted:", holdout[k].name.c_str());
    for (int i = 0; i < nodes; ++i) std::printf(" %.3f->%.3f", b[i], a[i]);
    std::printf(" K\n");
  }
  if (!flagged.empty()) {
    std::printf("\nnot pinned by these runs (the model file's comments say so too):\n");
    for (const auto& f : flagged) std::printf("  %s\n", f.c_str());
  }
  if (check.worse.empty()) return;
  std::fprintf(stderr,
               "\nWORSE THAN THE PRIOR on held-out runs, node by node (RMSE prior -> fitted):\n");
  for (const auto& w : check.worse) std::fprintf(stderr, "  %s\n", w.c_str());
  std::fprintf(stderr,
               "the fit does not generalise to the held-out runs; fit on runs that excite "
               "these nodes, or pass --accept-worse to keep it anyway\n");
}

int identify(const Options& args) {
  const auto start = modelFrom(args);
  const int nodes = start.model.size();
  auto fit = runsFrom(args, {args.positional(0)}, "also", nodes);
  auto holdout = runsFrom(args, {}, "holdout", nodes);
  const double lag_s = args.number("reference-lag", 0.0, Range{0.0, 3600.0, "s"});
  for (auto* runs : {&fit, &holdout})
    for (auto& r : *runs) r = estimator::withProbeLagRemoved(r, lag_s);
  const auto o = identificationFrom(args);
  std::size_t samples = 0;
  for (const auto& run : fit) {
    samples += run.node_c.size();
    if (run.bridged_references > 0)
      std::cout << run.name << ": " << run.bridged_references
                << " missing reference reading(s) bridged linearly (gaps of at most 30 "
                   "samples)\n";
  }
  std::cout << "fitting " << start.name << " to " << fit.size() << " run(s), " << samples
            << " samples...\n"
            << std::flush;
  const auto t0 = std::chrono::steady_clock::now();
  estimator::IdentificationResult result;
  try {
    result = estimator::identifyModel(start.model, fit, o);
  } catch (const std::invalid_argument& e) {
    throw InputError(args.positional(0), 0, "", e.what());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << result.solver_report << "\n"
            << "took " << std::fixed << std::setprecision(2) << seconds << " s, "
            << result.iterations << " iterations\n\n";
  const auto flagged = printFit(result, start.model.parameters().node_names);
  // Held out: the fitted model against the prior (the start model with its own law, or the
  // exponent identify started from), node by node, over every held-out sample.
  const auto check =
      analysis::checkHeldOut(result, start.model.parameters(), o.pressure_exponent, fit, holdout);
  printCheck(check, holdout, nodes, flagged);
  const bool refused = !check.worse.empty() && !args.flag("accept-worse");
  if (auto out = args.value("out")) {
    if (refused) {
      std::fprintf(stderr, "model not written to %s\n", out->c_str());
    } else {
      estimator::ModelFile file{"identified", "tvac-bench identify from " + args.positional(0),
                                estimator::ThermalModel(result.parameters), check.record};
      estimator::saveModelFile(file, *out);
      std::cout << "model written to " << *out << " (with its air law; --model uses it as it is)\n";
    }
  }
  return refused ? cli::kExitFailure : cli::kExitOk;
}

}  // namespace

Command identifyCommand() {
  return {
      {"identify"},
      "fit the payload's thermal parameters to recorded runs",
      "Fits the payload's heat capacities, conductances, air conductances and their pressure\n"
      "law to recorded runs with T4 measured: the model simulated from each run's first\n"
      "reading with the recorded heater power and reference T4 as inputs, against the node\n"
      "temperatures. A maximum a posteriori fit (Ceres Solver): the starting model is a prior\n"
      "(each capacity and conductance +-30 % at 1 sd, the exponent +-0.15), the data weighted\n"
      "by their noise and its correlation, so what the runs do not inform stays near the\n"
      "prior. Both air laws are fitted, the pure power law and the radiative floor, and the\n"
      "evidence (BIC) chooses. Prints each parameter with prior, fit and sd, and names those\n"
      "at a bound or with an sd larger than their value. Validates on --holdout runs per node\n"
      "against the prior; if any node is predicted worse (by more than 1 %), says so, writes\n"
      "no model and exits 1, unless --accept-worse. The model written (--out) carries the law and "
      "the fit, so every\n"
      "command given it with --model uses them as they are.\n"
      "DATA is a log (tvac-log CSV), a campaign record (every run), or RECORD.db:N (run N).",
      [](Options& o) {
        o.positional("DATA", "a log, a campaign record, or RECORD.db:N");
        o.repeatable("also", "DATA", "more runs to fit");
        o.repeatable("holdout", "DATA", "runs to validate on, not fitted");
        o.option(
            "model", "FILE",
            "starting model and prior (default builtin:table3); its links are the ones fitted");
        o.option("out", "FILE", "write the fitted model here (default: print only)");
        o.option("law", "FORM", "air law: power, floor or choose (default: choose by evidence)");
        o.option("fixed-exponent", "N", "keep the pressure exponent at N instead of fitting it");
        o.option("prior-sd", "S",
                 "prior spread of each capacity and conductance, 1 sd in log space (default 0.3; "
                 "0: no prior, plain least squares)");
        o.option("bound", "F", "each parameter stays within [start / F, start * F] (default 5)");
        o.option("reference-lag", "S",
                 "reference probe lag, s: fit to T_ref + S dT_ref/dt (default 0; tvac-sim: 8)");
        o.flag("accept-worse",
               "write the model and exit 0 even if a held-out node is predicted worse than by "
               "the prior");
      },
      identify};
}

}  // namespace tvac::apps
