#pragma once
/// `tvac-bench run`: a campaign from its file to its verdict, optionally on simulators the bench
/// starts itself. Exit codes (docs/cli.md): 0 every test passed, 4 a test failed its acceptance
/// limits, 5 aborted (operator or safety), 6 instrument error, 7 invalid (overload: a real-time
/// run that could not keep up with its clock), 8 the safe state was needed and never confirmed;
/// a bad campaign file throws InputError (exit 3) before any instrument is touched.

#include <atomic>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "bench/sequencer.h"
#include "bench/simulators.h"
#include "common/number_rule.h"

namespace tvac::bench {

inline constexpr int kExitPassed = 0;
inline constexpr int kExitFailedAcceptance = 4;
inline constexpr int kExitAborted = 5;
inline constexpr int kExitInstrumentError = 6;
inline constexpr int kExitOverload = 7;
/// The run needed the chamber's safe state and the chamber never confirmed it: look at the
/// chamber before anything else.
inline constexpr int kExitSafeStateUnconfirmed = 8;

/// What --speed may ask: simulated seconds per real second. Whether the machine keeps up is
/// measured during the run (a real-time run that falls behind its profile is invalid).
inline constexpr Range kSpeedRange{0.01, 5000.0, "x"};

struct RunOptions {
  std::string campaign_path;
  bool simulate = false;
  /// How this program starts simulators (it must give one to simulate; bench/simulators.h).
  StartSimulators start_simulators;
  /// With simulate: lockstep (the default: as fast as the machine allows, reproducible) or real
  /// time at a speed (DESIGN.md, "Time").
  SimulatorTiming timing;
  std::uint64_t seed = 1;      ///< with simulate
  bool resume = false;         ///< continue from the first test without a verdict
  std::string db_path;         ///< overrides the campaign's results path
  bool progress_line = false;  ///< a live \r progress line (a terminal) or plain log lines
  /// Called after each test's run is closed and committed (the CLI writes its report here), and
  /// once at the end with the campaign's record. A throw is reported, and the run goes on: the
  /// record is the result, a report can be written again from it.
  std::function<void(const std::string& db, std::int64_t run_id, std::ostream& out)> after_test;
  std::function<void(const std::string& db, std::ostream& out)> after_campaign;
  /// Every tick's progress and every recorded event, on the run's thread (the GUI marshals them).
  std::function<void(const Progress&)> on_progress;
  std::function<void(const RunEvent&)> on_event;
  /// Made once the record is open (its path given), told everything on the run's thread: the
  /// lab's link (docs/lab.md). May return null. A throw stops the run before any instrument is
  /// touched (a refused password, say).
  std::function<std::unique_ptr<RunObserver>(const campaign::Campaign&, const std::string& db,
                                             std::ostream& out)>
      make_observer;
};

/// Runs the campaign; `control` may be set from a signal handler. Output goes to `out`.
int runCampaign(const RunOptions& options, Control& control, std::ostream& out);

}  // namespace tvac::bench
