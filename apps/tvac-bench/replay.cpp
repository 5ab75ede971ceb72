// tvac-bench replay: the estimator over a sample log, or over every run of a campaign record.

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "analysis/record_io.h"
#include "analysis/tables.h"
#include "apps/tvac-bench/shared.h"
#include "estimator/registry.h"
#include "record/reader.h"

namespace tvac::apps {
namespace {

/// A campaign record: every run re-estimated and compared with what was recorded live.
int replayRecord(const Options& args, const std::string& db,
                 const analysis::ReplayOptions& options) {
  const auto model = modelFrom(args);
  const auto runs =
      analysis::replayRecord(db, model.model, options.estimator, args.integer("run", 0, 0));
  if (runs.empty()) {
    std::cerr << "error: " << db << ": no such run in this record\n";
    return cli::kExitBadInput;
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
    for (const auto& [t, text] : r.events)
      std::printf("         t=%.1f s estimator: %s\n", t, text.c_str());
  }
  return cli::kExitOk;
}

}  // namespace

Command replayCommand() {
  return {{"replay"},
          "run the estimator over a log and print its metrics",
          "Runs the estimator over a sample log and prints the Table 5 metrics of raw T3 and\n"
          "the estimate against the reference: whole test, after settling, per segment.\n"
          "Given a campaign database (CAMPAIGN.db), re-runs the estimator over each recorded run\n"
          "and compares it with the estimate recorded live.",
          [](Options& o) {
            o.positional("LOG", "a sample log (tvac-log CSV) or a campaign record (CAMPAIGN.db)");
            o.flag("json", "print the metrics as JSON");
            o.option("run", "N", "with a database: only this run");
            o.option("series", "FILE",
                     "where the estimate series goes (default: LOG's name + -estimate.csv)");
            o.flag("no-series", "do not write the estimate series");
            o.option("period", "auto|S",
                     "auto (default): each step is the rows' own time difference, the log's "
                     "sample_period_s a hint checked against them; S: every step taken as S s "
                     "whatever the time stamps say (a log whose stamps are known wrong)");
            o.option("lag", "S",
                     "the Kalman filter's fixed-lag smoother: each estimate from the samples up "
                     "to S s after it (the estimator kalman-lag with lag_s S; the series' rows "
                     "are the times the estimates are for)");
            declareEstimatorOptions(o);
          },
          [](const Options& args) {
            auto options = replayFrom(args);
            if (args.value("period", "auto") != "auto")
              options.period_s = args.number("period", 0.0, Range{1e-3, 3600.0, "s"});
            if (args.given("lag")) {
              const auto& name = options.estimator.name;
              if (args.given("estimator") && name != estimator::kKalmanFilter &&
                  name != estimator::kLaggedFilter)
                args.fail("--lag smooths the Kalman filter: give --estimator kalman (or none)");
              options.estimator.name = std::string(estimator::kLaggedFilter);
              options.estimator.kalman.lag_s = args.number("lag", 60.0, Range{1.0, 3600.0, "s"});
            }
            const auto& log = args.positional(0);
            if (record::isSqliteFile(log)) return replayRecord(args, log, options);
            if (!args.flag("no-series")) {
              auto fallback = std::filesystem::path(log);
              fallback.replace_filename(fallback.stem().string() + "-estimate.csv");
              options.series_path = args.value("series", fallback.string());
            }
            const auto model = modelFrom(args);
            checkGainFits(args, options.estimator.gain_w_per_k_s, model);
            checkAirLawFlag(args, model);
            const auto result = analysis::replayLog(log, model.model, options);
            if (args.flag("json")) {
              std::cout << analysis::replayJson({result}, options.estimator, options.settle_s);
              return cli::kExitOk;
            }
            describeEstimator(std::cout, model, options);
            analysis::printTestTable(std::cout, result, options.settle_s);
            if (!options.series_path.empty())
              std::cout << "estimate series: " << options.series_path << "\n";
            return cli::kExitOk;
          }};
}

}  // namespace tvac::apps
