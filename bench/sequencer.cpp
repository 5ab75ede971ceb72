#include "bench/sequencer.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <thread>

#include "bench/freshness.h"
#include "common/check.h"
#include "common/number_text.h"
#include "drivers/registry.h"
#include "estimator/estimator.h"
#include "estimator/io/model_file.h"
#include "profiles/chamber_profile.h"
#include "version.h"

namespace tvac::bench {

Instruments makeInstruments(const campaign::Campaign& c, const std::string& dir) {
  auto conn = [&](const std::string& role) {
    return dir.empty() ? c.instruments.at(role).connection
                       : "pty:" + (std::filesystem::path(dir) / role).string();
  };
  auto options = [&](const std::string& role) {
    drivers::DriverOptions o;
    o.reply_timeout = drivers::Millis(c.instruments.at(role).reply_timeout_ms);
    return o;
  };
  Instruments in;
  in.chamber =
      drivers::makeChamber(c.instruments.at("chamber").driver, conn("chamber"), options("chamber"));
  in.gauge =
      drivers::makePressureGauge(c.instruments.at("gauge").driver, conn("gauge"), options("gauge"));
  in.reference = drivers::makeThermometer(c.instruments.at("reference").driver, conn("reference"),
                                          options("reference"));
  in.payload = drivers::makePayloadLink(c.instruments.at("payload").driver, conn("payload"));
  return in;
}

std::vector<InstrumentStatus> instrumentStatuses(const campaign::Campaign& c, const Instruments& in,
                                                 const std::map<std::string, std::string>& readings,
                                                 const std::map<std::string, std::string>& errors) {
  std::vector<InstrumentStatus> out;
  const std::pair<const char*, const drivers::Instrument*> roles[] = {
      {"chamber", in.chamber.get()},
      {"gauge", in.gauge.get()},
      {"reference", in.reference.get()},
      {"payload", in.payload.get()}};
  for (const auto& [role, device] : roles) {
    InstrumentStatus st;
    st.role = role;
    if (auto it = c.instruments.find(role); it != c.instruments.end())
      st.driver = it->second.driver;
    if (device) {
      st.connection = device->connection();
      st.state = drivers::lifecycleName(device->state());
      st.identity = device->identity().text();
      st.counters = device->counters();
    } else {
      st.state = "not connected";
    }
    if (auto it = readings.find(role); it != readings.end()) st.reading = it->second;
    if (auto it = errors.find(role); it != errors.end()) st.error = it->second;
    out.push_back(st);
  }
  return out;
}

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

std::map<std::string, double> TestOutcome::counts() const {
  return {{"frames_expected", static_cast<double>(frames_expected)},
          {"frames", static_cast<double>(samples)},
          {"frames_missing", static_cast<double>(frames_missing)},
          {"frames_lost_lagging", static_cast<double>(frames_lost_lagging)},
          {"samples_judged", static_cast<double>(samples_judged)},
          {"max_lag_s", max_lag_s},
          {"stretch", stretch}};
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

// The state of one test run.
struct Sequencer::Impl {
  Sequencer& s;
  const campaign::TestEntry& test;
  int index;
  std::int64_t run = 0;
  double t0 = 0.0;
  TestOutcome outcome;
  AlignedSample latest;  // the latest reading of every stream, and when it was taken
  bool have_reference = false;
  Freshness fresh;                                  // each stream's last fresh, good reading
  std::map<std::string, bool> down;                 // device -> its link broke (hang-up, I/O)
  std::map<std::string, double> next_reconnect_s;   // device -> when to try again
  std::map<std::string, int> reconnect_tries;       // device -> tries since it was lost
  std::map<std::string, std::uint64_t> reasserted;  // device -> settings re-asserted, seen
  std::unique_ptr<estimator::Estimator> est;
  /// The estimators run beside the primary ([[companion]]), each with its own metrics.
  struct CompanionRun {
    std::string label;
    std::unique_ptr<estimator::Estimator> est;
    estimator::TestMetricsAccumulator acc;
    double last = kNaN;
  };
  std::vector<CompanionRun> companions;
  bool have_frame = false;
  std::uint64_t last_frame_ms = 0;
  double last_heater = 0.0;
  Eigen::Vector4d last_y = Eigen::Vector4d::Zero();
  estimator::TestMetricsAccumulator raw_acc, est_acc;
  double prev_air = kNaN, prev_air_t = 0.0;
  std::map<const campaign::SafetyLimit*, bool> tripped;
  // Keeping up (docs/campaign.md, "Falling behind"): how late each tick starts against its
  // schedule, and payload frames lost while the bench was late.
  double max_lag_s = 0.0;
  double lag_s = 0.0;
  bool lag_reported = false;
  std::size_t frames_lost_lagging = 0;
  double profile_start = -1.0;  // bench time the profile started (after the pre-checks)

  static constexpr const char* kDevices[] = {"chamber", "gauge", "reference", "payload"};

  Impl(Sequencer& seq, const campaign::TestEntry& t, int i)
      : s(seq), test(t), index(i), raw_acc(seq.c_.settle_s), est_acc(seq.c_.settle_s) {
    // Nothing is known before the first readings: show and record "no value", not 0.
    latest.reference_c = latest.reference_t_s = kNaN;
    latest.pressure_kpa = latest.pressure_t_s = kNaN;
    latest.air_c = latest.air_t_s = latest.air_setpoint_c = latest.pressure_setpoint_kpa = kNaN;
    last_sample.estimate_c = last_sample.heater_w = kNaN;
    for (double& v : last_sample.node_c) v = kNaN;
  }

  std::map<std::string, estimator::TestMetrics> companionMetrics() const {
    std::map<std::string, estimator::TestMetrics> out;
    for (const auto& k : companions) out[k.label] = k.acc.result();
    return out;
  }

  double now() const { return s.clock_.now_s() - t0; }
  double real() const { return s.clock_.realNow_s(); }
  void event(const std::string& kind, const std::string& message) {
    const double t = now();
    s.rec_.event(run, t, kind, message);
    if (s.on_event_) s.on_event_(RunEvent{index, t, kind, message});
    if (s.observer_) s.observer_->event(RunEvent{index, t, kind, message});
  }

  drivers::Instrument& device(const std::string& name) {
    if (name == "chamber") return *s.in_.chamber;
    if (name == "gauge") return *s.in_.gauge;
    if (name == "reference") return *s.in_.reference;
    return *s.in_.payload;
  }

  /// Lost: its link broke, or it has had no fresh reading within its bound. Either way it is
  /// reconnected, ridden out, and then the run ends safely.
  bool lost(const std::string& name) { return down[name] || fresh.stale(name); }
  /// Its transport is open (a broken link is closed until a reconnect succeeds).
  bool linkUp(const std::string& name) {
    return device(name).state() != drivers::LifecycleState::kError;
  }

  // Bookkeeping of every instrument answer: a good answer after a broken link says it is back;
  // a failure is recorded once while the device is lost (its loss was recorded, and its return
  // will be).
  template <typename T>
  bool ok(const std::string& name, const drivers::Result<T>& r) {
    if (r) {
      if (down[name]) {
        down[name] = false;
        event("link", name + " is back");
      }
      return true;
    }
    last_error[name] = r.error().message;
    if (!down[name] && device(name).state() == drivers::LifecycleState::kError) {
      down[name] = true;
      event("fault", name + ": " + r.error().message);
    } else if (!lost(name) && r.error().code != drivers::ErrorCode::kTimeout) {
      event("fault", name + ": " + r.error().message);
    }
    return false;
  }

  std::string preCheck() {
    for (const char* name : kDevices) {
      auto& d = device(name);
      if (d.state() != drivers::LifecycleState::kInactive &&
          d.state() != drivers::LifecycleState::kActive) {
        auto id = d.configure();
        if (!id) return std::string(name) + " does not answer: " + id.error().message;
        event("identified", std::string(name) + ": " + id->text() + " on " + d.connection());
      }
      down[name] = false;
    }
    if (s.in_.chamber->state() != drivers::LifecycleState::kActive) {
      if (auto a = s.in_.chamber->activate(); !a)
        return "chamber will not activate: " + a.error().message;
    }
    auto chamber = s.in_.chamber->read();
    if (!chamber) return "chamber: " + chamber.error().message;
    if (!(chamber->air_c > -100.0 && chamber->air_c < 200.0)) {
      return "chamber air reads " + std::to_string(chamber->air_c) + " °C: not plausible";
    }
    auto gauge = s.in_.gauge->read();
    if (!gauge) return "gauge: " + gauge.error().message;
    if (!(gauge->pressure_kpa >= 0.0 && gauge->pressure_kpa < 150.0)) {
      return "gauge reads " + std::to_string(gauge->pressure_kpa) + " kPa (" + gauge->status_text +
             "): not plausible";
    }
    // The payload streams: wait for its first good frame for a few periods on the bench's
    // clock, and never less than two real seconds (an accelerated clock must not make a
    // loaded machine look like a dead link).
    const double wait_s = std::max(10.0 * s.c_.tick_s, 5.0 * s.c_.payload_period_s);
    const double wait_until = now() + wait_s;
    const double real_floor = real() + 2.0;  // a lockstep clock's real time is its own
    bool got_frame = false;
    while (!got_frame) {
      auto frames = s.in_.payload->read(drivers::Millis(0));
      if (!frames) return "payload: " + frames.error().message;
      got_frame = !frames->empty();
      if (got_frame) break;
      if (now() >= wait_until && real() >= real_floor) break;
      if (now() < wait_until) {
        s.clock_.sleepUntil(t0 + now() + s.c_.tick_s);
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    if (!got_frame) {
      return "payload: no telemetry frame within " + std::to_string(wait_s) +
             " s (is it powered and on " + s.in_.payload->connection() + "?)";
    }
    const int ch = s.c_.instruments.at("reference").channel;
    auto ref = s.in_.reference->read(ch);
    if (!ref) return "reference: " + ref.error().message;
    if (!(ref->temperature_c > -100.0 && ref->temperature_c < 200.0))
      return "reference reading not plausible";
    // Every stream starts fresh from here: each was just read.
    for (const char* name : kDevices) fresh.watch(name, s.c_.staleAfter(name), now(), real());
    for (const char* name : kDevices) reasserted[name] = device(name).counters().reasserted;
    return "";
  }

  // ---- read ----

  void readInstruments() {
    const double t = now();
    if (linkUp("chamber")) {
      if (auto r = s.in_.chamber->read(); ok("chamber", r)) {
        s.rec_.reading(run, t, "chamber", "air_c", r->air_c);
        s.rec_.reading(run, t, "chamber", "air_setpoint_c", r->air_setpoint_c);
        if (s.in_.chamber->controlsPressure()) {
          s.rec_.reading(run, t, "chamber", "pressure_kpa", r->pressure_kpa);
        }
        latest.air_c = r->air_c;
        latest.air_t_s = t;
        latest.air_setpoint_c = r->air_setpoint_c;
        if (s.in_.chamber->controlsPressure())
          latest.pressure_setpoint_kpa = r->pressure_setpoint_kpa;
        if (std::isfinite(r->air_c)) fresh.fresh("chamber", t, real());
      }
    }
    if (linkUp("gauge")) {
      if (auto r = s.in_.gauge->read(); ok("gauge", r)) {
        if (std::isfinite(r->pressure_kpa)) {
          s.rec_.reading(run, t, "gauge", "pressure_kpa", r->pressure_kpa);
          latest.pressure_kpa = r->pressure_kpa;
          latest.pressure_t_s = t;
          fresh.fresh("gauge", t, real());
        } else {
          last_error["gauge"] = "the gauge reports " + r->status_text;
        }
      }
    }
    if (linkUp("reference")) {
      if (auto r = s.in_.reference->read(s.c_.instruments.at("reference").channel);
          ok("reference", r)) {
        if (r->fresh) {
          s.rec_.reading(run, t, "reference", "temperature_c", r->temperature_c);
          latest.reference_c = r->temperature_c;
          latest.reference_t_s = t;
          have_reference = true;
          fresh.fresh("reference", t, real());
        }
      }
    }
    if (linkUp("payload")) {
      auto frames = s.in_.payload->read(drivers::Millis(0));
      if (ok("payload", frames)) {
        for (const auto& f : *frames) {
          const long missed = readFrame(f);
          writeSample(f, estimateFrame(f, missed));
        }
      }
    }
    // A driver that found its device had lost a setting it made (a restart on a live line) has
    // set it again: say so once each time.
    for (const char* name : kDevices) {
      const auto n = device(name).counters().reasserted;
      if (n != reasserted[name]) {
        reasserted[name] = n;
        event("link", std::string(name) +
                          ": the device had lost its settings (restarted on a live line?); "
                          "the driver set them again");
      }
    }
  }

  // A payload frame, like a tick, is read, then updates the estimate, then is written.

  /// Read: the frame against the payload's own time base. Frames missed since the last one
  /// (0: none), or -1 if the payload's clock went back (it restarted).
  long readFrame(const drivers::payload::Frame& f) {
    long missed = 0;
    if (have_frame) {
      const double periods =
          (static_cast<double>(f.payload_time_ms) - static_cast<double>(last_frame_ms)) /
          (1000.0 * s.c_.payload_period_s);
      const long gap = std::lround(periods);
      if (gap <= 0) {
        event("fault", "payload time went back (restart?): estimator restarted");
        missed = -1;
      } else if (gap > 1) {
        missed = gap - 1;
        outcome.frames_missing += static_cast<std::size_t>(missed);
        event("fault", "payload: " + std::to_string(missed) + " frame(s) missing");
        // Frames the bench was too late to read are its own fault, not the payload's.
        if (lag_s > std::max(s.c_.tick_s, s.c_.payload_period_s))
          frames_lost_lagging += static_cast<std::size_t>(missed);
      }
    }
    have_frame = true;
    last_frame_ms = f.payload_time_ms;
    return missed;
  }

  /// Update: every estimator through the missed frames, then on this one; the companions'
  /// estimates are kept in their `last`.
  double estimateFrame(const drivers::payload::Frame& f, long missed) {
    const Eigen::Vector4d y(f.node_c[0], f.node_c[1], f.node_c[2], f.node_c[3]);
    const double estimate = stepOne(*est, y, f.heater_w, missed, "");
    for (auto& k : companions) k.last = stepOne(*k.est, y, f.heater_w, missed, k.label);
    last_heater = f.heater_w;
    last_y = y;
    return estimate;
  }

  double stepOne(estimator::Estimator& e, const Eigen::Vector4d& y, double heater_w, long missed,
                 const std::string& label) {
    if (missed < 0) e.reset();
    // Keep the estimator on its time base over missed frames: nothing measured, for an estimator
    // that predicts through that (the Kalman filter); else the last measurement held. The heater
    // is taken to hold its last reported power.
    const Eigen::Vector4d missing = Eigen::Vector4d::Constant(kNaN);
    for (long k = 0; k < missed && k < 100000; ++k) {
      e.step(last_heater, e.takesMissingReadings() ? missing : last_y, latest.pressure_kpa);
    }
    const double estimate = e.step(heater_w, y, latest.pressure_kpa);
    for (const auto& flag : e.takeFlags())
      event("estimator", label.empty() ? flag : "[" + label + "] " + flag);
    return estimate;
  }

  /// Write: the frame aligned with the latest readings, into the record and the metrics.
  void writeSample(const drivers::payload::Frame& f, double estimate) {
    AlignedSample x = latest;
    x.t_s = now();
    fresh.fresh("payload", x.t_s, real());
    x.segment = runner_segment;
    x.payload_seq = f.sequence;
    x.payload_t_ms = f.payload_time_ms;
    for (int i = 0; i < 4; ++i) x.node_c[i] = f.node_c[i];
    x.heater_w = f.heater_w;
    x.status = f.status;
    x.estimate_c = estimate;
    // The reference enters the sample, and with it the metrics, only while it is fresh.
    const bool reference_fresh = have_reference && !fresh.olderThanBound("reference", x.t_s);
    if (!reference_fresh) x.reference_c = x.reference_t_s = kNaN;
    s.rec_.sample(run, x);
    for (const auto& k : companions) s.rec_.estimate(run, x.t_s, k.label, k.last);
    if (s.observer_) {
      std::vector<std::pair<std::string, double>> others;
      others.reserve(companions.size());
      for (const auto& k : companions) others.emplace_back(k.label, k.last);
      s.observer_->sample(x, others);
    }
    ++outcome.samples;
    if (reference_fresh) {
      raw_acc.add(x.t_s, x.segment, x.reference_c, f.node_c[3]);
      est_acc.add(x.t_s, x.segment, x.reference_c, estimate);
      for (auto& k : companions) {
        if (std::isfinite(k.last)) k.acc.add(x.t_s, x.segment, x.reference_c, k.last);
      }
    }
    last_sample = x;
  }

  // ---- update ----

  /// Streams that went stale or came back, as events.
  void noteFreshness() {
    const double t = now();
    for (const auto& c : fresh.update(t, real())) {
      char age[32];
      std::snprintf(age, sizeof age, "%.1f", c.age_s);
      if (c.stale) {
        char bound[32];
        std::snprintf(bound, sizeof bound, "%g", fresh.bound(c.stream));
        const auto why = last_error.find(c.stream);
        event("stale", c.stream + ": no fresh reading for " + age + " s (bound " + bound + " s)" +
                           (why != last_error.end() ? ": " + why->second : ""));
      } else {
        event("fresh", c.stream + ": fresh again after " + age + " s");
        reconnect_tries[c.stream] = 0;
      }
    }
  }

  /// A lost instrument is retried (at once, then at growing intervals up to 4 s); away longer
  /// than ride_out_s since its last fresh reading, it ends the run. Returns the reason, or "".
  std::string rideOut() {
    const double t = now();
    for (const char* name : kDevices) {
      if (!lost(name)) continue;
      if (t - fresh.last(name) > s.c_.ride_out_s) {
        return std::string(name) + (down[name] ? " lost" : " without a fresh reading") +
               " for more than " + number(s.c_.ride_out_s) + " s";
      }
      int& tries = reconnect_tries[name];
      if (tries > 0 && t < next_reconnect_s[name]) continue;
      ++tries;
      next_reconnect_s[name] =
          t + std::min(4.0, s.c_.tick_s * std::pow(2.0, std::min(tries - 1, 16)));
      if (auto id = device(name).reconnect(); !id) last_error[name] = id.error().message;
    }
    return "";
  }

  // Returns a reason to abort, or "".
  std::string checkSafety(bool& pause_now) {
    pause_now = false;
    const double t = now();
    double rate = kNaN;
    if (std::isfinite(prev_air) && latest.air_t_s > prev_air_t) {
      rate = (latest.air_c - prev_air) / (latest.air_t_s - prev_air_t) * 60.0;
    }
    if (latest.air_t_s > prev_air_t) {
      prev_air = latest.air_c;
      prev_air_t = latest.air_t_s;
    }
    for (const auto& l : s.c_.safety) {
      std::vector<double> values;
      switch (l.kind) {
        case campaign::SafetyKind::kAir:
          values = {latest.air_c};
          break;
        case campaign::SafetyKind::kPressure:
          values = {latest.pressure_kpa};
          break;
        case campaign::SafetyKind::kReference:
          values = {latest.reference_c};
          break;
        case campaign::SafetyKind::kAirRate:
          values = {std::abs(rate)};
          break;
        case campaign::SafetyKind::kPayload:
          if (have_frame) values = {last_y[0], last_y[1], last_y[2], last_y[3]};
          break;
        case campaign::SafetyKind::kLinkSilent:
          values = {t - fresh.last(l.device)};
          break;
      }
      const auto* quantity = campaign::findSafetyQuantity(l.quantity);
      TVAC_CHECK(quantity != nullptr, "safety quantity '" + l.quantity + "' is not in the table");
      const std::string source(quantity->source);  // the stream the quantity comes from
      bool bad = false;
      std::string what;
      // A quantity with no fresh value cannot be judged: past its bound it counts as violated.
      if (!source.empty() && fresh.stale(source)) {
        bad = true;
        what = "no fresh " + source + " reading for " + fixed(t - fresh.last(source), 1) + " s";
      }
      for (double v : values) {
        if (bad || !std::isfinite(v)) continue;
        if ((l.min && v < *l.min) || (l.max && v > *l.max)) {
          bad = true;
          what = std::to_string(v);
        }
      }
      if (bad && !tripped[&l]) {
        tripped[&l] = true;
        event("alarm", "safety limit " + l.describe() + " crossed: " + what);
        if (l.action == campaign::SafetyAction::kAbort)
          return "safety limit " + l.describe() + " crossed (" + what + ")";
      }
      if (!bad && tripped[&l]) {
        tripped[&l] = false;
        event("alarm", "safety limit " + l.describe() + " clear again");
      }
      if (bad && l.action == campaign::SafetyAction::kPause) pause_now = true;
    }
    return "";
  }

  /// The chamber's safe state, written in its controller's order and read back. False (with an
  /// `error` event) unless the chamber confirms the safe set points under control.
  bool safeState(const std::string& why) {
    event("safe_state", why);
    auto& chamber = *s.in_.chamber;
    if (chamber.state() == drivers::LifecycleState::kError ||
        chamber.state() == drivers::LifecycleState::kUnconfigured) {
      if (auto id = chamber.reconnect(); !id) {
        event("error",
              "safe state not written: the chamber does not answer: " + id.error().message);
        return false;
      }
    }
    auto r = chamber.enterSafeState(s.c_.safe_temperature_c, s.c_.safe_pressure_kpa);
    if (!r) r = chamber.enterSafeState(s.c_.safe_temperature_c, s.c_.safe_pressure_kpa);
    if (!r) {
      event("error", "safe state not written: " + r.error().message);
      return false;
    }
    for (const auto& note : r->notes) event("fault", "safe state: " + note);
    auto near = [](double got, double want) { return std::abs(got - want) <= 0.051; };
    const bool air_ok = near(r->air_setpoint_c, s.c_.safe_temperature_c);
    const bool pressure_ok =
        !chamber.controlsPressure() || near(r->pressure_setpoint_kpa, s.c_.safe_pressure_kpa);
    const std::string readback =
        "the chamber reads back air set point " + fixed(r->air_setpoint_c, 2) + " °C" +
        (chamber.controlsPressure()
             ? ", pressure set point " + fixed(r->pressure_setpoint_kpa, 2) + " kPa"
             : std::string()) +
        " (" + r->mode + ")";
    if (air_ok && pressure_ok && r->controlling) {
      event("safe_state", readback);
      return true;
    }
    event("error",
          "safe state not confirmed: " + readback + "; wanted " +
              fixed(s.c_.safe_temperature_c, 2) + " °C" +
              (chamber.controlsPressure() ? ", " + fixed(s.c_.safe_pressure_kpa, 2) + " kPa"
                                          : std::string()) +
              " under control");
    return false;
  }

  int runner_segment = 0;

  /// The profile's disturbances, commanded to the payload when they are due (t: seconds since
  /// the profile started): the heater override as HEAT (the payload reports that power, a known
  /// input), unknown heat on the mainboard as LOAD on the payload's test load (not reported).
  std::vector<int> disturbance_tries;
  /// The model node the payload driver's test load heats ("" if it has none).
  std::string testLoadNode() const {
    const auto& info =
        drivers::findDriver(s.c_.instruments.at("payload").driver, drivers::Role::kPayload);
    const auto& names = s.c_.model.model.parameters().node_names;
    const int node = info.capabilities.test_load_node;
    return node >= 0 && node < static_cast<int>(names.size())
               ? names[static_cast<std::size_t>(node)]
               : std::string();
  }
  void commandDisturbances(double t) {
    const auto& list = test.profile.disturbances;
    disturbance_tries.resize(list.size(), 0);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto& d = list[i];
      int& tries = disturbance_tries[i];
      if (tries < 0 || t < d.start_s || tries >= 3) continue;
      if (t >= d.start_s + d.duration_s) {  // missed entirely (the payload was away)
        tries = -1;
        event("fault",
              "disturbance at " + fixed(d.start_s, 0) + " s not commanded: its time passed");
        continue;
      }
      drivers::payload::Command c;
      const bool heat = d.kind == profiles::DisturbanceKind::kHeaterPower;
      if (!heat && d.node != testLoadNode()) {
        tries = -1;
        const auto where = testLoadNode();
        event("fault", "heat_load on '" + d.node + "' not applied: " +
                           (where.empty() ? std::string("the payload has no test load")
                                          : "the payload's test load is on the " + where));
        continue;
      }
      c.kind =
          heat ? drivers::payload::Command::Kind::kHeat : drivers::payload::Command::Kind::kLoad;
      c.power_w = d.power_w;
      c.duration_s = d.start_s + d.duration_s - t;  // what is left of it
      if (lost("payload")) continue;
      if (auto r = s.in_.payload->command(c); !r) {
        ++tries;
        event("fault", "payload command failed (" + r.error().message + ")" +
                           (tries >= 3 ? ": given up" : ": tried again next tick"));
        continue;
      }
      tries = -1;
      event("disturbance",
            std::string(heat ? "heater held at " : "test load on the mainboard at ") +
                fixed(c.power_w, 2) + " W for " + fixed(c.duration_s, 0) + " s" +
                (heat ? " (reported: a known input)" : " (not reported: unknown heat)"));
    }
  }
  AlignedSample last_sample;
  std::map<std::string, std::string> last_error;  // device -> its last failure

  static std::string fixed(double v, int decimals) { return fixedText(v, decimals); }
  static std::string number(double v) { return shortText(v); }

  std::map<std::string, std::string> readingTexts() const {
    auto f = fixed;
    std::map<std::string, std::string> out;
    out["chamber"] = "air " + f(latest.air_c, 2) + " °C (set " + f(latest.air_setpoint_c, 2) +
                     " °C), pressure set " + f(latest.pressure_setpoint_kpa, 1) + " kPa";
    out["gauge"] = f(latest.pressure_kpa, 2) + " kPa";
    out["reference"] = f(latest.reference_c, 3) + " °C";
    out["payload"] = "T0-T3 " + f(last_sample.node_c[0], 2) + " / " + f(last_sample.node_c[1], 2) +
                     " / " + f(last_sample.node_c[2], 2) + " / " + f(last_sample.node_c[3], 2) +
                     " °C, heater " + f(last_sample.heater_w, 2) + " W";
    return out;
  }

  // Latency histogram, 10 µs bins up to 100 ms (fixed memory however long the run).
  std::vector<std::uint64_t> latency_bins = std::vector<std::uint64_t>(10001, 0);
  std::uint64_t latency_count = 0;
  double latency_max_ms = 0.0;
  void noteLatency(double ms) {
    latency_bins[std::min<std::size_t>(10000, static_cast<std::size_t>(ms * 100.0))]++;
    ++latency_count;
    latency_max_ms = std::max(latency_max_ms, ms);
  }
  double latencyQuantile(double q) const {
    if (latency_count == 0) return 0.0;
    const auto want = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(latency_count)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < latency_bins.size(); ++i) {
      seen += latency_bins[i];
      if (seen >= want) return static_cast<double>(i + 1) / 100.0;
    }
    return latency_max_ms;
  }

  // Between ticks: wait on the payload link and take each frame as it arrives.
  void serveFramesUntil(double tick_end) {
    while (true) {
      const double left = s.clock_.realSecondsUntil(tick_end);
      if (left <= 0.0) return;
      const auto wait =
          drivers::Millis(std::max<long>(1, std::min<long>(50, std::lround(left * 1000.0))));
      auto frames = s.in_.payload->read(wait);
      const auto arrived = std::chrono::steady_clock::now();
      if (!ok("payload", frames)) return;
      for (const auto& f : *frames) {
        const long missed = readFrame(f);
        writeSample(f, estimateFrame(f, missed));
      }
      if (!frames->empty()) {
        s.rec_.commitIfDue();
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - arrived)
                .count();
        noteLatency(ms);
      }
    }
  }

  Progress progress(const profiles::SetPoint& sp, const profiles::ProfileRunner& runner,
                    bool paused, double t) {
    Progress p;
    p.test_index = index;
    p.test_name = test.profile.name;
    p.segment_name = test.profile.segments[sp.segment].name;
    p.state = paused ? "paused" : (sp.holding ? "waiting for the air" : "running");
    p.elapsed_s = t;
    // What is left of the profile: it does not shrink while paused or while a guaranteed soak
    // waits for the air.
    double left = 0.0;
    const auto& segs = test.profile.segments;
    for (std::size_t j = static_cast<std::size_t>(sp.segment) + 1; j < segs.size(); ++j)
      left += segs[j].duration_s;
    if (static_cast<std::size_t>(sp.segment) < segs.size())
      left += std::max(
          0.0, segs[static_cast<std::size_t>(sp.segment)].duration_s - runner.segmentElapsed_s());
    p.remaining_s = sp.finished ? 0.0 : left;
    p.reference_c = fresh.stale("reference") ? kNaN : latest.reference_c;
    p.estimate_c = last_sample.estimate_c;
    for (const auto& k : companions) p.companions.emplace_back(k.label, k.last);
    p.raw_c = last_sample.node_c[3];
    const auto m = est_acc.result().whole;
    p.rmse_c = m.rmse_c;
    p.r2 = m.r2;
    p.mean_c = m.mean_c;
    p.samples = outcome.samples;
    p.test_count = static_cast<int>(s.c_.tests.size());
    p.segment = sp.segment;
    for (int i = 0; i < 4; ++i) p.node_c[i] = last_sample.node_c[i];
    p.heater_w = last_sample.heater_w;
    p.pressure_kpa = latest.pressure_kpa;
    p.air_c = latest.air_c;
    p.air_setpoint_c = latest.air_setpoint_c;
    p.limits =
        campaign::evaluateLimits(s.c_.limits, test.profile, est_acc.result(), companionMetrics());
    p.instruments = instrumentStatuses(s.c_, s.in_, readingTexts(), last_error);
    for (auto& st : p.instruments) {
      st.age_s = fresh.age(st.role, t);
      st.stale = fresh.stale(st.role);
      if (st.stale) p.stale.push_back(st.role);
    }
    return p;
  }
};

TestOutcome Sequencer::runTest(int index) {
  const auto& test = c_.tests.at(static_cast<std::size_t>(index));
  Impl x(*this, test, index);
  x.t0 = clock_.now_s();
  x.run =
      rec_.beginRun(index, test.profile.name, test.profile_spec, test.profile_text, c_.source_text,
                    estimator::formatModelFile(c_.model), std::string("tvac-bench ") + kVersion);
  x.outcome.run_id = x.run;
  if (observer_) {
    observer_->runStarted({index, static_cast<int>(c_.tests.size()), test.profile.name,
                           rec_.runUuid(x.run), c_.estimator.name, x.run});
  }
  x.est = estimator::makeEstimator(c_.estimator, c_.model.model, c_.payload_period_s);
  for (const auto& k : c_.companions) {
    x.companions.push_back(
        {k.label, estimator::makeEstimator(k.settings, c_.model.model, c_.payload_period_s),
         estimator::TestMetricsAccumulator(c_.settle_s), kNaN});
  }
  auto finish = [&](RunState state, const std::string& reason) {
    x.outcome.state = state;
    x.outcome.reason = reason;
    x.outcome.raw = x.raw_acc.result();
    x.outcome.estimate = x.est_acc.result();
    x.outcome.latency_p50_ms = x.latencyQuantile(0.50);
    x.outcome.latency_p99_ms = x.latencyQuantile(0.99);
    x.outcome.latency_max_ms = x.latency_max_ms;
    x.outcome.samples_judged = x.outcome.estimate.whole.count;
    x.outcome.max_lag_s = x.max_lag_s;
    if (x.profile_start >= 0.0 && c_.payload_period_s > 0.0) {
      x.outcome.frames_expected = static_cast<std::size_t>(
          std::floor((x.now() - x.profile_start) / c_.payload_period_s + 1e-9));
    }
    rec_.counts(x.run, x.outcome.counts());
    rec_.metrics(x.run, "whole", "raw", x.outcome.raw.whole);
    rec_.metrics(x.run, "whole", "estimate", x.outcome.estimate.whole);
    rec_.metrics(x.run, "settled", "raw", x.outcome.raw.settled);
    rec_.metrics(x.run, "settled", "estimate", x.outcome.estimate.settled);
    x.outcome.companions = x.companionMetrics();
    for (const auto& [label, m] : x.outcome.companions) {
      rec_.metrics(x.run, "whole", "estimate:" + label, m.whole);
      rec_.metrics(x.run, "settled", "estimate:" + label, m.settled);
    }
    for (const auto& [seg, m] : x.outcome.estimate.per_segment) {
      rec_.metrics(x.run, "segment:" + test.profile.segments[seg].name, "estimate", m);
      rec_.metrics(x.run, "segment:" + test.profile.segments[seg].name, "raw",
                   x.outcome.raw.per_segment.at(seg));
    }
    rec_.endRun(x.run, state, reason);
    if (observer_) observer_->runEnded(x.outcome);
    return x.outcome;
  };
  // Ends the run in the safe state: a safe state the chamber does not confirm makes any ending
  // an instrument error.
  auto abortSafely = [&](RunState state, const std::string& why) {
    if (!x.safeState(why)) return finish(RunState::kError, why + "; safe state not confirmed");
    return finish(state, why);
  };

  x.event("start", "test " + std::to_string(index + 1) + ": " + test.profile.name);
  if (auto why = x.preCheck(); !why.empty()) {
    x.event("fault", "pre-check failed: " + why);
    return finish(RunState::kError, "pre-check failed: " + why);
  }
  x.event("precheck", "all instruments answer and read plausibly");

  profiles::ProfileRunner runner(test.profile);
  auto sp = runner.current();
  x.runner_segment = sp.segment;
  x.event("segment", "0 " + test.profile.segments.front().name);
  bool paused = false;
  long ticks = 0;
  // The schedule starts with the profile, after the pre-checks: tick k at start + k tick_s.
  const double start = x.now();
  x.profile_start = start;
  for (long tick = 0;; ++tick) {
    const double t = x.now();
    ticks = tick;
    // The schedule is absolute: a late tick is caught up by the next, and a lag that only grows
    // means the bench cannot follow its clock.
    x.lag_s = std::max(0.0, t - start - static_cast<double>(tick) * c_.tick_s);
    x.max_lag_s = std::max(x.max_lag_s, x.lag_s);
    if (!x.lag_reported && x.lag_s > std::max(5.0 * c_.tick_s, 0.02 * (t - start))) {
      x.lag_reported = true;
      x.event("fault",
              "the bench is " + Impl::fixed(x.lag_s, 1) +
                  " s behind its schedule: it cannot follow its clock (run in lockstep, or "
                  "at a lower --speed)");
    }
    // read
    x.readInstruments();
    // update: freshness, lost instruments, safety, operator commands, the profile
    x.noteFreshness();
    if (auto why = x.rideOut(); !why.empty()) return abortSafely(RunState::kError, why);
    bool safety_pause = false;
    if (auto why = x.checkSafety(safety_pause); !why.empty())
      return abortSafely(RunState::kAborted, why);
    if (control_.abort.load()) {
      const std::string why = control_.abort_reason.load();
      x.event("operator", why);
      return abortSafely(RunState::kAborted, why);
    }
    const bool want_pause = control_.pause.load() || safety_pause;
    if (want_pause != paused) {
      paused = want_pause;
      x.event(safety_pause ? "alarm" : "operator", paused ? "paused" : "resumed");
    }
    if (sp.finished) break;
    if (!paused) {
      const auto before = sp.segment;
      // A guaranteed soak's timer runs only on a recent air reading.
      const double air = x.fresh.olderThanBound("chamber", t) ? kNaN : x.latest.air_c;
      sp = runner.advance(c_.tick_s, air);
      if (sp.segment != before) {
        x.event("segment",
                std::to_string(sp.segment) + " " + test.profile.segments[sp.segment].name);
      }
      x.runner_segment = sp.segment;
    }
    x.commandDisturbances(t - start);
    // write (a lost chamber gets no set points until it is back: they would fail, or land on a
    // controller whose readings nobody can check)
    if (!x.lost("chamber")) {
      if (auto r = in_.chamber->setTemperature(sp.temperature_c); !r) x.ok("chamber", r);
      if (in_.chamber->controlsPressure() && x.linkUp("chamber")) {
        if (auto r = in_.chamber->setPressure(sp.pressure_kpa); !r) x.ok("chamber", r);
      }
    }
    if (progress_ || observer_) {
      const auto p = x.progress(sp, runner, paused, t);
      if (progress_) progress_(p);
      if (observer_) observer_->progress(p);
    }
    if (observer_) {
      for (const auto& notice : observer_->takeNotices()) x.event("lab", notice);
    }
    rec_.commitIfDue();
    const double tick_end = x.t0 + start + static_cast<double>(tick + 1) * c_.tick_s;
    if (x.linkUp("payload")) x.serveFramesUntil(tick_end);
    clock_.sleepUntil(tick_end);
  }
  x.event("end", "profile complete");
  // A profile the bench could not follow was not the test the limits were written for.
  const double nominal = static_cast<double>(ticks) * c_.tick_s;
  const double stretch = nominal > 0.0 ? x.lag_s / nominal : 0.0;
  x.outcome.stretch = stretch;
  x.outcome.frames_lost_lagging = x.frames_lost_lagging;
  if (stretch > kMaxStretch || x.frames_lost_lagging > 0) {
    const std::string why =
        "invalid (overload): the bench fell behind its clock: the profile took " +
        Impl::fixed(100.0 * stretch, 1) + " % longer than it should (at most " +
        Impl::fixed(100.0 * kMaxStretch, 0) + " %), " + std::to_string(x.frames_lost_lagging) +
        " payload frame(s) lost while it lagged; run simulations in lockstep "
        "or at a lower --speed";
    x.event("fault", why);
    return abortSafely(RunState::kInvalid, why);
  }
  x.outcome.limits =
      campaign::evaluateLimits(c_.limits, test.profile, x.est_acc.result(), x.companionMetrics());
  bool pass = true;
  for (const auto& l : x.outcome.limits) {
    x.event("verdict",
            l.limit.describe() + ": " + std::to_string(l.value) + (l.passed ? " pass" : " FAIL"));
    pass = pass && l.passed;
  }
  // The verdict as judged now goes into the record: reports read it, they do not judge again.
  rec_.limits(x.run, limitRecords(x.outcome.limits));
  auto out = finish(pass ? RunState::kPassed : RunState::kFailed,
                    pass ? "all limits met" : "acceptance limits not met");
  out.limits = x.outcome.limits;
  return out;
}

}  // namespace tvac::bench
