// tvac-bench suite: the scenario suite on the twin, one table, fixed bounds.

#include "analysis/suite.h"

#include <algorithm>
#include <iostream>

#include "analysis/suite_calibration.h"
#include "apps/tvac-bench/shared.h"
#include "common/number_rule.h"
#include "estimator/registry.h"

namespace tvac::apps {

Command suiteCommand() {
  return {
      {"suite"},
      "run the estimators over the scenario suite on the twin and judge the bounds",
      "Runs every scenario of the suite (Test I-III, a radiosonde ascent, sinusoidal air, a\n"
      "+20 K step, a pressure cycle, a stuck sensor, lost frames and a gap, unknown board heat,\n"
      "sensor biases, an open heater) on payloads drawn +-5 % and +-20 % around the model, with\n"
      "a pressure law of the air conductances that is not the estimator's, at 4 s and 1 s\n"
      "frames, and prints each estimator's RMSE after settling and the bounds that failed\n"
      "(docs/estimator.md, section 8). Exit 0 when every bound holds, 1 when one fails.",
      [](Options& o) {
        o.option("model", "FILE",
                 "the estimator's thermal model; the payloads are drawn around it (default: "
                 "builtin:table3)");
        std::string help;
        for (const auto& v : analysis::suiteEstimators())
          help +=
              (help.empty() ? "" : ", ") + std::string(v.name) + " (" + std::string(v.help) + ")";
        std::string defaults;
        for (const auto& e : analysis::SuiteOptions{}.estimators)
          defaults += (defaults.empty() ? "" : ", ") + e;
        o.repeatable("estimator", "NAME",
                     "an estimator of the registry (" + estimator::estimatorList(false) + "), or " +
                         help + " (default: " + defaults + ")");
        o.option("judge", "NAME",
                 "the estimator the bounds judge (default: kalman if run, else the first live "
                 "one)");
        o.repeatable("scenario", "NAME", "run only this scenario (default: all of them)");
        o.option("seeds", "N", "payloads per spread, seeds K..K+N-1 (default 3)");
        o.option("first-seed", "K",
                 "the first seed (default 1); e.g. 101 to choose settings on payloads the "
                 "default table does not judge");
        o.option("period", "S", "only this frame period, s (default: 4 and 1)");
        o.option("truth-floor", "F",
                 "the truth's air-law floor f, fixed (default: drawn per seed from 0.2-0.4)");
        o.option("truth-exponent", "N",
                 "the truth's air-law exponent n, fixed (default: drawn per seed from 0.4-0.6)");
        o.option("series", "DIR", "write each run's samples and estimates as CSV into DIR");
        o.flag("calibrate-tune",
               "the calibrated estimators also tune the filter on the suite per payload, as "
               "calibrate does (about 25 s per payload)");
        o.flag("json", "print every run and every check as JSON instead of the table");
        declareEstimatorTuning(o);
      },
      [](const Options& args) {
        analysis::SuiteOptions s;
        if (auto e = args.values("estimator"); !e.empty()) s.estimators = e;
        for (const auto& name : s.estimators) {
          if (!analysis::findSuiteEstimator(name)) {
            args.fail("--estimator '" + name +
                      "' is not one of: " + analysis::suiteEstimatorList());
          }
        }
        s.judged = args.value("judge", "");
        if (!s.judged.empty() &&
            std::find(s.estimators.begin(), s.estimators.end(), s.judged) == s.estimators.end())
          args.fail("--judge '" + s.judged + "' is not one of the estimators run");
        if (auto names = args.values("scenario"); !names.empty()) {
          std::vector<analysis::Scenario> chosen;
          for (const auto& name : names) {
            auto it = std::find_if(s.scenarios.begin(), s.scenarios.end(),
                                   [&](const analysis::Scenario& x) { return x.name == name; });
            if (it == s.scenarios.end()) {
              std::string list;
              for (const auto& x : s.scenarios) list += (list.empty() ? "" : ", ") + x.name;
              args.fail("--scenario '" + name + "' is not one of: " + list);
            }
            chosen.push_back(*it);
          }
          s.scenarios = chosen;
        }
        const long seeds = args.integer("seeds", 3, 1);
        if (seeds > 100) args.fail("--seeds: at most 100");
        const long first = args.integer("first-seed", 1, 1);
        if (first > 1000000) args.fail("--first-seed: at most 1000000");
        s.seeds.clear();
        for (long i = first; i < first + seeds; ++i)
          s.seeds.push_back(static_cast<std::uint64_t>(i));
        if (args.given("period")) s.periods_s = {args.number("period", 4.0, Range{0.1, 60.0, "s"})};
        s.series_dir = args.value("series", "");
        if (args.given("truth-floor"))
          s.truth_floor = args.number("truth-floor", 0.0, Range{0.0, 1.0, ""});
        if (args.given("truth-exponent"))
          s.truth_exponent = args.number("truth-exponent", 0.0, Range{0.0, 2.0, ""});
        analysis::ReplayOptions r;
        tuningFrom(args, r);
        s.settings = r.estimator;
        s.settle_s = r.settle_s;
        const auto model = modelFrom(args);
        checkAirLawFlag(args, model);
        for (const auto& e : s.estimators)
          if (e.rfind("calibrated", 0) == 0)
            s.calibrate = analysis::twinCalibration(
                model.model, {},
                args.flag("calibrate-tune") ? std::optional(analysis::SuiteTuneOptions{})
                                            : std::nullopt);
        const bool json = args.flag("json");
        const auto result = analysis::runSuite(s, model.model, [&](const std::string& line) {
          if (!json) std::cerr << "suite: " << line << std::endl;
        });
        if (json) {
          std::cout << analysis::suiteJson(result, s);
        } else {
          std::cout << "tvac-bench suite on the twin: model " << model.name << ", "
                    << s.seeds.size()
                    << " payload(s) per spread; truth's air law g0 (f + (1 - f) "
                       "(p/p0)^n), f 0.2-0.4, n 0.4-0.6\n";
          analysis::printSuite(std::cout, result, s);
        }
        return result.passed() ? cli::kExitOk : cli::kExitFailure;
      }};
}

}  // namespace tvac::apps
