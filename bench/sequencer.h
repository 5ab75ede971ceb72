#pragma once
/// The run sequencer: for each test, pre-checks, then every tick read -> update -> write (after
/// ros2_control): take the readings each instrument's own I/O thread brought (bench/link.h), put
/// the streams on one time base, run the estimators, record, judge freshness and safety, and
/// write the chamber's set points from the profile. A stalled instrument costs only its own
/// readings. Abort and fatal faults put the chamber into the safe state, retried until it is
/// confirmed (bench/safe_state.h), and record why.
///
/// Thread contract: runTest() runs on one thread (the tick's); each instrument is used by its own
/// I/O thread during a run; Control may be set from any thread.

#include <atomic>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/clock.h"
#include "bench/instruments.h"
#include "campaign/campaign.h"
#include "drivers/instrument.h"
#include "estimator/metrics.h"
#include "record/writer.h"

namespace tvac::bench {

// The record's types, as the bench writes them.
using AlignedSample = record::Sample;
using record::Recorder;
using record::RunState;
using record::runStateName;

/// Operator commands, settable from another thread or a signal handler.
struct Control {
  std::atomic<bool> pause{false};  ///< true: hold the set points and the profile timer
  std::atomic<bool> abort{false};
  std::atomic<const char*> abort_reason{"operator abort"};
  /// Set (a second interrupt, a second abort) while the safe state is being retried: stop trying.
  std::atomic<bool> give_up{false};
};

/// The state of a run after each tick (NaN where nothing is known yet).
struct Progress {
  int test_index = 0;
  int test_count = 0;
  int segment = 0;
  std::string test_name, segment_name, state;
  double elapsed_s = 0.0, remaining_s = 0.0;
  double reference_c = 0.0, estimate_c = 0.0, raw_c = 0.0;
  double estimate_sd_c = 0.0;  ///< the estimate's standard deviation (NaN: its estimator has none)
  /// Each companion estimator's latest estimate, by label, in the campaign's order.
  std::vector<std::pair<std::string, double>> companions;
  /// A lagged companion's estimates that came due since the last progress, each at the time
  /// (as elapsed_s) of the frame it is for, oldest first.
  struct Late {
    std::string label;
    double t_s = 0.0, estimate_c = 0.0;
  };
  std::vector<Late> late;
  double node_c[4] = {0, 0, 0, 0};  ///< the latest payload frame: T0..T3
  double heater_w = 0.0, pressure_kpa = 0.0, air_c = 0.0, air_setpoint_c = 0.0;
  double pressure_setpoint_kpa = 0.0;  ///< the chamber's working pressure set point
  double rmse_c = 0.0, r2 = 0.0, mean_c = 0.0;
  std::size_t samples = 0;
  std::vector<campaign::LimitResult> limits;  ///< the acceptance limits on the metrics so far
  std::vector<InstrumentStatus> instruments;
  std::vector<std::string> stale;  ///< the instruments with no fresh reading within their bound
};

/// An event as it is recorded (kinds in docs/record.md).
struct RunEvent {
  int test_index = 0;
  double t_s = 0.0;
  std::string kind, message;
};

struct TestOutcome {
  RunState state = RunState::kError;
  std::string reason;
  std::int64_t run_id = 0;
  std::size_t samples = 0;
  estimator::TestMetrics raw, estimate;
  /// Each companion estimator's metrics, by label.
  std::map<std::string, estimator::TestMetrics> companions;
  std::vector<campaign::LimitResult> limits;
  /// From a payload frame's arrival (its bytes read) to its estimate recorded, ms.
  double latency_p50_ms = 0.0, latency_p99_ms = 0.0, latency_max_ms = 0.0;
  /// How much longer than scheduled the profile took (0.03: 3 %), and payload frames lost while
  /// the bench lagged behind its clock.
  double stretch = 0.0;
  std::size_t frames_lost_lagging = 0;
  /// Payload frames the test's time should have brought (from the profile's start to the run's
  /// end), and those missing from the payload's sequence (frames_lost_lagging among them).
  std::size_t frames_expected = 0, frames_missing = 0;
  /// Samples the metrics judged: those with a fresh reference.
  std::size_t samples_judged = 0;
  double max_lag_s = 0.0;  ///< how far the bench lagged behind its schedule at worst
  /// The payload clock's rate against the bench's, less one (+0.01: 1 % fast), as fitted over
  /// the test's frames (estimator::FrameClock); the estimator's steps were corrected by it.
  double payload_clock_drift = 0.0;
  /// Readings a link gave but the bench did not trust (an implausible jump: docs/protocols.md,
  /// "Confirmed reads"), dropped.
  std::size_t suspect_readings = 0;
  /// The run ended in the safe state, and the chamber confirmed it (false: a safe state was
  /// needed and never confirmed; the run's exit code says so, kExitSafeStateUnconfirmed).
  bool safe_state_needed = false, safe_state_confirmed = false;
  /// The counts above as the record keeps them (RunRecord::counts).
  std::map<std::string, double> counts() const;
};

/// A run whose profile took longer than this fraction beyond its schedule, or that lost a
/// payload frame while lagging, is invalid (overload), never passed (docs/campaign.md,
/// "Falling behind").
inline constexpr double kMaxStretch = 0.02;

/// What a live run tells beyond its record: the lab's telemetry and sync (docs/lab.md). Called
/// on the sequencer's thread, so nothing here may block or take long (hand the work to a thread
/// of your own).
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  struct RunStart {
    int test_index = 0, test_count = 0;
    std::string test_name, run_uuid, primary_label;
    std::int64_t run_id = 0;
    std::vector<std::string> segments;  ///< the profile's segment names, by index
  };
  virtual void runStarted(const RunStart&) {}
  /// Each recorded sample, with each companion's estimate (label, value) for it.
  virtual void sample(const AlignedSample&, const std::vector<std::pair<std::string, double>>&) {}
  virtual void progress(const Progress&) {}
  virtual void event(const RunEvent&) {}
  virtual void runEnded(const TestOutcome&) {}
  /// The campaign's end (after its last test ran, or the one that stopped it): its verdict
  /// (passed, failed, invalid, aborted, error: the worst of its tests', a campaign stopped early
  /// taking the stopping test's), how many tests ran and passed.
  virtual void campaignEnded(const std::string& /*verdict*/, int /*ran*/, int /*passed*/) {}
  /// Lines to record as events of kind "lab" (an outage that ended, a refusal), taken each tick.
  virtual std::vector<std::string> takeNotices() { return {}; }
};

class Sequencer {
 public:
  Sequencer(const campaign::Campaign& c, Instruments& instruments, Recorder& recorder, Clock& clock,
            Control& control, std::function<void(const Progress&)> progress);

  /// Runs test `index` of the campaign from the start and records it.
  TestOutcome runTest(int index);

  /// Also hands every recorded event to `listener` (on the sequencer's thread).
  void onEvent(std::function<void(const RunEvent&)> listener) { on_event_ = std::move(listener); }
  /// Tells `observer` (may be null; not owned) what happens, on the sequencer's thread.
  void observe(RunObserver* observer) { observer_ = observer; }

 private:
  friend class TestRun;
  const campaign::Campaign& c_;
  Instruments& in_;
  Recorder& rec_;
  Clock& clock_;
  Control& control_;
  std::function<void(const Progress&)> progress_;
  std::function<void(const RunEvent&)> on_event_;
  RunObserver* observer_ = nullptr;
};

/// The limits as the record keeps them.
std::vector<record::LimitRecord> limitRecords(const std::vector<campaign::LimitResult>& limits);

}  // namespace tvac::bench
