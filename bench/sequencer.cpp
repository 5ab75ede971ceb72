#include "bench/sequencer.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "bench/command_watch.h"
#include "bench/disturbances.h"
#include "bench/freshness.h"
#include "bench/link.h"
#include "bench/live_estimators.h"
#include "bench/plausibility.h"
#include "bench/safe_state.h"
#include "bench/safety.h"
#include "common/number_text.h"
#include "estimator/io/model_file.h"
#include "profiles/chamber_profile.h"
#include "version.h"

namespace tvac::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Clock = tvac::bench::Clock;
using SteadyTime = std::chrono::steady_clock::time_point;

/// Frame-to-record latency, 10 µs bins up to 100 ms (fixed memory however long the run).
class LatencyHistogram {
 public:
  void note(double ms) {
    bins_[std::min<std::size_t>(kBins - 1, static_cast<std::size_t>(ms * 100.0))]++;
    ++count_;
    max_ms_ = std::max(max_ms_, ms);
  }
  double quantile(double q) const {
    if (count_ == 0) return 0.0;
    const auto want = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += bins_[i];
      if (seen >= want) return static_cast<double>(i + 1) / 100.0;
    }
    return max_ms_;
  }
  double max() const { return max_ms_; }

 private:
  static constexpr std::size_t kBins = 10001;
  std::vector<std::uint64_t> bins_ = std::vector<std::uint64_t>(kBins, 0);
  std::uint64_t count_ = 0;
  double max_ms_ = 0.0;
};

/// A frame with the real time its bytes were read (for the latency to its recorded estimate).
struct Frames {
  drivers::Result<std::vector<drivers::payload::Frame>> frames;
  SteadyTime arrived;
};

}  // namespace

std::map<std::string, double> TestOutcome::counts() const {
  return {{"frames_expected", static_cast<double>(frames_expected)},
          {"frames", static_cast<double>(samples)},
          {"frames_missing", static_cast<double>(frames_missing)},
          {"frames_lost_lagging", static_cast<double>(frames_lost_lagging)},
          {"samples_judged", static_cast<double>(samples_judged)},
          {"suspect_readings", static_cast<double>(suspect_readings)},
          {"max_lag_s", max_lag_s},
          {"payload_clock_drift", payload_clock_drift},
          {"stretch", stretch},
          {"safe_state_confirmed", safe_state_needed ? (safe_state_confirmed ? 1.0 : 0.0) : kNaN}};
}

std::vector<record::LimitRecord> limitRecords(const std::vector<campaign::LimitResult>& limits) {
  std::vector<record::LimitRecord> out;
  for (const auto& l : limits) {
    out.push_back({l.limit.describe(), l.limit.metric, l.limit.scope, l.limit.segment, l.limit.min,
                   l.limit.max, l.value, l.passed});
  }
  return out;
}

Sequencer::Sequencer(const campaign::Campaign& c, Instruments& instruments, Recorder& recorder,
                     Clock& clock, Control& control, std::function<void(const Progress&)> progress)
    : c_(c),
      in_(instruments),
      rec_(recorder),
      clock_(clock),
      control_(control),
      progress_(std::move(progress)) {}

/// One test's run: the state the tick keeps between ticks, and the tick's parts.
class TestRun {
 public:
  TestRun(Sequencer& s, int index);
  TestOutcome run();

 private:
  // ---- time and events ----
  double now() const { return s_.clock_.now_s() - t0_; }
  double real() const { return s_.clock_.realNow_s(); }
  Stamp stampNow() const { return {now(), real(), drivers::LifecycleState::kUnconfigured}; }
  void event(const std::string& kind, const std::string& message);
  Link& link(Role r) { return *links_[r]; }

  // ---- the parts of a test ----
  std::string preCheck();
  void notePayloadClock();
  bool waitForFirstFrame(double wait_s);
  void tick(long tick, double start, const profiles::SetPoint& sp);
  TestOutcome finish(RunState state, const std::string& reason);
  TestOutcome abortSafely(RunState state, const std::string& why);
  TestOutcome judge(long ticks);

  // ---- read: ask each instrument, gather what came back ----
  void requestReadings();
  void gather();
  void onChamber(drivers::Result<drivers::ChamberReading> r, Stamp at);
  void onGauge(drivers::Result<drivers::GaugeReading> r, Stamp at);
  void onReference(drivers::Result<drivers::ThermometerReading> r, Stamp at);
  void onFrames(Frames f, Stamp at);
  void takeFrame(const drivers::payload::Frame& f, double t_s, double real_s);
  void writeSample(const drivers::payload::Frame& f, double estimate, double t_s, double real_s,
                   bool reference_fresh);
  void serveFramesUntil(double tick_end);
  void noteReasserted();
  template <typename T>
  bool ok(Role role, const drivers::Result<T>& r, drivers::LifecycleState state);
  /// A reading no chamber could make since the last trusted one: dropped, counted, the link
  /// asked to confirm its next. True if `v` is plausible.
  bool plausible(Role role, Plausibility& p, double v, double t_s, const char* quantity);

  // ---- update ----
  void noteFreshness();
  std::string rideOut();
  std::string checkSafety(bool& pause_now);
  bool lost(Role r) const { return down_[r] || fresh_.stale(r); }

  // ---- write ----
  void writeSetPoints(const profiles::SetPoint& sp);
  void writeLate();
  void quiesce();

  Progress progress(const profiles::SetPoint& sp, const profiles::ProfileRunner& runner,
                    bool paused, double t);
  std::map<std::string, std::string> readingTexts() const;

  Sequencer& s_;
  const campaign::Campaign& c_;
  const campaign::TestEntry& test_;
  int index_;
  double t0_ = 0.0;
  double profile_start_ = -1.0;  // bench time the profile started (after the pre-checks)
  std::int64_t run_ = 0;
  TestOutcome outcome_;
  Mailbox mailbox_;
  PerRole<std::unique_ptr<Link>> links_;
  LiveEstimators estimators_;
  SafetyMonitor safety_;
  std::optional<Disturbances> disturbances_;
  CommandWatch watch_;
  // The fastest the chamber can move its air and pressure, with a margin: no reading may imply
  // more since the last one trusted.
  Plausibility air_plausible_, pressure_plausible_, reference_plausible_;
  Freshness fresh_;
  LatencyHistogram latency_;

  AlignedSample latest_;  // the latest reading of every stream, and when it was taken
  AlignedSample last_sample_;
  bool have_reference_ = false;
  int segment_ = 0;
  PerRole<bool> down_;     // its link broke (hang-up, I/O): closed until a reconnect
  PerRole<bool> reading_;  // a read is posted and not yet delivered
  PerRole<bool> reconnecting_;
  PerRole<int> reconnect_tries_;
  PerRole<double> next_reconnect_s_;
  PerRole<std::uint64_t> reasserted_;
  PerRole<std::string> last_error_;
  bool write_queued_ = false;  // a set-point write is posted and has not started
  std::mutex desired_mutex_;
  double desired_air_c_ = kNaN, desired_pressure_kpa_ = kNaN;
  std::string uncommanded_abort_;     // [run] uncommanded = "abort": why
  std::vector<Progress::Late> late_;  // a lagged companion's estimates since the last progress
  // Keeping up (docs/campaign.md, "Falling behind").
  double lag_s_ = 0.0, max_lag_s_ = 0.0;
  bool lag_reported_ = false;
};

TestRun::TestRun(Sequencer& s, int index)
    : s_(s),
      c_(s.c_),
      test_(s.c_.tests.at(static_cast<std::size_t>(index))),
      index_(index),
      estimators_(s.c_, !test_.profile.segments.empty() &&
                            test_.profile.segments.front().kind == profiles::SegmentKind::kSoak),
      safety_(s.c_.safety),
      air_plausible_(1.5 * s.c_.chamber.max_temperature_rate_c_per_min / 60.0, 1.0),
      pressure_plausible_(1.5 * s.c_.chamber.max_pressure_rate_kpa_per_min / 60.0, 0.5, 0.02),
      reference_plausible_(1.5 * s.c_.chamber.max_temperature_rate_c_per_min / 60.0, 1.0) {
  // Nothing is known before the first readings: show and record "no value", not 0.
  latest_.reference_c = latest_.reference_t_s = kNaN;
  latest_.pressure_kpa = latest_.pressure_t_s = kNaN;
  latest_.air_c = latest_.air_t_s = latest_.air_setpoint_c = latest_.pressure_setpoint_kpa = kNaN;
  last_sample_.estimate_c = last_sample_.heater_w = kNaN;
  for (double& v : last_sample_.node_c) v = kNaN;
  for (const Role role : kRoles) {
    links_[role] =
        std::make_unique<Link>(role, *s.in_.at(role), mailbox_, [this] { return stampNow(); });
  }
  disturbances_.emplace(
      c_, test_.profile, link(Role::kPayload), *s.in_.payload,
      [this](const std::string& kind, const std::string& message) { event(kind, message); });
}

void TestRun::event(const std::string& kind, const std::string& message) {
  const double t = now();
  s_.rec_.event(run_, t, kind, message);
  if (s_.on_event_) s_.on_event_(RunEvent{index_, t, kind, message});
  if (s_.observer_) s_.observer_->event(RunEvent{index_, t, kind, message});
}

// ---- read ----

// Bookkeeping of every instrument answer: a good answer after a broken link says it is back; a
// failure is recorded once while the device is lost (its loss was recorded, and its return will
// be).
template <typename T>
bool TestRun::ok(Role role, const drivers::Result<T>& r, drivers::LifecycleState state) {
  const auto name = roleText(role);
  if (r) {
    if (down_[role]) {
      down_[role] = false;
      event("link", name + " is back");
    }
    return true;
  }
  last_error_[role] = r.error().message;
  if (!down_[role] && state == drivers::LifecycleState::kError) {
    down_[role] = true;
    event("fault", name + ": " + r.error().message);
  } else if (!lost(role) && r.error().code != drivers::ErrorCode::kTimeout) {
    event("fault", name + ": " + r.error().message);
  }
  return false;
}

/// Asks every instrument whose link is up, and which is not still answering the last request,
/// for a reading (and the payload, in lockstep, for the frames of the tick that passed; in real
/// time its link streams them as they come).
void TestRun::requestReadings() {
  auto ask = [&](Role role, auto read, auto then) {
    if (reading_[role] || !link(role).up()) return;
    reading_[role] = true;
    link(role).post(read, [this, role, then](auto r, Stamp at) {
      reading_[role] = false;
      (this->*then)(std::move(r), at);
    });
  };
  auto* chamber = s_.in_.chamber.get();
  auto* gauge = s_.in_.gauge.get();
  auto* reference = s_.in_.reference.get();
  const int channel = c_.instruments.at("reference").channel;
  ask(
      Role::kChamber, [chamber] { return chamber->read(); }, &TestRun::onChamber);
  ask(
      Role::kGauge, [gauge] { return gauge->read(); }, &TestRun::onGauge);
  ask(
      Role::kReference, [reference, channel] { return reference->read(channel); },
      &TestRun::onReference);
  if (s_.clock_.lockstep()) {
    auto* payload = s_.in_.payload.get();
    ask(
        Role::kPayload,
        [payload] {
          return Frames{payload->read(drivers::Millis(0)), std::chrono::steady_clock::now()};
        },
        &TestRun::onFrames);
  }
}

/// Lockstep: waits for every answer to this tick (time stands still meanwhile). Real time: for
/// at most half a tick, then goes on with what has come; a late answer is taken next tick.
void TestRun::gather() {
  if (s_.clock_.lockstep()) {
    for (const Role role : kRoles) link(role).drain();
  } else {
    const double window_s =
        std::min(0.25, s_.clock_.realSecondsUntil(s_.clock_.now_s() + 0.5 * c_.tick_s));
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(std::max(0.0, window_s)));
    for (const Role role : kRoles) {
      if (role != Role::kPayload) (void)link(role).drain(deadline);
    }
  }
  mailbox_.deliverAll();
  noteReasserted();
}

bool TestRun::plausible(Role role, Plausibility& p, double v, double t_s, const char* quantity) {
  if (p.accept(v, t_s)) return true;
  ++outcome_.suspect_readings;
  event("suspect", roleText(role) + ": " + quantity + " " + fixedText(v, 3) +
                       " dropped: a change no chamber makes in the time since the last trusted "
                       "reading (a late or stray reply?); the next reading is confirmed");
  auto* device = s_.in_.at(role);
  link(role).post(
      [device] {
        device->markSuspect();
        return true;
      },
      [](bool, Stamp) {});
  return false;
}

void TestRun::onChamber(drivers::Result<drivers::ChamberReading> r, Stamp at) {
  if (!ok(Role::kChamber, r, at.state)) return;
  if (!plausible(Role::kChamber, air_plausible_, r->air_c, at.t_s, "air")) return;
  const bool pressure = s_.in_.chamber->controlsPressure();
  s_.rec_.reading(run_, at.t_s, "chamber", "air_c", r->air_c);
  s_.rec_.reading(run_, at.t_s, "chamber", "air_setpoint_c", r->air_setpoint_c);
  if (pressure) s_.rec_.reading(run_, at.t_s, "chamber", "pressure_kpa", r->pressure_kpa);
  latest_.air_c = r->air_c;
  latest_.air_t_s = at.t_s;
  latest_.air_setpoint_c = r->air_setpoint_c;
  if (pressure) latest_.pressure_setpoint_kpa = r->pressure_setpoint_kpa;
  if (std::isfinite(r->air_c)) fresh_.fresh(Role::kChamber, at.t_s, at.real_s);
  if (const auto change = watch_.check(*r)) {
    event("uncommanded", *change);
    if (watch_.diverted() && c_.uncommanded_abort) uncommanded_abort_ = *change;
  }
}

void TestRun::onGauge(drivers::Result<drivers::GaugeReading> r, Stamp at) {
  if (!ok(Role::kGauge, r, at.state)) return;
  if (!std::isfinite(r->pressure_kpa)) {
    last_error_[Role::kGauge] = "the gauge reports " + r->status_text;
    return;
  }
  if (!plausible(Role::kGauge, pressure_plausible_, r->pressure_kpa, at.t_s, "pressure")) return;
  s_.rec_.reading(run_, at.t_s, "gauge", "pressure_kpa", r->pressure_kpa);
  latest_.pressure_kpa = r->pressure_kpa;
  latest_.pressure_t_s = at.t_s;
  fresh_.fresh(Role::kGauge, at.t_s, at.real_s);
}

void TestRun::onReference(drivers::Result<drivers::ThermometerReading> r, Stamp at) {
  if (!ok(Role::kReference, r, at.state) || !r->fresh) return;
  if (!plausible(Role::kReference, reference_plausible_, r->temperature_c, at.t_s, "temperature"))
    return;
  s_.rec_.reading(run_, at.t_s, "reference", "temperature_c", r->temperature_c);
  latest_.reference_c = r->temperature_c;
  latest_.reference_t_s = at.t_s;
  have_reference_ = true;
  fresh_.fresh(Role::kReference, at.t_s, at.real_s);
}

void TestRun::onFrames(Frames f, Stamp at) {
  if (!ok(Role::kPayload, f.frames, at.state)) return;
  // A frame, like a tick, is read, then updates the estimate, then is written.
  for (const auto& frame : *f.frames) takeFrame(frame, now(), real());
  if (!f.frames->empty()) {
    s_.rec_.commitIfDue();
    latency_.note(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - f.arrived)
            .count());
  }
}

void TestRun::takeFrame(const drivers::payload::Frame& f, double t_s, double real_s) {
  const long missed = estimators_.placeFrame(f, t_s);
  if (missed < 0) {
    event("fault", "payload time went back (restart?): estimator restarted");
  } else if (missed > 0) {
    outcome_.frames_missing += static_cast<std::size_t>(missed);
    event("fault", "payload: " + std::to_string(missed) + " frame(s) missing");
    // Frames the bench was too late to read are its own fault, not the payload's.
    if (lag_s_ > std::max(c_.tick_s, c_.payload_period_s))
      outcome_.frames_lost_lagging += static_cast<std::size_t>(missed);
  }
  // The reference as the sample records it and the metrics take it (fresh, else none); the
  // soak's offsets are measured from it.
  const bool reference_fresh = have_reference_ && !fresh_.olderThanBound(Role::kReference, t_s);
  const double estimate = estimators_.step(f, latest_.pressure_kpa, t_s, segment_,
                                           reference_fresh ? latest_.reference_c : kNaN);
  for (const auto& flag : estimators_.flags()) event("estimator", flag);
  writeSample(f, estimate, t_s, real_s, reference_fresh);
}

/// Write: the frame aligned with the latest readings, into the record and the metrics.
void TestRun::writeSample(const drivers::payload::Frame& f, double estimate, double t_s,
                          double real_s, bool reference_fresh) {
  AlignedSample x = latest_;
  x.t_s = t_s;
  fresh_.fresh(Role::kPayload, t_s, real_s);
  x.segment = segment_;
  x.payload_seq = f.sequence;
  x.payload_t_ms = f.payload_time_ms;
  for (int i = 0; i < 4; ++i) x.node_c[i] = f.node_c[i];
  x.heater_w = f.heater_w;
  x.status = f.status;
  x.estimate_c = estimate;
  x.estimate_sd_c = estimators_.primarySd();
  // The reference enters the sample, and with it the metrics, only while it is fresh.
  if (!reference_fresh) x.reference_c = x.reference_t_s = kNaN;
  s_.rec_.sample(run_, x);
  const auto companions = estimators_.companionEstimates();
  for (const auto& [label, value] : companions) s_.rec_.estimate(run_, t_s, label, value);
  writeLate();
  if (s_.observer_) s_.observer_->sample(x, companions);
  ++outcome_.samples;
  if (reference_fresh) estimators_.score(t_s, x.segment, x.reference_c, f.node_c[3]);
  last_sample_ = x;
}

/// A lagged companion's estimates that came due, each at the time of the frame it is for.
void TestRun::writeLate() {
  for (const auto& l : estimators_.lateEstimates()) {
    s_.rec_.estimate(run_, l.t_s, l.label, l.estimate_c);
    late_.push_back({l.label, l.t_s, l.estimate_c});  // for the next progress
  }
}

/// Real time, between ticks: each frame as it arrives (the latency from its bytes to its
/// estimate recorded stays small).
void TestRun::serveFramesUntil(double tick_end) {
  for (;;) {
    const double left = s_.clock_.realSecondsUntil(tick_end);
    if (left <= 0.0) return;
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(std::min(left, 0.05)));
    if (mailbox_.waitFor(Role::kPayload, until)) mailbox_.deliver(Role::kPayload);
  }
}

/// A driver that found its device had lost a setting it made (a restart on a live line) has set
/// it again: say so once each time.
void TestRun::noteReasserted() {
  for (const Role role : kRoles) {
    const auto n = link(role).snapshot().counters.reasserted;
    if (n == reasserted_[role]) continue;
    reasserted_[role] = n;
    event("link", roleText(role) +
                      ": the device had lost its settings (restarted on a live line?); the driver "
                      "set them again");
  }
}

// ---- update ----

/// Streams that went stale or came back, as events.
void TestRun::noteFreshness() {
  for (const auto& change : fresh_.update(now(), real())) {
    const Role role = change.stream;
    if (change.stale) {
      event("stale", roleText(role) + ": no fresh reading for " + fixedText(change.age_s, 1) +
                         " s (bound " + shortText(fresh_.bound(role)) + " s)" +
                         (last_error_[role].empty() ? "" : ": " + last_error_[role]));
    } else {
      event("fresh", roleText(role) + ": fresh again after " + fixedText(change.age_s, 1) + " s");
      reconnect_tries_[role] = 0;
    }
  }
}

/// A lost instrument is reconnected (at once, then at growing intervals up to 4 s); away longer
/// than ride_out_s since its last fresh reading, it ends the run. Returns the reason, or "".
std::string TestRun::rideOut() {
  const double t = now();
  for (const Role role : kRoles) {
    if (!lost(role)) continue;
    if (t - fresh_.last(role) > c_.ride_out_s) {
      return roleText(role) + (down_[role] ? " lost" : " without a fresh reading") +
             " for more than " + shortText(c_.ride_out_s) + " s";
    }
    int& tries = reconnect_tries_[role];
    if (reconnecting_[role] || (tries > 0 && t < next_reconnect_s_[role])) continue;
    ++tries;
    next_reconnect_s_[role] = t + std::min(4.0, c_.tick_s * std::pow(2.0, std::min(tries - 1, 16)));
    reconnecting_[role] = true;
    auto* device = s_.in_.at(role);
    link(role).post([device] { return device->reconnect(); },
                    [this, role](drivers::Result<drivers::Identity> id, Stamp) {
                      reconnecting_[role] = false;
                      if (!id) last_error_[role] = id.error().message;
                    });
  }
  return "";
}

/// Returns a reason to abort, or "".
std::string TestRun::checkSafety(bool& pause_now) {
  SafetyInputs in{latest_.air_c, latest_.air_t_s, latest_.pressure_kpa, latest_.reference_c};
  in.have_payload = estimators_.haveFrame();
  for (int i = 0; i < 4; ++i) in.payload_c[i] = estimators_.lastNodes()[i];
  auto verdict = safety_.check(in, fresh_, now());
  for (const auto& alarm : verdict.alarms) event("alarm", alarm);
  pause_now = verdict.pause;
  return verdict.abort;
}

// ---- write ----

/// The profile's set points to the chamber (not to a lost one: they would fail, or land on a
/// controller whose readings nobody can check). One write in flight at a time; a tick that
/// comes while it waits only changes what it will write.
void TestRun::writeSetPoints(const profiles::SetPoint& sp) {
  if (lost(Role::kChamber)) return;
  auto* chamber = s_.in_.chamber.get();
  const bool pressure = chamber->controlsPressure();
  {
    std::lock_guard lock(desired_mutex_);
    desired_air_c_ = sp.temperature_c;
    desired_pressure_kpa_ = pressure ? sp.pressure_kpa : kNaN;
    if (write_queued_) return;  // the write waiting to start will take these
    write_queued_ = true;
  }
  struct Written {
    drivers::Result<void> result;
    double air_c, pressure_kpa;
  };
  link(Role::kChamber)
      .post(
          [this, chamber, pressure] {
            double air = kNaN, kpa = kNaN;
            {
              std::lock_guard lock(desired_mutex_);
              write_queued_ = false;
              air = desired_air_c_;
              kpa = desired_pressure_kpa_;
            }
            auto r = chamber->setTemperature(air);
            if (r && pressure && chamber->state() != drivers::LifecycleState::kError)
              r = chamber->setPressure(kpa);
            return Written{r, air, kpa};
          },
          [this](Written w, Stamp at) {
            if (ok(Role::kChamber, w.result, at.state)) watch_.commanded(w.air_c, w.pressure_kpa);
          });
}

/// Lockstep: what was posted this tick reaches the instruments before time moves on.
void TestRun::quiesce() {
  if (!s_.clock_.lockstep()) return;
  for (const Role role : kRoles) link(role).drain();
}

// ---- the parts of a test ----

std::string TestRun::preCheck() {
  for (const Role role : kRoles) {
    auto* d = s_.in_.at(role);
    auto& l = link(role);
    const auto state = l.snapshot().state;
    if (state != drivers::LifecycleState::kInactive && state != drivers::LifecycleState::kActive) {
      auto id = l.call([d] { return d->configure(); });
      if (!id) return roleText(role) + " does not answer: " + id.error().message;
      event("identified", roleText(role) + ": " + id->text() + " on " + d->connection());
    }
    down_[role] = false;
  }
  auto* chamber = s_.in_.chamber.get();
  auto& cl = link(Role::kChamber);
  if (cl.snapshot().state != drivers::LifecycleState::kActive) {
    if (auto a = cl.call([chamber] { return chamber->activate(); }); !a)
      return "chamber will not activate: " + a.error().message;
  }
  auto air = cl.call([chamber] { return chamber->read(); });
  if (!air) return "chamber: " + air.error().message;
  if (!(air->air_c > -100.0 && air->air_c < 200.0))
    return "chamber air reads " + std::to_string(air->air_c) + " °C: not plausible";
  auto* gauge = s_.in_.gauge.get();
  auto p = link(Role::kGauge).call([gauge] { return gauge->read(); });
  if (!p) return "gauge: " + p.error().message;
  if (!(p->pressure_kpa >= 0.0 && p->pressure_kpa < 150.0)) {
    return "gauge reads " + std::to_string(p->pressure_kpa) + " kPa (" + p->status_text +
           "): not plausible";
  }
  const double wait_s = std::max(10.0 * c_.tick_s, 5.0 * c_.payload_period_s);
  if (!waitForFirstFrame(wait_s)) {
    return "payload: " +
           (last_error_[Role::kPayload].empty()
                ? "no telemetry frame within " + std::to_string(wait_s) +
                      " s (is it powered and on " + s_.in_.payload->connection() + "?)"
                : last_error_[Role::kPayload]);
  }
  auto* reference = s_.in_.reference.get();
  const int ch = c_.instruments.at("reference").channel;
  auto ref = link(Role::kReference).call([reference, ch] { return reference->read(ch); });
  if (!ref) return "reference: " + ref.error().message;
  if (!(ref->temperature_c > -100.0 && ref->temperature_c < 200.0))
    return "reference reading not plausible";
  // Every stream starts fresh from here: each was just read.
  for (const Role role : kRoles) {
    fresh_.watch(role, c_.staleAfter(roleText(role)), now(), real());
    reasserted_[role] = link(role).snapshot().counters.reasserted;
  }
  return "";
}

/// The payload streams: waits for its first good frame for `wait_s` on the bench's clock, and
/// never less than two real seconds (an accelerated clock must not make a loaded machine look
/// like a dead link; a lockstep clock's real time is its own).
bool TestRun::waitForFirstFrame(double wait_s) {
  auto* payload = s_.in_.payload.get();
  const double until = now() + wait_s, real_floor = real() + 2.0;
  for (;;) {
    auto frames =
        link(Role::kPayload).call([payload] { return payload->read(drivers::Millis(0)); });
    if (!frames) {
      last_error_[Role::kPayload] = frames.error().message;
      return false;
    }
    if (!frames->empty()) return true;
    if (now() >= until && real() >= real_floor) return false;
    if (now() < until) {
      s_.clock_.sleepUntil(t0_ + now() + c_.tick_s);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
}

/// What the payload's stamps said of its clock, when it is off by more than a stamp's rounding
/// can explain (0.1 %): an event, and the fitted drift in the run's counts.
void TestRun::notePayloadClock() {
  const double drift = estimators_.payloadClockDrift();
  outcome_.payload_clock_drift = drift;
  if (std::abs(drift) < 1e-3) return;
  const std::string pct = (drift > 0 ? "+" : "") + fixedText(100.0 * drift, 2) + " %";
  if (std::abs(drift) <= estimator::FrameClock::kMaxDrift) {
    event("fault",
          "payload clock runs " + pct +
              " against the bench's: the estimator's steps were taken on the bench's time");
  } else {
    event("fault", "payload stamps run " + pct +
                       " against the bench's, too far for a clock's drift: not corrected (is the "
                       "payload's period, or its stamps' unit, what the campaign says?)");
  }
}

TestOutcome TestRun::finish(RunState state, const std::string& reason) {
  outcome_.state = state;
  outcome_.reason = reason;
  // A lagged companion's last lag_s of frames: their estimates from the frames there are.
  estimators_.finish();
  writeLate();
  outcome_.raw = estimators_.raw();
  outcome_.estimate = estimators_.primary();
  outcome_.companions = estimators_.companions();
  outcome_.latency_p50_ms = latency_.quantile(0.50);
  outcome_.latency_p99_ms = latency_.quantile(0.99);
  outcome_.latency_max_ms = latency_.max();
  outcome_.samples_judged = outcome_.estimate.whole.count;
  outcome_.max_lag_s = max_lag_s_;
  notePayloadClock();
  if (profile_start_ >= 0.0 && c_.payload_period_s > 0.0) {
    outcome_.frames_expected =
        static_cast<std::size_t>(std::floor((now() - profile_start_) / c_.payload_period_s + 1e-9));
  }
  auto& rec = s_.rec_;
  rec.counts(run_, outcome_.counts());
  rec.metrics(run_, "whole", "raw", outcome_.raw.whole);
  rec.metrics(run_, "whole", "estimate", outcome_.estimate.whole);
  rec.metrics(run_, "settled", "raw", outcome_.raw.settled);
  rec.metrics(run_, "settled", "estimate", outcome_.estimate.settled);
  for (const auto& [label, m] : outcome_.companions) {
    rec.metrics(run_, "whole", "estimate:" + label, m.whole);
    rec.metrics(run_, "settled", "estimate:" + label, m.settled);
  }
  for (const auto& [seg, m] : outcome_.estimate.per_segment) {
    const auto& name = test_.profile.segments[static_cast<std::size_t>(seg)].name;
    rec.metrics(run_, "segment:" + name, "estimate", m);
    rec.metrics(run_, "segment:" + name, "raw", outcome_.raw.per_segment.at(seg));
  }
  rec.endRun(run_, state, reason);
  if (s_.observer_) s_.observer_->runEnded(outcome_);
  return outcome_;
}

/// Ends the run in the safe state. One the chamber does not confirm, after every retry, makes
/// any ending an instrument error, and says so in the reason's first words.
TestOutcome TestRun::abortSafely(RunState state, const std::string& why) {
  mailbox_.deliverAll();
  auto* chamber = s_.in_.chamber.get();
  SafeState safe(
      c_, link(Role::kChamber), *chamber, s_.clock_, [this] { return now(); }, &s_.control_.give_up,
      [this](const std::string& kind, const std::string& message) { event(kind, message); });
  const auto result = safe.enter(why);
  outcome_.safe_state_needed = true;
  outcome_.safe_state_confirmed = result.confirmed;
  if (!result.confirmed) return finish(RunState::kError, "SAFE STATE NOT CONFIRMED: " + why);
  return finish(state, why);
}

/// The verdict at the end of the profile: a profile the bench could not follow was not the test
/// the limits were written for.
TestOutcome TestRun::judge(long ticks) {
  event("end", "profile complete");
  const double nominal = static_cast<double>(ticks) * c_.tick_s;
  outcome_.stretch = nominal > 0.0 ? lag_s_ / nominal : 0.0;
  if (outcome_.stretch > kMaxStretch || outcome_.frames_lost_lagging > 0) {
    const std::string why =
        "invalid (overload): the bench fell behind its clock: the profile took " +
        fixedText(100.0 * outcome_.stretch, 1) + " % longer than it should (at most " +
        fixedText(100.0 * kMaxStretch, 0) + " %), " + std::to_string(outcome_.frames_lost_lagging) +
        " payload frame(s) lost while it lagged; run simulations in lockstep or at a lower --speed";
    event("fault", why);
    return abortSafely(RunState::kInvalid, why);
  }
  outcome_.limits = campaign::evaluateLimits(c_.limits, test_.profile, estimators_.primary(),
                                             estimators_.companions());
  bool pass = true;
  for (const auto& l : outcome_.limits) {
    event("verdict",
          l.limit.describe() + ": " + std::to_string(l.value) + (l.passed ? " pass" : " FAIL"));
    pass = pass && l.passed;
  }
  // The verdict as judged now goes into the record: reports read it, they do not judge again.
  s_.rec_.limits(run_, limitRecords(outcome_.limits));
  return finish(pass ? RunState::kPassed : RunState::kFailed,
                pass ? "all limits met" : "acceptance limits not met");
}

/// The schedule is absolute: a late tick is caught up by the next, and a lag that only grows
/// means the bench cannot follow its clock.
void TestRun::tick(long tick, double start, const profiles::SetPoint&) {
  const double t = now();
  lag_s_ = std::max(0.0, t - start - static_cast<double>(tick) * c_.tick_s);
  max_lag_s_ = std::max(max_lag_s_, lag_s_);
  if (!lag_reported_ && lag_s_ > std::max(5.0 * c_.tick_s, 0.02 * (t - start))) {
    lag_reported_ = true;
    event("fault", "the bench is " + fixedText(lag_s_, 1) +
                       " s behind its schedule: it cannot follow its clock (run in lockstep, or at "
                       "a lower --speed)");
  }
  requestReadings();
  gather();
}

TestOutcome TestRun::run() {
  t0_ = s_.clock_.now_s();
  auto& rec = s_.rec_;
  run_ = rec.beginRun(index_, test_.profile.name, test_.profile_spec, test_.profile_text,
                      c_.source_text, estimator::formatModelFile(c_.model),
                      std::string("tvac-bench ") + kVersion, campaign::runSettingsToml(c_));
  outcome_.run_id = run_;
  if (s_.observer_) {
    std::vector<std::string> segments;
    for (const auto& seg : test_.profile.segments) segments.push_back(seg.name);
    s_.observer_->runStarted({index_, static_cast<int>(c_.tests.size()), test_.profile.name,
                              rec.runUuid(run_), c_.estimator.name, run_, std::move(segments)});
  }
  event("start", "test " + std::to_string(index_ + 1) + ": " + test_.profile.name);
  if (auto why = preCheck(); !why.empty()) {
    event("fault", "pre-check failed: " + why);
    return finish(RunState::kError, "pre-check failed: " + why);
  }
  event("precheck", "all instruments answer and read plausibly");
  if (!s_.clock_.lockstep()) {
    auto* payload = s_.in_.payload.get();
    link(Role::kPayload)
        .stream(
            [payload]() -> std::optional<Frames> {
              auto r = payload->read(drivers::Millis(50));
              if (r && r->empty()) return std::nullopt;
              return Frames{std::move(r), std::chrono::steady_clock::now()};
            },
            [this](Frames f, Stamp at) { onFrames(std::move(f), at); });
  }
  profiles::ProfileRunner runner(test_.profile);
  auto sp = runner.current();
  segment_ = sp.segment;
  event("segment", "0 " + test_.profile.segments.front().name);
  bool paused = false;
  long ticks = 0;
  // The schedule starts with the profile, after the pre-checks: tick k at start + k tick_s.
  const double start = now();
  profile_start_ = start;
  for (long k = 0;; ++k) {
    ticks = k;
    tick(k, start, sp);  // read
    const double t = now();
    // update: freshness, lost instruments, safety, operator commands, the profile
    noteFreshness();
    if (auto why = rideOut(); !why.empty()) return abortSafely(RunState::kError, why);
    bool safety_pause = false;
    if (auto why = checkSafety(safety_pause); !why.empty())
      return abortSafely(RunState::kAborted, why);
    if (!uncommanded_abort_.empty()) return abortSafely(RunState::kAborted, uncommanded_abort_);
    if (s_.control_.abort.load()) {
      const std::string why = s_.control_.abort_reason.load();
      event("operator", why);
      return abortSafely(RunState::kAborted, why);
    }
    const bool want_pause = s_.control_.pause.load() || safety_pause;
    if (want_pause != paused) {
      paused = want_pause;
      event(safety_pause ? "alarm" : "operator", paused ? "paused" : "resumed");
    }
    if (sp.finished) break;
    if (!paused) {
      const auto before = sp.segment;
      // A guaranteed soak's timer runs only on a recent air reading.
      const double air = fresh_.olderThanBound(Role::kChamber, t) ? kNaN : latest_.air_c;
      sp = runner.advance(c_.tick_s, air);
      if (sp.segment != before) {
        event("segment",
              std::to_string(sp.segment) + " " + test_.profile.segments[sp.segment].name);
      }
      segment_ = sp.segment;
    }
    disturbances_->tick(t - start, lost(Role::kPayload));
    writeSetPoints(sp);  // write
    if (s_.progress_ || s_.observer_) {
      const auto p = progress(sp, runner, paused, t);
      if (s_.progress_) s_.progress_(p);
      if (s_.observer_) s_.observer_->progress(p);
    }
    if (s_.observer_) {
      for (const auto& notice : s_.observer_->takeNotices()) event("lab", notice);
    }
    rec.commitIfDue();
    quiesce();
    const double tick_end = t0_ + start + static_cast<double>(k + 1) * c_.tick_s;
    if (!s_.clock_.lockstep()) serveFramesUntil(tick_end);
    s_.clock_.sleepUntil(tick_end);
  }
  return judge(ticks);
}

std::map<std::string, std::string> TestRun::readingTexts() const {
  auto f = fixedText;
  std::map<std::string, std::string> out;
  out["chamber"] = "air " + f(latest_.air_c, 2) + " °C (set " + f(latest_.air_setpoint_c, 2) +
                   " °C), pressure set " + f(latest_.pressure_setpoint_kpa, 1) + " kPa";
  out["gauge"] = f(latest_.pressure_kpa, 2) + " kPa";
  out["reference"] = f(latest_.reference_c, 3) + " °C";
  out["payload"] = "T0-T3 " + f(last_sample_.node_c[0], 2) + " / " + f(last_sample_.node_c[1], 2) +
                   " / " + f(last_sample_.node_c[2], 2) + " / " + f(last_sample_.node_c[3], 2) +
                   " °C, heater " + f(last_sample_.heater_w, 2) + " W";
  return out;
}

Progress TestRun::progress(const profiles::SetPoint& sp, const profiles::ProfileRunner& runner,
                           bool paused, double t) {
  Progress p;
  p.test_index = index_;
  p.test_count = static_cast<int>(c_.tests.size());
  p.test_name = test_.profile.name;
  p.segment = sp.segment;
  p.segment_name = test_.profile.segments[static_cast<std::size_t>(sp.segment)].name;
  p.state = paused ? "paused" : (sp.holding ? "waiting for the air" : "running");
  p.elapsed_s = t;
  // What is left of the profile: it does not shrink while paused or while a guaranteed soak
  // waits for the air.
  double left = 0.0;
  const auto& segs = test_.profile.segments;
  for (std::size_t j = static_cast<std::size_t>(sp.segment) + 1; j < segs.size(); ++j)
    left += segs[j].duration_s;
  if (static_cast<std::size_t>(sp.segment) < segs.size()) {
    left += std::max(
        0.0, segs[static_cast<std::size_t>(sp.segment)].duration_s - runner.segmentElapsed_s());
  }
  p.remaining_s = sp.finished ? 0.0 : left;
  p.reference_c = fresh_.stale(Role::kReference) ? kNaN : latest_.reference_c;
  p.estimate_c = last_sample_.estimate_c;
  p.estimate_sd_c = last_sample_.estimate_sd_c;
  p.companions = estimators_.companionEstimates();
  p.late = std::exchange(late_, {});
  p.raw_c = last_sample_.node_c[3];
  const auto m = estimators_.primary().whole;
  p.rmse_c = m.rmse_c;
  p.r2 = m.r2;
  p.mean_c = m.mean_c;
  p.samples = outcome_.samples;
  for (int i = 0; i < 4; ++i) p.node_c[i] = last_sample_.node_c[i];
  p.heater_w = last_sample_.heater_w;
  p.pressure_kpa = latest_.pressure_kpa;
  p.air_c = latest_.air_c;
  p.air_setpoint_c = latest_.air_setpoint_c;
  p.pressure_setpoint_kpa = latest_.pressure_setpoint_kpa;
  p.limits = campaign::evaluateLimits(c_.limits, test_.profile, estimators_.primary(),
                                      estimators_.companions());
  const auto texts = readingTexts();
  for (const Role role : kRoles) {
    const auto snapshot = link(role).snapshot();
    auto st = instrumentStatus(c_, role, &snapshot, texts.at(roleText(role)), last_error_[role]);
    st.age_s = fresh_.age(role, t);
    st.stale = fresh_.stale(role);
    if (st.stale) p.stale.push_back(st.role);
    p.instruments.push_back(std::move(st));
  }
  return p;
}

TestOutcome Sequencer::runTest(int index) {
  TestRun run(*this, index);
  auto out = run.run();
  return out;
}

}  // namespace tvac::bench
