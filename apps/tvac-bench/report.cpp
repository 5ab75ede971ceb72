// tvac-bench report: acceptance reports from a campaign record.

#include <stdlib.h>

#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "analysis/record_io.h"
#include "apps/tvac-bench/shared.h"
#include "common/input_error.h"
#include "common/url.h"
#include "lab/lab_database.h"
#include "lab/secrets.h"
#include "reports/report_writer.h"

namespace tvac::apps {

Command reportCommand() {
  return {{"report"},
          "write acceptance reports (PDF, HTML, JSON) from a campaign record",
          "Writes acceptance reports from a campaign record: for each run (or --run N) a report\n"
          "with the header, the verdict against the campaign's acceptance limits, the Table 5\n"
          "metrics (whole test, per segment, settled) and the plots; and the campaign summary\n"
          "(the latest run of each test, and the AVG column). Formats: PDF (A4, for signing),\n"
          "self-contained HTML, JSON (every number; docs/reports.md). Reads the record only.",
          [](Options& o) {
            o.positional("CAMPAIGN.db",
                         "the campaign record, or a run of the lab database: "
                         "postgresql://user@host/db/run/UUID (docs/lab.md)");
            o.option("secrets", "FILE",
                     "for a lab database: the owner-only file with database_password (default: "
                     "TVAC_LAB_SECRETS; TVAC_LAB_DATABASE_PASSWORD comes first)");
            o.option("run", "N",
                     "only this run, and no summary (default: every run and the summary)");
            o.option("out", "DIR", "the report folder (default: NAME-reports beside NAME.db)");
            o.option("format", "LIST", "from pdf,html,json (default: all three)");
          },
          [](const Options& args) {
            std::string db = args.positional(0);
            reports::Formats formats;
            try {
              formats = reports::parseFormats(args.value("format", "pdf,html,json"));
            } catch (const std::invalid_argument& e) {
              args.fail(std::string("--format: ") + e.what());
            }
            if (lab::isLabAddress(db)) {
              // A run of the lab database is reported as a record of its own, copied from the lab:
              // the same numbers and plots as from the bench's record.
              const auto uuid = db.substr(db.rfind('/') + 1);
              const auto dir = args.value("out", uuid + "-reports");
              const auto secrets = lab::loadSecrets(args.value("secrets", ""));
              // The run's copy goes to a folder of its own, removed when the reports are made
              // (or fail): --out gets the reports and nothing else.
              std::string scratch =
                  (std::filesystem::temp_directory_path() / "tvac-lab-run-XXXXXX").string();
              if (!::mkdtemp(scratch.data()))
                throw std::runtime_error("cannot make a temporary folder for the lab's run");
              struct Remove {
                std::string dir;
                ~Remove() {
                  std::error_code ec;
                  std::filesystem::remove_all(dir, ec);
                }
              } remove{scratch};
              const auto record = lab::fetchRun(db, secrets.database_password, scratch);
              const auto run = analysis::recordedRuns(record).at(0);
              std::cout << "run " << uuid << " from " << redactedUrl(db) << ":";
              for (const auto& f : reports::writeTestReport(record, run, dir, formats))
                std::cout << " " << f;
              std::cout << "\n";
              return cli::kExitOk;
            }
            const auto dir = args.value("out", reports::defaultReportDir(db));
            const long run = args.given("run") ? args.integer("run", 0, 1) : 0;
            const std::vector<long> runs =
                run > 0 ? std::vector<long>{run} : analysis::recordedRuns(db);
            if (runs.empty())
              throw InputError(db, 0, "runs", "the record holds no runs: nothing to report");
            for (std::size_t i = 0; i < runs.size(); ++i) {
              const auto files = reports::writeTestReport(db, runs[i], dir, formats);
              std::cout << "run " << runs[i] << " (" << i + 1 << "/" << runs.size() << "):";
              for (const auto& f : files) std::cout << " " << f;
              std::cout << "\n" << std::flush;
            }
            if (run <= 0) {
              std::cout << "summary:";
              for (const auto& f : reports::writeCampaignReport(db, dir, formats))
                std::cout << " " << f;
              std::cout << "\n";
            }
            return cli::kExitOk;
          }};
}

}  // namespace tvac::apps
