// tvac-bench run: a campaign on the instruments (or on the simulators it starts), recorded.

#include <unistd.h>

#include <csignal>
#include <iostream>

#include "apps/lab_link.h"
#include "apps/start_simulators.h"
#include "apps/tvac-bench/shared.h"
#include "bench/campaign_run.h"
#include "reports/report_writer.h"

namespace tvac::apps {
namespace {

bench::Control g_control;
// The first interrupt aborts to the safe state; one more while the safe state is being
// retried stops the retries.
extern "C" void onInterrupt(int) {
  if (g_control.abort.load()) {
    g_control.give_up = true;
    return;
  }
  g_control.abort_reason = "operator abort (interrupt)";
  g_control.abort = true;
}
extern "C" void onPauseToggle(int) { g_control.pause = !g_control.pause.load(); }

}  // namespace

Command runCommand() {
  return {
      {"run"},
      "run a campaign (optionally on simulators it starts) and record it",
      "Runs a campaign: each test's pre-checks, then the profile on the chamber with the\n"
      "live estimator, recorded to the campaign's SQLite database, and the verdict against\n"
      "its acceptance limits. Ctrl-C aborts to the safe state. Exit codes: 0 passed, 4 failed\n"
      "acceptance, 5 aborted, 6 instrument error, 7 invalid (overload: a real-time run that\n"
      "could not keep up), 8 the safe state was never confirmed, 3 bad campaign file, 2 usage.\n"
      "A second Ctrl-C while the safe state is retried stops the retries. SIGUSR1 pauses (set\n"
      "points and the profile timer hold) and resumes.\n"
      "With --simulate the simulators run in lockstep with the bench: simulated time moves\n"
      "only when the bench has read every instrument for the present tick, so a campaign runs\n"
      "as fast as the machine allows and the same --seed gives the same record, however busy\n"
      "the machine is. --realtime (or --speed N) runs them on the real clock instead, at N\n"
      "simulated seconds per real second (default 100), to show the live pace.",
      [](Options& o) {
        o.positional("CAMPAIGN", "the campaign file (TOML, docs/campaign.md)");
        o.flag("simulate", "start the instrument simulators and point the campaign at them");
        o.flag("lockstep",
               "with --simulate: simulated time moves with the bench's ticks (the default)");
        o.flag("realtime", "with --simulate: the simulators on the real clock, at --speed");
        o.option("speed", "N",
                 "with --simulate: real time at N simulated seconds per real second (implies "
                 "--realtime; default 100)");
        o.option("pace", "N",
                 "with lockstep: at most N simulated seconds per real second, to watch a run "
                 "(the record is the same; default: as fast as the machine allows)");
        o.option("seed", "N", "with --simulate: the simulators' seed (default 1)");
        o.flag("resume", "continue from the first test without a verdict (after a crash)");
        o.option("db", "FILE", "record to FILE instead of the campaign's results path");
        o.option("report-dir", "DIR",
                 "write the reports to DIR (default: NAME-reports beside NAME.db)");
        o.option("report-format", "LIST",
                 "report formats, from pdf,html,json (default: all three)");
        o.flag("no-report", "write no reports (tvac-bench report writes them later)");
        o.option("lab-broker", "URL",
                 "publish live telemetry to this MQTT broker (mqtt://host[:port]; replaces [lab] "
                 "broker; docs/lab.md)");
        o.option("lab-database", "URL",
                 "sync the record into this lab database (postgresql://user@host/db; replaces "
                 "[lab] database)");
        o.option("lab-bench", "ID",
                 "this bench's id in the lab (default: [lab] bench, the host name)");
      },
      [](const Options& args) {
        bench::RunOptions o;
        if (!args.flag("no-report")) {
          reports::Formats formats;
          try {
            formats = reports::parseFormats(args.value("report-format", "pdf,html,json"));
          } catch (const std::invalid_argument& e) {
            args.fail(std::string("--report-format: ") + e.what());
          }
          auto hooks = reports::reportAsTestsEnd(formats, args.value("report-dir", ""));
          o.after_test = std::move(hooks.after_test);
          o.after_campaign = std::move(hooks.after_campaign);
        }
        o.campaign_path = args.positional(0);
        o.simulate = args.flag("simulate");
        o.start_simulators = startSimulators;
        const bool realtime = args.flag("realtime") || args.given("speed");
        if (realtime && args.flag("lockstep"))
          args.fail(
              "--lockstep runs as fast as the machine allows: it takes no --speed or "
              "--realtime");
        if (realtime && args.given("pace"))
          args.fail("--pace is for lockstep; in real time --speed sets the pace");
        if (!o.simulate &&
            (realtime || args.flag("lockstep") || args.given("seed") || args.given("pace")))
          args.fail("--lockstep, --realtime, --speed, --pace and --seed are for --simulate");
        o.timing.lockstep = !realtime;
        o.timing.speed =
            realtime ? args.number("speed", 100.0, bench::kSpeedRange)
                     : (args.given("pace") ? args.number("pace", 0.0, bench::kSpeedRange) : 0.0);
        const long seed = args.integer("seed", 1);
        if (seed < 0) args.fail("--seed must not be negative");
        o.seed = static_cast<std::uint64_t>(seed);
        o.resume = args.flag("resume");
        o.db_path = args.value("db", "");
        o.progress_line = isatty(STDOUT_FILENO) != 0;
        const LabOverrides lab{args.value("lab-broker", ""), args.value("lab-database", ""),
                               args.value("lab-bench", "")};
        o.make_observer = [lab](const campaign::Campaign& c, const std::string& db,
                                std::ostream& out) -> std::unique_ptr<bench::RunObserver> {
          const auto settings = labSettings(c, lab);
          if (!settings) return nullptr;
          return makeLabLink(*settings, c, db, out);
        };
        std::signal(SIGINT, onInterrupt);
        std::signal(SIGTERM, onInterrupt);
        std::signal(SIGHUP, onInterrupt);     // a closed terminal: abort to the safe state
        std::signal(SIGUSR1, onPauseToggle);  // kill -USR1 <pid> pauses, again resumes
        return bench::runCampaign(o, g_control, std::cout);
      }};
}

}  // namespace tvac::apps
