#include "bench/campaign_run.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <thread>

#include "campaign/table5.h"
#include "common/check.h"
#include "common/event_kinds.h"
#include "common/input_error.h"
#include "common/number_text.h"

namespace tvac::bench {
namespace {

std::string clockText(double s) {
  const long t = static_cast<long>(std::max(0.0, s));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

// " | STALE reference 12 s" for the instruments without a fresh reading, "" when all are fresh.
std::string staleText(const Progress& p) {
  std::string out;
  for (const auto& st : p.instruments) {
    if (!st.stale) continue;
    out += (out.empty() ? " | STALE " : ", ") + st.role + " " + fixedText(st.age_s, 0) + " s";
  }
  return out;
}

campaign::Table5Column asColumn(const campaign::TestEntry& t, const TestOutcome& o) {
  return {t.profile.name, o.raw.whole, o.estimate.whole};
}

/// Runs a report hook; its failure is said, not fatal.
template <typename F>
void guarded(std::ostream& out, F hook) {
  try {
    hook();
  } catch (const std::exception& e) {
    out << "  report not written: " << e.what() << "\n";
  }
}

/// A run that used fewer samples than its test should have says how many and why.
void printShortfall(std::ostream& out, const TestOutcome& o) {
  const std::size_t got = o.samples, want = o.frames_expected;
  // A frame may still be in flight as the profile ends: one short is no shortfall.
  if (want > got + 1 || o.frames_missing > 0) {
    out << "    " << got << " of " << want << " payload frames expected";
    std::string why;
    if (o.frames_missing > o.frames_lost_lagging)
      why += std::to_string(o.frames_missing - o.frames_lost_lagging) + " missing on the link";
    if (o.frames_lost_lagging > 0) {
      why += (why.empty() ? "" : ", ") + std::to_string(o.frames_lost_lagging) +
             " lost while the bench lagged behind its clock";
    }
    const std::size_t unseen = want > got + o.frames_missing ? want - got - o.frames_missing : 0;
    if (unseen > 1) why += (why.empty() ? "" : ", ") + std::to_string(unseen) + " never arrived";
    out << (why.empty() ? "" : " (" + why + ")") << "\n";
  }
  if (o.samples_judged + 1 < got) {
    out << "    metrics on " << o.samples_judged << " of " << got << " samples ("
        << got - o.samples_judged << " without a fresh reference reading)\n";
  }
}

/// The record at `db` (its folder made), the campaign in it, and a note of runs left running.
std::string recordPath(const RunOptions& opt, const campaign::Campaign& c) {
  const std::string db = opt.db_path.empty() ? c.results_path : opt.db_path;
  if (auto parent = std::filesystem::path(db).parent_path(); !parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) throw InputError(db, 0, "", "cannot create its folder: " + ec.message());
  }
  return db;
}

/// Where --resume starts: the first test whose latest run has no verdict (interrupted, aborted,
/// error or never run); the test count when every one has.
int firstUnfinished(const campaign::Campaign& c, Recorder& rec) {
  std::map<int, std::string> latest;
  for (const auto& r : rec.runs()) latest[r.test_index] = r.state;
  for (int i = 0; i < static_cast<int>(c.tests.size()); ++i) {
    auto it = latest.find(i);
    if (it == latest.end() || (it->second != "passed" && it->second != "failed")) return i;
  }
  return static_cast<int>(c.tests.size());
}

/// The run's clock: lockstep with the simulators, their real time at a speed, or the wall's.
std::unique_ptr<Clock> startClock(const RunOptions& opt, const campaign::Campaign& c,
                                  Simulators& simulators, std::ostream& out) {
  if (!opt.simulate) return std::make_unique<RealClock>(1.0);
  TVAC_CHECK(opt.start_simulators != nullptr,
             "this program cannot simulate instruments (tvac-bench run can)");
  simulators = opt.start_simulators(c, opt.timing, opt.seed);
  if (simulators.advance) {
    out << "simulators on " << simulators.dir << " in lockstep"
        << (opt.timing.speed > 0.0 ? ", at most x" + shortText(opt.timing.speed) : std::string())
        << " (seed " << opt.seed << ")\n";
    return std::make_unique<LockstepClock>(simulators.advance, opt.timing.speed);
  }
  out << "simulators on " << simulators.dir << " in real time at x" << opt.timing.speed << " (seed "
      << opt.seed << ")\n";
  return std::make_unique<RealClock>(opt.timing.speed);
}

/// Progress as the output shows it: one line redrawn in place, or a line a minute.
class ProgressPrinter {
 public:
  ProgressPrinter(const RunOptions& opt, std::ostream& out) : opt_(opt), out_(out) {}
  void restart() { last_log_ = -1e9; }
  void operator()(const Progress& p) {
    if (opt_.on_progress) opt_.on_progress(p);
    if (opt_.progress_line) {
      out_ << "\r" << p.test_name << " | " << p.segment_name << " | " << clockText(p.elapsed_s)
           << " (left " << clockText(p.remaining_s) << ")"
           << " | T4 ref " << fixedText(p.reference_c, 1) << " est " << fixedText(p.estimate_c, 1)
           << " °C | RMSE " << fixedText(p.rmse_c, 2) << " | " << p.state << staleText(p)
           << "      " << std::flush;
    } else if (p.elapsed_s - last_log_ >= 60.0) {
      last_log_ = p.elapsed_s;
      out_ << p.test_name << " t=" << fixedText(p.elapsed_s, 0) << " s segment '" << p.segment_name
           << "' ref " << fixedText(p.reference_c, 1) << " est " << fixedText(p.estimate_c, 1)
           << " RMSE " << fixedText(p.rmse_c, 2) << " (" << p.state << ")" << staleText(p) << "\n";
    }
  }

 private:
  const RunOptions& opt_;
  std::ostream& out_;
  double last_log_ = -1e9;
};

/// A test's closing lines: its verdict, what it fell short of, its limits.
void printOutcome(std::ostream& out, const TestOutcome& o) {
  // An invalid run's reason names its verdict ("invalid (overload): ...").
  out << "  " << (o.state == RunState::kInvalid ? "" : runStateName(o.state) + std::string(": "))
      << o.reason << " (" << o.samples << " samples, run " << o.run_id << ")\n";
  printShortfall(out, o);
  for (const auto& l : o.limits) {
    out << "    " << (l.passed ? "pass " : "FAIL ") << l.limit.describe() << ": "
        << fixedText(l.value, 3) << "\n";
  }
}

/// The exit code after a test, and whether the campaign stops there.
int exitCodeAfter(RunState state, int code, bool& stop) {
  stop = true;
  switch (state) {
    case RunState::kAborted:
      return kExitAborted;
    case RunState::kError:
      return kExitInstrumentError;
    case RunState::kInvalid:
      return kExitOverload;
    case RunState::kFailed:
      stop = false;
      return std::max(code, kExitFailedAcceptance);
    default:
      stop = false;
      return code;
  }
}

/// The primary and its companions side by side, on the same frames.
void printSideBySide(std::ostream& out, const campaign::Campaign& c,
                     const std::vector<campaign::Table5Column>& results,
                     const std::vector<TestOutcome>& outcomes) {
  out << "\nestimators side by side, RMSE over the whole test / after " << fixedText(c.settle_s, 0)
      << " s, °C\n";
  char cell[64];
  std::snprintf(cell, sizeof cell, "%-12s", "");
  out << cell;
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    std::snprintf(cell, sizeof cell, " %16s", results[i].test_name.c_str());
    out << cell;
  }
  out << "\n";
  auto row = [&](const std::string& label, auto metrics_of) {
    std::snprintf(cell, sizeof cell, "%-12s", label.c_str());
    out << cell;
    for (const auto& o : outcomes) {
      const estimator::TestMetrics* m = metrics_of(o);
      const std::string text =
          m ? fixedText(m->whole.rmse_c, 2) + " / " + fixedText(m->settled.rmse_c, 2)
            : std::string("-");
      std::snprintf(cell, sizeof cell, " %16s", text.c_str());
      out << cell;
    }
    out << "\n";
  };
  row(c.estimator.name, [](const TestOutcome& o) { return &o.estimate; });
  for (const auto& k : c.companions) {
    row(k.label, [&](const TestOutcome& o) -> const estimator::TestMetrics* {
      const auto it = o.companions.find(k.label);
      return it == o.companions.end() ? nullptr : &it->second;
    });
  }
}

}  // namespace

int runCampaign(const RunOptions& opt, Control& control, std::ostream& out) {
  const campaign::Campaign c =
      campaign::loadCampaign(opt.campaign_path);  // everything checked before any I/O
  const std::string db = recordPath(opt, c);
  // An existing record first (its lock, its schema, what is left to resume); a new one only once
  // the lab and the instruments have accepted the run, so a refused run leaves no file behind.
  std::optional<Recorder> rec;
  auto openRecord = [&] {
    rec.emplace(db);
    if (rec->interruptedOnOpen() > 0) {
      out << "note: " << rec->interruptedOnOpen() << " run(s) left running in " << db
          << " were marked interrupted\n";
    }
    rec->setCampaign(c.name, c.operator_name, c.payload_serial, c.chamber_name, c.notes,
                     c.source_text);
  };
  if (opt.resume || std::filesystem::exists(db)) openRecord();
  const int tests = static_cast<int>(c.tests.size());
  const int first = opt.resume ? firstUnfinished(c, *rec) : 0;
  if (first == tests) {
    out << "nothing to resume: every test of " << c.name << " has a verdict in " << db << "\n";
    return kExitPassed;
  }
  if (opt.resume) {
    out << "resuming " << c.name << " at test " << first + 1 << " (" << c.tests[first].profile.name
        << ")\n";
  }

  // The lab's link before the instruments: a refused password stops here, touching nothing.
  std::unique_ptr<RunObserver> observer;
  if (opt.make_observer) observer = opt.make_observer(c, db, out);
  Simulators simulators;
  const auto clock = startClock(opt, c, simulators, out);
  Instruments in = makeInstruments(c, simulators.dir);
  if (!rec) openRecord();

  ProgressPrinter progress(opt, out);
  Sequencer seq(c, in, *rec, *clock, control, std::ref(progress));
  seq.observe(observer.get());
  // What an operator must not miss goes to the output as it happens: alarms, faults, stale and
  // fresh instruments, the safe state and its readback.
  seq.onEvent([&](const RunEvent& e) {
    if (opt.on_event) opt.on_event(e);
    if (eventStyle(e.kind) != EventStyle::kAlarm) return;
    out << (opt.progress_line ? "\n" : "") << "  t=" << fixedText(e.t_s, 1) << " s " << e.kind
        << ": " << e.message << "\n";
  });
  std::vector<campaign::Table5Column> results;
  std::vector<TestOutcome> outcomes;
  int code = kExitPassed;
  for (int i = first; i < tests; ++i) {
    progress.restart();
    out << "test " << i + 1 << "/" << tests << ": " << c.tests[i].profile.name << " ("
        << c.tests[i].profile_spec << ")\n";
    const auto o = seq.runTest(i);
    if (opt.progress_line) out << "\n";
    printOutcome(out, o);
    results.push_back(asColumn(c.tests[i], o));
    outcomes.push_back(o);
    rec->commit();
    if (opt.after_test) guarded(out, [&] { opt.after_test(db, o.run_id, out); });
    bool stop = false;
    code = exitCodeAfter(o.state, code, stop);
    if (stop) break;
  }
  if (observer) {
    // The worst state of the tests that ran: error, aborted, invalid, failed, passed.
    auto rank = [](RunState s) {
      switch (s) {
        case RunState::kPassed:
          return 0;
        case RunState::kFailed:
          return 1;
        case RunState::kInvalid:
          return 2;
        case RunState::kAborted:
          return 3;
        default:
          return 4;
      }
    };
    RunState worst = RunState::kPassed;
    int passed = 0;
    for (const auto& o : outcomes) {
      if (o.state == RunState::kPassed) ++passed;
      if (rank(o.state) > rank(worst)) worst = o.state;
    }
    observer->campaignEnded(runStateName(worst), static_cast<int>(outcomes.size()), passed);
  }
  const bool unsafe = !outcomes.empty() && outcomes.back().safe_state_needed &&
                      !outcomes.back().safe_state_confirmed;
  const std::string unsafe_line =
      "SAFE STATE NOT CONFIRMED: the chamber did not confirm its safe set points (" +
      fixedText(c.safe_temperature_c, 1) + " °C, " + fixedText(c.safe_pressure_kpa, 1) +
      " kPa) after every retry; check the chamber before anything else\n";
  if (unsafe) {
    code = kExitSafeStateUnconfirmed;
    out << "\n" << unsafe_line;
  }
  out << "\n";
  campaign::printCampaignTable(out, results);
  if (!c.companions.empty() && !outcomes.empty()) printSideBySide(out, c, results, outcomes);
  out << "\nrecord: " << db << "\n";
  if (opt.after_campaign) guarded(out, [&] { opt.after_campaign(db, out); });
  if (unsafe) out << unsafe_line;  // the last line too: nobody may miss it
  return code;
}

}  // namespace tvac::bench
