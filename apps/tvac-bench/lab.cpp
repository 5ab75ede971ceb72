// tvac-bench lab: the lab database (docs/lab.md): create it, sync records into it, list its runs.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>
#include <iterator>
#include <string>

#include "apps/lab_link.h"
#include "apps/tvac-bench/shared.h"
#include "campaign/campaign.h"
#include "common/number_text.h"
#include "common/url.h"
#include "lab/lab_database.h"
#include "lab/payloads.h"
#include "lab/secrets.h"
#include "record/reader.h"

namespace tvac::apps {
namespace {

void secretsOption(Options& o) {
  o.option("secrets", "FILE",
           "the owner-only TOML file with database_password (default: TVAC_LAB_SECRETS; the "
           "environment's TVAC_LAB_DATABASE_PASSWORD comes first)");
}

lab::LabDatabase connect(const Options& args, const std::string& url) {
  // A wrong address, or one that carries a secret, before any server is asked.
  if (const auto problem = serverAddressProblem(url, {"postgresql", "postgres"}); !problem.empty())
    args.fail("URL: " + problem);
  const auto secrets = lab::loadSecrets(args.value("secrets", ""));
  return lab::LabDatabase(url, secrets.database_password);
}

}  // namespace

Command labCommand() {
  return {{"lab"},
          "the lab database: create it, sync records into it, list its runs",
          "The lab's PostgreSQL database holds the records of every bench (docs/lab.md).\n"
          "Passwords come from the environment or an owner-only secrets file, never from\n"
          "the command line.",
          nullptr,
          nullptr};
}

Command labInitCommand() {
  return {{"lab", "init"},
          "create or migrate the lab schema; give each bench a role of its own",
          "Creates the schema 'tvac' (or brings an older one up to this version) with row-level\n"
          "security: each --bench ID may be written only by its role (default tvac_bench_<id>,\n"
          "created with a new password written to DIR/ID.toml when --new-secrets DIR is\n"
          "given), which may insert only that bench's rows and read everything; each --reader\n"
          "only reads. Nobody but the owner changes or deletes: the records are append-only.\n"
          "Run it as the schema's owner (a role that may create schemas and roles).",
          [](Options& o) {
            o.positional("URL", "the lab database, postgresql://user@host[:port]/db");
            o.repeatable("bench", "ID[=ROLE]",
                         "a bench and the role that writes its rows (one role may write several "
                         "benches)");
            o.repeatable("reader", "ROLE", "a role that may only read: the Lab tab, reports");
            o.option("new-secrets", "DIR",
                     "create a missing bench role with a new password, written (owner only) to "
                     "DIR/ID.toml as database_password");
            secretsOption(o);
          },
          [](const Options& args) {
            lab::LabDatabase::InitOptions o;
            for (const auto& b : args.values("bench")) {
              const auto eq = b.find('=');
              const std::string id = b.substr(0, eq);
              if (!campaign::isBenchId(id))
                args.fail("--bench '" + id + "': a bench id is letters, digits, '-', '_' and '.'");
              o.benches.emplace_back(id, eq == std::string::npos ? "" : b.substr(eq + 1));
            }
            o.readers = args.values("reader");
            o.new_secrets_dir = args.value("new-secrets", "");
            auto db = connect(args, args.positional(0));
            const auto r = db.init(o);
            std::cout << "lab schema " << lab::kLabSchema << " in " << db.where()
                      << (r.found == 0 ? " (created)"
                          : r.found == lab::kLabSchema
                              ? " (already there)"
                              : " (migrated from " + std::to_string(r.found) + ")")
                      << "\n";
            for (const auto& g : r.benches) {
              std::cout << "bench " << g.bench << ": role " << g.role
                        << (g.created ? " created, its password in " + g.secrets_file : "")
                        << "; inserts only this bench's rows\n";
            }
            for (const auto& reader : o.readers) std::cout << "role " << reader << ": reads only\n";
            return 0;
          }};
}

Command labSyncCommand() {
  return {{"lab", "sync"},
          "copy what the lab database lacks of a campaign record",
          "Copies the runs, samples, readings, events, estimates, metrics and limits of the\n"
          "record DB that the lab database does not hold yet, in bulk, one transaction per run.\n"
          "Running it again, after a crash or a resume, copies only what is new: every row is\n"
          "there exactly once.",
          [](Options& o) {
            o.positional("DB", "the campaign record (SQLite)");
            o.positional("URL", "the lab database, postgresql://user@host[:port]/db");
            o.option("bench", "ID", "the bench that wrote the record (default: the host name)");
            secretsOption(o);
          },
          [](const Options& args) {
            const std::string record = args.positional(0);
            (void)record::RecordReader(record);  // a clear error for a file that is not one
            auto db = connect(args, args.positional(1));
            const std::string bench = args.value("bench", defaultBenchId());
            const auto r = db.sync(
                record, bench, [](const std::string& line) { std::cout << "  " << line << "\n"; });
            std::cout << "synced " << record << " into " << db.where() << ": " << r.runs
                      << " run(s), " << r.runs_new << " new; copied " << r.samples << " sample(s), "
                      << r.readings << " reading(s), " << r.events << " event(s), " << r.estimates
                      << " estimate(s), " << r.states << " state change(s) in "
                      << fixedText(r.seconds, 2) << " s\n";
            return 0;
          }};
}

Command labCheckCommand() {
  return {{"lab", "check"},
          "say whether the lab database holds exactly what a record holds",
          "For each run of the record DB: its rows in the record and in the lab (samples,\n"
          "readings, events, estimates, states) and a checksum of its samples, compared. Exit 0\n"
          "when the lab holds every run exactly, 1 when a run differs or is missing (run\n"
          "'tvac-bench lab sync' to copy what is missing).",
          [](Options& o) {
            o.positional("DB", "the campaign record (SQLite)");
            o.positional("URL", "the lab database, postgresql://user@host[:port]/db");
            secretsOption(o);
          },
          [](const Options& args) {
            const std::string record = args.positional(0);
            const record::RecordReader reader(record);
            auto db = connect(args, args.positional(1));
            int differ = 0, runs = 0;
            for (const auto& run : reader.runs()) {
              ++runs;
              const auto full = reader.run(run.id);
              std::int64_t estimates = 0;
              for (const auto& [label, v] : full.companions)
                estimates += static_cast<std::int64_t>(v.size());
              const auto lab = db.counts(run.uuid);
              std::cout << "run " << run.id << " (" << run.uuid << "): ";
              if (!lab) {
                ++differ;
                std::cout << "missing from the lab\n";
                continue;
              }
              const double want = lab::recordChecksum(full.samples);
              const bool same =
                  lab->samples == static_cast<std::int64_t>(full.samples.size()) &&
                  lab->readings == static_cast<std::int64_t>(full.readings.size()) &&
                  lab->events == static_cast<std::int64_t>(full.events.size()) &&
                  lab->estimates == estimates && lab->state == run.recorded_state &&
                  std::abs(lab->checksum - want) <= 1e-9 * std::max(1.0, std::abs(want));
              if (!same) ++differ;
              std::cout << (same ? "equal" : "DIFFERS") << ": samples " << full.samples.size()
                        << "/" << lab->samples << ", readings " << full.readings.size() << "/"
                        << lab->readings << ", events " << full.events.size() << "/" << lab->events
                        << ", estimates " << estimates << "/" << lab->estimates << ", state "
                        << run.recorded_state << "/" << lab->state << " (record/lab)\n";
            }
            std::cout << record << (differ == 0 ? ": the lab holds all " : ": the lab differs in ")
                      << (differ == 0 ? runs : differ) << " run(s)"
                      << (differ == 0 ? " exactly" : " of " + std::to_string(runs)) << "\n";
            return differ == 0 ? 0 : 1;
          }};
}

/// The run states a lab run can be in (the record's RunState names), for --verdict.
constexpr const char* kRunStates[] = {"passed",  "failed",      "aborted", "error",
                                      "invalid", "interrupted", "running"};

/// --since is an ISO 8601 date (YYYY-MM-DD) or date and time (YYYY-MM-DDTHH:MM[:SS][Z]) of the
/// calendar; --verdict one of kRunStates. Anything else was a filter matching nothing, silently.
void checkRunFilters(const Options& args, const lab::RunFilter& f) {
  if (!f.state.empty() && std::none_of(std::begin(kRunStates), std::end(kRunStates),
                                       [&](const char* s) { return f.state == s; })) {
    std::string list;
    for (const char* s : kRunStates) list += std::string(list.empty() ? "" : ", ") + s;
    args.fail("--verdict '" + f.state + "' is not a run state: " + list);
  }
  if (f.since_utc.empty()) return;
  const std::string& d = f.since_utc;
  auto digits = [&](std::size_t at, std::size_t n, int lo, int hi) {
    if (d.size() < at + n) return false;
    int v = 0;
    for (std::size_t i = at; i < at + n; ++i) {
      if (!std::isdigit(static_cast<unsigned char>(d[i]))) return false;
      v = v * 10 + (d[i] - '0');
    }
    return v >= lo && v <= hi;
  };
  bool ok = d.size() >= 10 && digits(0, 4, 1970, 9999) && d[4] == '-' && digits(5, 2, 1, 12) &&
            d[7] == '-' && digits(8, 2, 1, 31);
  if (ok) {
    const int year = std::stoi(d.substr(0, 4)), month = std::stoi(d.substr(5, 2)),
              day = std::stoi(d.substr(8, 2));
    const int days[] = {31, (year % 4 == 0 && (year % 100 != 0 || year % 400 == 0)) ? 29 : 28,
                        31, 30,
                        31, 30,
                        31, 31,
                        30, 31,
                        30, 31};
    ok = day <= days[month - 1];
  }
  if (ok && d.size() > 10) {
    std::string rest = d.substr(10);
    if (rest.back() == 'Z') rest.pop_back();
    ok = (rest.size() == 6 || rest.size() == 9) && (rest[0] == 'T' || rest[0] == ' ') &&
         digits(11, 2, 0, 23) && d[13] == ':' && digits(14, 2, 0, 59) &&
         (rest.size() == 6 || (d[16] == ':' && digits(17, 2, 0, 59)));
  }
  if (!ok) {
    args.fail("--since '" + d +
              "' is not an ISO 8601 date of the calendar: give YYYY-MM-DD or "
              "YYYY-MM-DDTHH:MM[:SS][Z] (UTC), e.g. 2026-12-19");
  }
}

Command labRunsCommand() {
  return {{"lab", "runs"},
          "list the runs in the lab database, across benches",
          "Lists the lab's runs (oldest first): UUID, bench, campaign, payload serial, test,\n"
          "state and samples. The filters combine.",
          [](Options& o) {
            o.positional("URL", "the lab database, postgresql://user@host[:port]/db");
            o.option("payload", "SERIAL", "only runs of this payload serial");
            o.option("since", "DATE", "only runs started on or after DATE (ISO 8601, UTC)");
            o.option("verdict", "STATE",
                     "only runs in this state: passed, failed, aborted, error, invalid, "
                     "interrupted, running");
            o.option("bench", "ID", "only runs of this bench");
            o.flag("json", "print a JSON array instead of the table");
            secretsOption(o);
          },
          [](const Options& args) {
            lab::RunFilter f;
            f.payload_serial = args.value("payload", "");
            f.since_utc = args.value("since", "");
            f.state = args.value("verdict", "");
            f.bench = args.value("bench", "");
            checkRunFilters(args, f);  // before the server is asked anything
            auto db = connect(args, args.positional(0));
            const auto runs = db.runs(f);
            if (args.flag("json")) {
              std::cout << "[";
              for (std::size_t i = 0; i < runs.size(); ++i) {
                const auto& r = runs[i];
                std::cout << (i ? ",\n " : "") << "{\"uuid\":" << lab::jsonString(r.uuid)
                          << ",\"bench\":" << lab::jsonString(r.bench)
                          << ",\"campaign\":" << lab::jsonString(r.campaign)
                          << ",\"payload_serial\":" << lab::jsonString(r.payload_serial)
                          << ",\"test_index\":" << r.test_index
                          << ",\"profile\":" << lab::jsonString(r.profile)
                          << ",\"state\":" << lab::jsonString(r.state)
                          << ",\"started_utc\":" << lab::jsonString(r.started_utc)
                          << ",\"ended_utc\":" << lab::jsonString(r.ended_utc)
                          << ",\"samples\":" << r.samples << "}";
              }
              std::cout << "]\n";
              return 0;
            }
            std::cout << runs.size() << " run(s) in " << db.where() << "\n";
            for (const auto& r : runs) {
              std::cout << r.uuid << "  " << r.bench << "  " << r.campaign << " ["
                        << (r.payload_serial.empty() ? "-" : r.payload_serial) << "]  test "
                        << r.test_index + 1 << " " << r.profile << "  " << r.state << "  "
                        << r.samples << " samples  " << r.started_utc << "\n";
            }
            return 0;
          }};
}

}  // namespace tvac::apps
