// tvac-bench tune: the estimator's gains picked on recorded runs, written as [estimator].

#include "estimator/identify/tune.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "apps/tvac-bench/shared.h"
#include "bench/campaign.h"
#include "common/input_error.h"

namespace tvac::apps {

Command tuneCommand() {
  return {
      {"tune"},
      "pick the observer's or the Kalman filter's gains on recorded runs",
      "Picks the estimator's gains that minimise J = the mean over the runs of the RMSE of\n"
      "(T4 reference - estimate) after --settle seconds: the observer gain G (--estimator\n"
      "physical or paper) or the Kalman filter's process noises (--estimator kalman), by\n"
      "NLopt's bounded derivative-free BOBYQA (COBYLA for the single G) in log space. Prints J\n"
      "before and after (never worse) and writes the [estimator] settings to --out.\n"
      "DATA is a log (tvac-log CSV), a campaign record (every run), or RECORD.db:N (run N).",
      [](Options& o) {
        o.positional("DATA", "a log, a campaign record, or RECORD.db:N");
        o.repeatable("also", "DATA", "more runs to tune on");
        o.repeatable("holdout", "DATA", "runs to check the tuned settings on, not tuned on");
        o.option("out", "FILE", "write the tuned [estimator] settings (TOML) here");
        o.option("max-evaluations", "N", "cost evaluations at most (default 200)");
        declareEstimatorOptions(o);
      },
      [](const Options& args) {
        const auto model = modelFrom(args);
        checkAirLawFlag(args, model);
        const auto ro = replayFrom(args);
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
        if (auto out = args.value("out")) {
          std::ofstream f(*out);
          f << "# tuned by tvac-bench tune on " << args.positional(0) << ": J " << r.start_cost_c
            << " -> " << r.cost_c << " K\n"
            << bench::estimatorToml(r.settings, args.value("model", ""),
                                    model.model.parameters().air_law.has_value());
          f.close();
          if (!f) throw InputError(*out, 0, "", "cannot write the tuned settings");
          std::cout << "settings written to " << *out
                    << " (paste into the campaign's [estimator])\n";
        }
        return cli::kExitOk;
      }};
}

}  // namespace tvac::apps
