// tvac-bench tune: the estimator's gains picked on recorded runs, written as [estimator].

#include "identify/tune.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "analysis/suite_tune.h"
#include "apps/tvac-bench/shared.h"
#include "campaign/campaign.h"
#include "common/input_error.h"
#include "common/number_text.h"

namespace tvac::apps {

namespace {

void writeSettings(const Options& args, const estimator::ModelFile& model,
                   const estimator::EstimatorSettings& settings, const std::string& comment) {
  const auto out = args.value("out");
  if (!out) return;
  std::ofstream f(*out);
  f << "# " << comment << "\n"
    << campaign::estimatorToml(settings, args.value("model", ""),
                               model.model.parameters().air_law.has_value());
  f.close();
  if (!f) throw InputError(*out, 0, "", "cannot write the tuned settings");
  std::cout << "settings written to " << *out << " (paste into the campaign's [estimator])\n";
}

/// tune --suite: the Kalman filter's noises on the scenario suite (bench/suite_tune.h).
int tuneOnTheSuite(const Options& args, const estimator::ModelFile& model,
                   const analysis::ReplayOptions& ro) {
  std::vector<estimator::IdentificationRun> recorded;
  if (args.hasPositional(0))
    recorded = runsFrom(args, {args.positional(0)}, "also", model.model.size());
  const auto o = suiteTuneFrom(args, ro.settle_s);
  const auto t0 = std::chrono::steady_clock::now();
  analysis::SuiteTuneResult r;
  try {
    r = analysis::tuneOnSuite(model.model, model.fit, ro.estimator, recorded, o,
                              [](const std::string& line) { std::cerr << line << std::endl; });
  } catch (const std::invalid_argument& e) {
    args.fail(e.what());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "tuned on the suite: %zu flights at %g s frames, payloads %s; J (mean + %.1f x worst "
      "scenario RMSE after %.0f s) %.3f -> %.3f K in %d evaluations, %.1f s\n",
      r.flights, o.period_s, r.payloads.c_str(), o.worst_weight, o.settle_s, r.tune.start_cost_c,
      r.tune.cost_c, r.tune.evaluations, seconds);
  for (const auto& name : r.tune.raised)
    std::printf("  %s started below its physical floor and was raised to it\n", name.c_str());
  std::printf("\n%-18s %10s %10s\n", "scenario", "before", "after");
  for (const auto& row : r.rows)
    std::printf("%-18s %8.2f K %8.2f K%s\n", row.name.c_str(), row.before_c, row.after_c,
                row.after_c > row.before_c + o.max_worse_c ? "  <- worse" : "");
  std::printf("\n");
  for (std::size_t i = 0; i < r.tune.names.size(); ++i)
    std::printf("  %-30s %.4g -> %.4g\n", r.tune.names[i].c_str(), r.tune.start[i],
                r.tune.value[i]);
  if (r.refused) {
    std::fprintf(stderr, "REFUSED: %s; the start is kept%s\n", r.why.c_str(),
                 args.given("out") ? " (nothing written)" : "");
    return cli::kExitFailure;
  }
  char comment[160];
  std::snprintf(comment, sizeof comment, "tuned by tvac-bench tune --suite: J %.4g -> %.4g K",
                r.tune.start_cost_c, r.tune.cost_c);
  writeSettings(args, model, r.settings, comment);
  return cli::kExitOk;
}

}  // namespace

Command tuneCommand() {
  return {
      {"tune"},
      "pick the observer's or the Kalman filter's gains on recorded runs",
      "Picks the estimator's gains that minimise J = the mean over the runs of the RMSE of\n"
      "(T4 reference - estimate) after --settle seconds: the observer gain G (--estimator\n"
      "physical or paper) or the Kalman filter's process noises (--estimator kalman), by\n"
      "NLopt's bounded derivative-free BOBYQA (COBYLA for the single G) in log space. Prints J\n"
      "before and after (never worse) and writes the [estimator] settings to --out.\n"
      "With --suite, the Kalman filter is tuned on the scenario suite instead: every flight and\n"
      "fault of `tvac-bench suite` flown at --period by --seeds payloads drawn around --model\n"
      "(from its fit's uncertainty when it carries one, else +-5 %), plus DATA if given; J is\n"
      "the mean over scenarios plus half the worst; the heat-bias noise stays above what an\n"
      "unmodelled 0.5 W needs; a result that makes any scenario worse by more than 0.3 K is\n"
      "refused (exit 1, the start kept). Prints each scenario before and after.\n"
      "DATA is a log (tvac-log CSV), a campaign record (every run), or RECORD.db:N (run N).",
      [](Options& o) {
        o.positional("DATA", "a log, a campaign record, or RECORD.db:N (optional with --suite)",
                     false);
        o.flag("suite", "tune the Kalman filter on the scenario suite (and DATA, if given)");
        declareSuiteTune(o, "--suite: ");
        o.repeatable("also", "DATA", "more runs to tune on");
        o.repeatable("holdout", "DATA", "runs to check the tuned settings on, not tuned on");
        o.option("out", "FILE", "write the tuned [estimator] settings (TOML) here");
        o.option("max-evaluations", "N", "cost evaluations at most (default 200; with --suite 60)");
        declareEstimatorOptions(o);
      },
      [](const Options& args) {
        const auto model = modelFrom(args);
        checkAirLawFlag(args, model);
        const auto ro = replayFrom(args);
        if (args.flag("suite")) return tuneOnTheSuite(args, model, ro);
        if (!args.hasPositional(0)) args.fail("DATA is required (or --suite)");
        const auto runs = runsFrom(args, {args.positional(0)}, "also", model.model.size());
        const auto holdout = runsFrom(args, {}, "holdout", model.model.size());
        estimator::TuneOptions o;
        o.settle_s = ro.settle_s;
        o.max_evaluations =
            static_cast<int>(args.number("max-evaluations", 200, Range{1, 1e5, ""}));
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
        std::printf("J (mean RMSE after %.0f s): %.3f -> %.3f K in %d evaluations, %.1f s\n",
                    o.settle_s, r.start_cost_c, r.cost_c, r.evaluations, seconds);
        if (!holdout.empty()) {
          std::printf("held out, %zu run(s): J %.3f -> %.3f K\n", holdout.size(),
                      estimator::tuningCost(model.model, ro.estimator, holdout, o.settle_s),
                      estimator::tuningCost(model.model, r.settings, holdout, o.settle_s));
        }
        for (std::size_t i = 0; i < r.names.size(); ++i)
          std::printf("  %-30s %.4g -> %.4g\n", r.names[i].c_str(), r.start[i], r.value[i]);
        writeSettings(args, model, r.settings,
                      "tuned by tvac-bench tune on " + args.positional(0) + ": J " +
                          shortText(r.start_cost_c) + " -> " + shortText(r.cost_c) + " K");
        return cli::kExitOk;
      }};
}

}  // namespace tvac::apps
