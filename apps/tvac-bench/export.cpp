// tvac-bench export: recorded runs as CSV.

#include "record/export.h"

#include <filesystem>
#include <iostream>

#include "apps/tvac-bench/shared.h"
#include "record/reader.h"

namespace tvac::apps {

Command exportCommand() {
  return {{"export"},
          "write recorded runs as CSV",
          "Writes recorded runs as CSV for MATLAB, Excel or pandas (columns and units in\n"
          "docs/record.md): one run to --out FILE, or every run to DIR/run-<id>.csv.",
          [](Options& o) {
            o.positional("CAMPAIGN.db", "the campaign record");
            o.option("run", "N", "only this run (default: every run)");
            o.option("out", "PATH",
                     "the CSV file (with --run) or folder (default: beside the database)");
          },
          [](const Options& args) {
            const auto& db = args.positional(0);
            const record::RecordReader record(db);
            // A run id is 1 or more; without --run, every run.
            const long run = args.given("run") ? args.integer("run", 0, 1) : 0;
            if (run > 0) {
              const auto out =
                  args.value("out", std::filesystem::path(db).replace_extension("").string() +
                                        "-run-" + std::to_string(run) + ".csv");
              const auto rows = record::exportRunCsv(record, run, out);
              std::cout << "run " << run << ": " << rows << " samples -> " << out << "\n";
              return cli::kExitOk;
            }
            auto dir = args.value("out", std::filesystem::path(db).parent_path().string());
            if (dir.empty()) dir = ".";
            std::error_code ec;
            std::filesystem::create_directories(dir, ec);
            for (const auto& r : record.runs()) {
              const auto out =
                  (std::filesystem::path(dir) / ("run-" + std::to_string(r.id) + ".csv")).string();
              const auto rows = record::exportRunCsv(record, r.id, out);
              std::cout << "run " << r.id << ": " << rows << " samples -> " << out << "\n";
            }
            return cli::kExitOk;
          }};
}

}  // namespace tvac::apps
