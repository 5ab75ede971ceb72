// tvac-bench identify: the payload's thermal parameters fitted to recorded runs.

#include "estimator/identify/identify.h"

#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>

#include "apps/tvac-bench/shared.h"
#include "common/input_error.h"

namespace tvac::apps {

Command identifyCommand() {
  return {
      {"identify"},
      "fit the payload's thermal parameters to recorded runs",
      "Fits the payload's heat capacities, conductances and air conductances (and the air\n"
      "conductances' pressure exponent) to recorded runs with T4 measured, by bounded\n"
      "nonlinear least squares (Ceres Solver): the model simulated from each run's first\n"
      "reading with the recorded heater power and reference T4 as inputs, against the node\n"
      "temperatures. Prints the fit (RMSE per node, each parameter with its standard\n"
      "deviation), validates on --holdout runs, and writes the fitted model.\n"
      "DATA is a log (tvac-log CSV), a campaign record (every run), or RECORD.db:N (run N).",
      [](Options& o) {
        o.positional("DATA", "a log, a campaign record, or RECORD.db:N");
        o.repeatable("also", "DATA", "more runs to fit");
        o.repeatable("holdout", "DATA", "runs to validate on, not fitted");
        o.option("model", "FILE",
                 "starting model (default builtin:table3); its links are the ones fitted");
        o.option("out", "FILE", "write the fitted model here (default: print only)");
        o.option("fixed-exponent", "N", "keep the pressure exponent at N instead of fitting it");
        o.option("bound", "F", "each parameter stays within [start / F, start * F] (default 5)");
        o.option("reference-lag", "S",
                 "reference probe lag, s: fit to T_ref + S dT_ref/dt (default 0; tvac-sim: 8)");
      },
      [](const Options& args) {
        const auto start = modelFrom(args);
        const int nodes = start.model.size();
        auto fit = runsFrom(args, {args.positional(0)}, "also", nodes);
        auto holdout = runsFrom(args, {}, "holdout", nodes);
        const double lag_s = args.number("reference-lag", 0.0, Range{0.0, 3600.0, "s"});
        for (auto* runs : {&fit, &holdout})
          for (auto& r : *runs) r = estimator::withProbeLagRemoved(r, lag_s);
        estimator::IdentificationOptions o;
        if (args.given("fixed-exponent")) {
          o.fit_pressure_exponent = false;
          o.pressure_exponent = args.number("fixed-exponent", 0.317, Range{0.0, 2.0, ""});
        }
        o.bound_factor = args.number("bound", 5.0, Range{1.0, 1e6, "", true});
        std::size_t samples = 0;
        for (const auto& r : fit) samples += r.node_c.size();
        for (const auto& run : fit) {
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
          const auto before =
              estimator::simulationRmse(start.model.parameters(), o.pressure_exponent, h);
          const auto after =
              estimator::simulationRmse(result.parameters, result.pressure_exponent, h);
          std::printf("held out %s: RMSE per node", h.name.c_str());
          for (int i = 0; i < nodes; ++i) std::printf(" %.3f->%.3f", before[i], after[i]);
          std::printf(" K\n");
        }
        std::printf(
            "pressure exponent %.4f (set pressure_exponent in the campaign's [estimator] for the "
            "Kalman filter)\n",
            result.pressure_exponent);
        if (auto out = args.value("out")) {
          estimator::ModelFile file{"identified", "tvac-bench identify from " + args.positional(0),
                                    estimator::ThermalModel(result.parameters)};
          estimator::saveModelFile(file, *out);
          std::cout << "model written to " << *out << "\n";
        }
        return cli::kExitOk;
      }};
}

}  // namespace tvac::apps
