// tvac-bench simulate: one chamber profile on the payload twin, written as a sample log.

#include <filesystem>
#include <iostream>

#include "analysis/offline.h"
#include "apps/tvac-bench/shared.h"
#include "common/input_error.h"
#include "profiles/profile_file.h"

namespace tvac::apps {

Command simulateCommand() {
  return {{"simulate"},
          "run one chamber profile on the payload twin and write its log",
          "Runs one chamber profile on the offline payload twin and writes its sample log\n"
          "(CSV, docs/formats.md) to DIR/<profile>.csv.",
          [](Options& o) {
            o.positional("PROFILE", "a profile file or builtin:NAME");
            o.option("out", "DIR", "output folder (default out/simulate)");
            o.option("model", "FILE", "thermal model the twin perturbs (default builtin:table3)");
            declareTwinOptions(o);
          },
          [](const Options& args) {
            const auto& spec = args.positional(0);
            const auto profile = profiles::loadProfile(spec);
            const auto model = modelFrom(args);
            const auto config = twinFrom(args);
            const auto dir = args.value("out", "out/simulate");
            std::error_code ec;
            std::filesystem::create_directories(dir, ec);
            if (ec)
              throw InputError(dir, 0, "", "cannot create the output folder: " + ec.message());
            const std::string stem = spec.starts_with("builtin:")
                                         ? spec.substr(8)
                                         : std::filesystem::path(spec).stem().string();
            const auto log = (std::filesystem::path(dir) / (stem + ".csv")).string();
            const auto n = analysis::simulateToLog(profile, spec, model, config, log);
            std::cout << "wrote " << n << " samples of " << profile.name << " to " << log << "\n";
            return cli::kExitOk;
          }};
}

}  // namespace tvac::apps
