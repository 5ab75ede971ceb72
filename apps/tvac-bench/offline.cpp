// tvac-bench offline: Test I-III on the payload twin, replayed, as the paper's Table 5.

#include "analysis/offline.h"

#include <iostream>

#include "analysis/tables.h"
#include "apps/tvac-bench/shared.h"
#include "version.h"

namespace tvac::apps {

Command offlineCommand() {
  return {
      {"offline"},
      "simulate Test I-III on the payload twin and print the Table 5 comparison",
      "The main job until the live bench lands: simulates Test I, II and III on the\n"
      "offline payload twin, writes each log, replays the estimator over it and prints the\n"
      "paper's Table 5 comparison of raw T3 and the estimate against the reference.",
      [](Options& o) {
        o.option("out", "DIR", "where logs and estimate series go (default out/offline)");
        o.repeatable("profile", "SPEC",
                     "run this profile instead of Test I-III (file or builtin:NAME)");
        o.flag("json", "print the metrics as JSON instead of tables");
        declareEstimatorOptions(o);
        declareTwinOptions(o);
      },
      [](const Options& args) {
        analysis::OfflineOptions o;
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
        const auto results = analysis::runOffline(o, model, progress);
        if (json) {
          std::cout << analysis::replayJson(results, o.replay.estimator, o.replay.settle_s);
          return cli::kExitOk;
        }
        std::cout << "\n";
        analysis::printCampaignTable(std::cout, results);
        std::cout << "\nPer test, per segment and after settling: tvac-bench replay " << o.out_dir
                  << "/test1.csv (and test2, test3).\nPaper, Table 5 AVG: RMSE 28.67 (raw T3) -> "
                     "15.76 (estimate), R² 0.02 -> 0.76.\n";
        return cli::kExitOk;
      }};
}

}  // namespace tvac::apps
