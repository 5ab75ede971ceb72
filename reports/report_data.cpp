#include "reports/report_data.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_set>

#include "analysis/record_io.h"
#include "campaign/campaign.h"
#include "common/check.h"
#include "common/input_error.h"
#include "common/toml_reader.h"
#include "estimator/envelope.h"
#include "estimator/frame_clock.h"
#include "estimator/io/model_file.h"
#include "estimator/kalman.h"
#include "estimator/registry.h"
#include "estimator/sensor_offsets.h"
#include "profiles/profile_file.h"
#include "record/reader.h"
#include "reports/decimate.h"

namespace tvac::reports {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The recorded values equal the recomputed ones, metric by metric (those both know).
bool sameMetrics(const estimator::ErrorMetrics& computed,
                 const std::map<std::string, double>& recorded) {
  auto same = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  for (const auto& def : estimator::metricTable()) {
    const auto it = recorded.find(std::string(def.name));
    if (it != recorded.end() && !same(def.value(computed), it->second)) return false;
  }
  return true;
}

/// The bench a campaign text names in [lab] bench ("" if none, or if the text does not parse).
std::string benchOf(const std::string& campaign_text) {
  try {
    const auto doc = toml::Document::fromString(campaign_text, "campaign");
    const auto lab = doc.root().optionalTable("lab");
    return lab ? lab->optionalString("bench").value_or("") : std::string();
  } catch (const std::exception&) {
    return {};
  }
}

struct RunRow {
  RunHeader header;
  std::string config_text, model_text, profile_text;
};

RunRow readRun(const record::RunRecord& rec, const std::string& path) {
  RunRow r;
  auto& h = r.header;
  h.record = path;
  h.run_id = rec.run.id;
  h.run_uuid = rec.run.uuid;
  h.bench = benchOf(rec.config_text);
  h.test_index = rec.run.test_index;
  h.test_name = rec.run.profile;
  h.profile_spec = rec.run.profile_spec;
  h.state = rec.run.state;
  h.reason = rec.run.reason;
  h.started_utc = rec.run.started_utc;
  h.ended_utc = rec.run.ended_utc;
  h.counts = rec.counts;
  r.config_text = rec.config_text;
  r.model_text = rec.model_text;
  h.software_version = rec.software_version;
  r.profile_text = rec.profile_text;
  h.campaign = rec.campaign.name;
  h.operator_name = rec.campaign.operator_name;
  h.payload_serial = rec.campaign.payload_serial;
  h.chamber = rec.campaign.chamber;
  h.notes = rec.campaign.notes;
  h.config_sha256 = sha256Hex(r.config_text);
  h.model_sha256 = sha256Hex(r.model_text);
  h.profile_sha256 = r.profile_text.empty() ? "" : sha256Hex(r.profile_text);
  return r;
}

/// What the run ran with, as the report needs it: read from the record's resolved settings
/// (schema 7: what was live, exactly), or, in a record from before them, from the campaign text
/// it kept (parsed with its recorded model and profile: the files it names may be gone).
struct RunContext {
  int tests = 0;
  std::string model_name;
  double settle_s = 300.0;
  estimator::EstimatorSettings estimator;
  std::vector<campaign::Companion> companions;
  std::vector<campaign::AcceptanceLimit> limits;
  std::optional<profiles::Profile> profile;
  estimator::ThermalModel model = estimator::ThermalModel::paperTable3();
};

RunContext fromCampaign(const RunRow& r) {
  campaign::RecordedTexts kept;
  kept.model_text = r.model_text;
  if (!r.profile_text.empty()) kept.test_profiles[r.header.test_index] = r.profile_text;
  const std::string where = r.header.record + " (run " + std::to_string(r.header.run_id) + ")";
  campaign::Campaign c;
  try {
    c = campaign::parseCampaign(r.config_text, where, &kept);
  } catch (const InputError& e) {
    throw InputError(r.header.record, 0, "runs.config_text",
                     "the campaign recorded with run " + std::to_string(r.header.run_id) +
                         " no longer reads: " + e.what());
  }
  RunContext x{static_cast<int>(c.tests.size()),
               c.model.name,
               c.settle_s,
               c.estimator,
               c.companions,
               c.limits,
               std::nullopt,
               c.model.model};
  if (r.header.test_index >= 0 && r.header.test_index < x.tests)
    x.profile = c.tests[static_cast<std::size_t>(r.header.test_index)].profile;
  return x;
}

RunContext runContext(const RunRow& r, const record::RunRecord& rec) {
  if (rec.settings_text.empty()) return fromCampaign(r);
  const std::string where = r.header.record + " (run " + std::to_string(r.header.run_id) + ")";
  const auto s = campaign::parseRunSettings(rec.settings_text, where + " runs.settings_text");
  RunContext x;
  x.tests = s.tests;
  x.model_name = s.model_name;
  x.settle_s = s.settle_s;
  x.estimator = s.estimator;  // with the envelope its estimators had (the settings' [chamber])
  x.companions = s.companions;
  x.limits = s.limits;
  x.model = estimator::parseModelFile(rec.model_text, where + " runs.model_text").model;
  if (!rec.profile_text.empty())
    x.profile = profiles::parseProfile(rec.profile_text, r.header.profile_spec);
  return x;
}

Verdict judge(const std::string& state, const std::vector<campaign::LimitResult>& limits,
              std::string& reason) {
  if (state == "invalid") {
    reason =
        "the run cannot be judged: invalid (overload: the bench could not keep up with its "
        "clock)";
    return Verdict::kIncomplete;
  }
  if (state != "passed" && state != "failed") {
    reason = "the run did not finish (" + state + ")";
    return Verdict::kIncomplete;
  }
  int failed = 0;
  for (const auto& l : limits) failed += l.passed ? 0 : 1;
  if (failed > 0) {
    reason = std::to_string(failed) + " of " + std::to_string(limits.size()) +
             " acceptance limits failed";
    return Verdict::kFail;
  }
  reason = limits.empty() ? "the campaign sets no acceptance limits"
                          : "all " + std::to_string(limits.size()) + " acceptance limits met";
  return Verdict::kPass;
}

/// The smoother's forward pass on a thread of its own while the report reads the record: the
/// samples go over in chunks, the thread pushes them into the smoother as they come, and
/// finish() runs the backward pass once the last chunk is through. The same numbers as
/// smoothT4 over the same inputs (KalmanSmoother); the forward pass costs the report nothing but
/// the other core.
class BackgroundSmoother {
 public:
  BackgroundSmoother(const estimator::ThermalModel& model, const estimator::KalmanSettings& kalman,
                     std::size_t expected)
      : model_(model), kalman_(kalman), expected_(expected), chunk_(model.size()) {}
  ~BackgroundSmoother() { stop(); }
  BackgroundSmoother(const BackgroundSmoother&) = delete;
  BackgroundSmoother& operator=(const BackgroundSmoother&) = delete;

  /// One sample; `period_s` the step of a sample whose dt is not positive, once known (> 0):
  /// the thread starts with it, unless `hold` (the opening soak is still measuring the sensors'
  /// offsets, which the smoother takes over the whole run).
  void push(double dt_s, double heater_w, const double* node_c, double pressure_kpa,
            double period_s, bool hold) {
    chunk_.push(dt_s, heater_w, node_c, pressure_kpa);
    if (!hold && chunk_.size() >= kChunk && period_s > 0.0) send(period_s);
  }

  /// The model the smoother runs on (with the soak's sensor offsets), before it starts.
  void setModel(const estimator::ThermalModel& model) {
    TVAC_CHECK(!worker_.joinable(), "the smoother's model is set before it starts");
    model_ = model;
  }

  /// Every sample's smoothed T4, after the backward pass.
  std::vector<double> finish(double period_s) {
    if (chunk_.size() > 0 || !worker_.joinable()) send(period_s > 0.0 ? period_s : 1.0);
    stop();
    if (error_) std::rethrow_exception(error_);
    return smoother_->finish(nullptr, nullptr, 2);  // the backward pass on both cores
  }

 private:
  static constexpr std::size_t kChunk = 4096;

  void send(double period_s) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(chunk_));
    }
    chunk_ = estimator::FilterInputs(model_.size());
    if (!worker_.joinable()) {
      smoother_.emplace(model_, kalman_, period_s, expected_);
      worker_ = std::thread([this] { run(); });
    }
    ready_.notify_one();
  }

  void run() {
    try {
      for (;;) {
        estimator::FilterInputs in(0);
        {
          std::unique_lock<std::mutex> lock(mutex_);
          ready_.wait(lock, [&] { return !queue_.empty() || done_; });
          if (queue_.empty()) return;  // done, and nothing left
          in = std::move(queue_.front());
          queue_.pop_front();
        }
        for (std::size_t k = 0; k < in.size(); ++k)
          smoother_->push(in.dt(k), in.heater(k), in.nodeReadings(k).data(), in.pressure(k));
      }
    } catch (...) {
      error_ = std::current_exception();
    }
  }

  void stop() {
    if (!worker_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    ready_.notify_one();
    worker_.join();
  }

  estimator::ThermalModel model_;
  estimator::KalmanSettings kalman_;
  std::size_t expected_;
  estimator::FilterInputs chunk_;
  std::optional<estimator::KalmanSmoother> smoother_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<estimator::FilterInputs> queue_;
  bool done_ = false;
  std::exception_ptr error_;
  std::thread worker_;
};

/// The registry's estimators a report re-computes (estimator/registry.h, ReportMode), fed in
/// the report's one pass over the run's samples: one that did not run live streamed as it would
/// have run live (analysis::RunReplay), scored as it goes; the offline ones (the smoother) over
/// the whole run afterwards, from its packed inputs, on the model and the Kalman settings of the
/// live filter (if one ran). Memory: the packed inputs and what scoring needs, per sample.
class Recomputed {
 public:
  Recomputed(const RunContext& c, std::size_t samples)
      : c_(c),
        soak_(c.model, c.estimator.kalman.pressure_exponent,
              c.estimator.soak_offsets && c.model.size() == 4 && opensWithSoak(c)) {
    std::vector<const estimator::EstimatorSettings*> live = {&c.estimator};
    for (const auto& k : c.companions) live.push_back(&k.settings);
    for (const auto* s : live) {
      if (estimator::estimatorKind(s->name).settings == estimator::SettingsKind::kKalman) {
        kalman_ = s->kalman;
        break;
      }
    }
    for (const auto& kind : estimator::estimatorKinds()) {
      if (kind.report == estimator::ReportMode::kNone) continue;
      const bool ran_live = std::any_of(live.begin(), live.end(),
                                        [&](const auto* s) { return s->name == kind.name; });
      if (ran_live) continue;
      if (kind.report == estimator::ReportMode::kReplay) {
        auto settings = c.estimator;
        settings.name = std::string(kind.name);
        settings.kalman = kalman_;
        auto entry = std::make_unique<Replayed>(std::string(kind.name), c.settle_s);
        auto* acc = &entry->acc;
        entry->replay = std::make_unique<analysis::RunReplay>(
            c.model, settings,
            [acc](std::size_t, double e, const record::Sample& x) {
              if (std::isfinite(x.reference_c)) acc->add(x.t_s, x.segment, x.reference_c, e);
            },
            opensWithSoak(c));
        replayed_.push_back(std::move(entry));
      } else {
        offline_.push_back(std::string(kind.name));
      }
    }
    if (!offline_.empty()) {
      kept_.reserve(samples);
      for (std::size_t i = 0; i < offline_.size(); ++i)
        smoothers_.push_back(std::make_unique<BackgroundSmoother>(c.model, kalman_, samples));
    }
  }

  void take(const record::Sample& x) {
    for (auto& r : replayed_) r->replay->take(x);
    if (offline_.empty()) return;
    // The smoother's steps as the live filter's: the payload's stamps on the bench's time.
    const auto placed = clock_.place(x.payload_t_ms, x.t_s);
    if (placed.dt_s > 0.0 && first_dt_ <= 0.0) first_dt_ = placed.dt_s;
    const Eigen::Map<const Eigen::Vector4d> y(x.node_c);
    soaked(soak_.take(x.segment, x.t_s, x.heater_w, y, x.reference_c, x.pressure_kpa));
    for (auto& smoother : smoothers_)
      smoother->push(placed.dt_s, x.heater_w, x.node_c, x.pressure_kpa, first_dt_,
                     soak_.measuring());
    kept_.push_back({x.t_s, x.segment, x.reference_c});
  }

  void finish(TestReport& r) {
    std::string note;
    for (auto& e : replayed_) {
      e->replay->finish();
      const auto m = e->acc.result();
      r.comparison.push_back({e->name, "replay", m.whole, m.settled});
      note += std::string(note.empty() ? "" : " ") + "Replay: " + e->name +
              " streamed over the recorded samples as it would have run live.";
    }
    if (!smoothers_.empty()) soaked(soak_.finish());  // a run that ended in its soak
    for (std::size_t i = 0; i < offline_.size(); ++i) {
      const auto& name = offline_[i];
      auto estimate = smoothers_[i]->finish(first_dt_);
      estimator::clampToEnvelope(estimate, nullptr, c_.estimator.envelope_min_c,
                                 c_.estimator.envelope_max_c);
      estimator::TestMetricsAccumulator acc(c_.settle_s);
      for (std::size_t k = 0; k < kept_.size() && k < estimate.size(); ++k) {
        if (std::isfinite(kept_[k].reference_c))
          acc.add(kept_[k].t_s, kept_[k].segment, kept_[k].reference_c, estimate[k]);
      }
      const auto m = acc.result();
      r.comparison.push_back({name, "offline", m.whole, m.settled});
      note += std::string(note.empty() ? "" : " ") + "Offline: " + name +
              ", which uses every sample of the run for each estimate; a live estimate cannot "
              "match it.";
    }
    r.comparison_note = note;
  }

 private:
  struct Replayed {
    Replayed(std::string n, double settle_s) : name(std::move(n)), acc(settle_s) {}
    std::string name;
    estimator::TestMetricsAccumulator acc;
    std::unique_ptr<analysis::RunReplay> replay;
  };
  struct ToScore {
    double t_s;
    int segment;
    double reference_c;
  };
  static bool opensWithSoak(const RunContext& c) {
    return c.profile && !c.profile->segments.empty() &&
           c.profile->segments.front().kind == profiles::SegmentKind::kSoak;
  }
  /// The smoothers take the opening soak's offsets over the whole run (they start after it).
  void soaked(const std::optional<estimator::SoakOffsets>& told) {
    if (!told || !told->measured()) return;
    const auto model = estimator::withSensorOffsets(c_.model, *told);
    for (auto& smoother : smoothers_) smoother->setModel(model);
  }

  const RunContext& c_;
  estimator::OpeningSoak soak_;
  estimator::KalmanSettings kalman_;
  std::vector<std::unique_ptr<Replayed>> replayed_;
  std::vector<std::string> offline_;
  std::vector<std::unique_ptr<BackgroundSmoother>> smoothers_;  // one per offline_
  std::vector<ToScore> kept_;
  estimator::FrameClock clock_{1.0};
  double first_dt_ = 0.0;
};

}  // namespace

const char* verdictName(Verdict v) {
  switch (v) {
    case Verdict::kPass:
      return "pass";
    case Verdict::kFail:
      return "fail";
    case Verdict::kIncomplete:
      return "incomplete";
  }
  return "?";
}

std::string sha256Hex(const std::string& text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("SHA-256 failed (OpenSSL)");
  }
  std::string hex;
  char byte[3];
  for (unsigned int i = 0; i < length; ++i) {
    std::snprintf(byte, sizeof byte, "%02x", digest[i]);
    hex += byte;
  }
  return hex;
}

namespace {

/// The metrics of a report, accumulated as the live run did (the same accumulators, fed in the
/// same order: the same numbers), the live estimate's, the raw T3's and each companion's.
struct Accumulated {
  estimator::TestMetrics raw, estimate;
  std::map<std::string, estimator::TestMetrics> companions;
};

/// Streams the run's samples once into the plots' series, the scatter and the metrics.
Accumulated streamSamples(const record::RecordReader& db, std::int64_t run_id, const RunContext& c,
                          const ReportOptions& options, TestReport& r, Recomputed* recomputed) {
  const double mean_period =
      r.samples > 1 ? (r.last_t_s - r.first_t_s) / static_cast<double>(r.samples - 1) : 1.0;
  const double gap_s = std::max(10.0 * mean_period, 1e-9);
  auto decimator = [&] { return Decimator(r.first_t_s, r.last_t_s, options.plot_columns, gap_s); };
  Decimator ref = decimator(), raw = decimator(), est = decimator(), pressure = decimator(),
            err_raw = decimator(), err_est = decimator(), heater = decimator();
  std::vector<Decimator> nodes(4, decimator());

  estimator::TestMetricsAccumulator raw_acc(c.settle_s), est_acc(c.settle_s);
  // The companions' estimates, one per sample in sample order (schema 4 on).
  const auto companions = db.companionEstimates(run_id);
  std::map<std::string, estimator::TestMetricsAccumulator> companion_acc;
  for (const auto& [label, values] : companions)
    companion_acc.emplace(label, estimator::TestMetricsAccumulator(c.settle_s));
  std::size_t sample_index = 0;
  std::unordered_set<std::int64_t> cells;
  const double cell = options.scatter_cell_c > 0.0 ? options.scatter_cell_c : 0.125;
  r.scatter_cell_c = cell;
  db.forEachSample(run_id, [&](const record::Sample& x) {
    if (recomputed) recomputed->take(x);
    const double t = x.t_s;
    const int segment = x.segment;
    const std::size_t k = sample_index++;
    for (int i = 0; i < 4; ++i) nodes[static_cast<std::size_t>(i)].add(t, x.node_c[i]);
    const double t3 = x.node_c[3], reference = x.reference_c, estimate = x.estimate_c;
    heater.add(t, x.heater_w);
    pressure.add(t, x.pressure_kpa);
    raw.add(t, t3);
    est.add(t, estimate);
    if (std::isnan(reference)) return;
    ++r.with_reference;
    ref.add(t, reference);
    err_raw.add(t, reference - t3);
    err_est.add(t, reference - estimate);
    raw_acc.add(t, segment, reference, t3);
    est_acc.add(t, segment, reference, estimate);
    for (auto& [label, acc] : companion_acc) {
      const auto& values = companions.at(label);
      // The live run scored a companion's estimate only where it was a number.
      if (k < values.size() && values[k].first == t && std::isfinite(values[k].second))
        acc.add(t, segment, reference, values[k].second);
    }
    if (std::isfinite(estimate)) {
      const auto ix = static_cast<std::int64_t>(std::floor(reference / cell));
      const auto iy = static_cast<std::int64_t>(std::floor(estimate / cell));
      if (cells.insert(ix * 1'000'003 + iy).second) r.scatter.push_back({reference, estimate});
    }
  });
  r.reference = ref.finish();
  r.raw_t3 = raw.finish();
  r.estimate = est.finish();
  r.pressure = pressure.finish();
  r.error_raw = err_raw.finish();
  r.error_estimate = err_est.finish();
  r.heater = heater.finish();
  for (std::size_t i = 0; i < 4; ++i) r.nodes[i] = nodes[i].finish();
  Accumulated out{raw_acc.result(), est_acc.result(), {}};
  for (const auto& [label, acc] : companion_acc) out.companions[label] = acc.result();
  return out;
}

/// The report's metric sets and segments; every set by its record key ("whole/raw",
/// "segment:ascent/estimate", "settled/estimate:LABEL"), to hold against the recorded rows.
std::map<std::string, estimator::ErrorMetrics> setMetrics(const Accumulated& m,
                                                          const profiles::Profile* profile,
                                                          TestReport& r) {
  r.raw_whole = m.raw.whole;
  r.estimate_whole = m.estimate.whole;
  r.raw_settled = m.raw.settled;
  r.estimate_settled = m.estimate.settled;
  std::map<std::string, estimator::ErrorMetrics> computed = {
      {"whole/raw", m.raw.whole},
      {"whole/estimate", m.estimate.whole},
      {"settled/raw", m.raw.settled},
      {"settled/estimate", m.estimate.settled}};
  for (const auto& [label, t] : m.companions) {
    computed["whole/estimate:" + label] = t.whole;
    computed["settled/estimate:" + label] = t.settled;
  }
  for (const auto& [index, e] : m.estimate.per_segment) {
    SegmentMetrics s;
    s.index = index;
    s.name = profile && index >= 0 && index < static_cast<int>(profile->segments.size())
                 ? profile->segments[static_cast<std::size_t>(index)].name
                 : "segment " + std::to_string(index + 1);
    s.estimate = e;
    s.raw = m.raw.per_segment.at(index);
    computed["segment:" + s.name + "/raw"] = s.raw;
    computed["segment:" + s.name + "/estimate"] = s.estimate;
    r.segments.push_back(s);
  }
  return computed;
}

/// The limits as the run judged them when it closed (schema 3 on).
std::vector<campaign::LimitResult> recordedLimits(const record::RunRecord& rec,
                                                  const RunContext& c) {
  std::vector<campaign::LimitResult> out;
  for (std::size_t i = 0; i < rec.limits.size(); ++i) {
    const auto& l = rec.limits[i];
    campaign::LimitResult lr;
    // The estimator a limit judged: the run's limit at the same position.
    if (i < c.limits.size() && c.limits[i].metric == l.metric)
      lr.limit.estimator = c.limits[i].estimator;
    lr.limit.metric = l.metric;
    lr.limit.scope = l.scope;
    lr.limit.segment = l.segment;
    lr.limit.min = l.min;
    lr.limit.max = l.max;
    lr.value = l.value;
    lr.passed = l.passed;
    out.push_back(lr);
  }
  return out;
}

/// The metrics the live run wrote against this recomputation: "equal", "differ" or "absent".
std::string recordedMetricsAgree(const record::RunRecord& rec,
                                 const std::map<std::string, estimator::ErrorMetrics>& computed) {
  std::size_t rows = 0, equal = 0;
  for (const auto& m : rec.metrics) {
    ++rows;
    auto it = computed.find(m.scope + "/" + m.series);
    if (it != computed.end() && sameMetrics(it->second, m.values)) ++equal;
  }
  return rows == 0 ? "absent" : (equal == rows ? "equal" : "differ");
}

}  // namespace

TestReport loadTestReport(const std::string& db_path, std::int64_t run_id,
                          const ReportOptions& options) {
  const record::RecordReader db(db_path);
  auto parts = record::RecordReader::header();
  parts.events = parts.metrics = parts.limits = true;  // the samples are streamed below
  const auto rec = db.run(run_id, parts);
  const RunRow row = readRun(rec, db_path);
  const RunContext c = runContext(row, rec);
  TestReport r;
  r.header = row.header;
  r.header.test_count = c.tests;
  r.header.estimator = c.estimator;
  r.header.model_name = c.model_name;
  r.header.settle_s = c.settle_s;
  const profiles::Profile* profile = c.profile ? &*c.profile : nullptr;
  r.samples = static_cast<std::size_t>(rec.run.samples);
  r.first_t_s = rec.run.first_t_s;
  r.last_t_s = rec.run.last_t_s;

  // One pass over the samples: the report's own numbers and the estimators it re-computes.
  std::optional<Recomputed> recomputed;
  if (options.compare_estimators && r.samples > 1) recomputed.emplace(c, r.samples);
  const auto m = streamSamples(db, run_id, c, options, r, recomputed ? &*recomputed : nullptr);
  const auto computed = setMetrics(m, profile, r);
  // The verdict as the run judged it when it closed (schema 3 on); a record from before that
  // kept none, and its limits are judged again here from the recorded campaign.
  if (rec.limits_recorded) {
    r.limits_source = "recorded";
    r.limits = recordedLimits(rec, c);
  } else if (profile) {
    r.limits_source = "judged again";
    r.limits = campaign::evaluateLimits(c.limits, *profile, m.estimate, m.companions);
  }
  r.verdict = judge(r.header.state, r.limits, r.verdict_reason);
  r.recorded_metrics = recordedMetricsAgree(rec, computed);
  for (const auto& e : rec.events) r.events.push_back({e.t_s, e.kind, e.message});

  r.comparison.push_back({c.estimator.name, "live", r.estimate_whole, r.estimate_settled});
  // The companions, as they ran live beside it (recorded per sample).
  for (const auto& [label, t] : m.companions)
    r.comparison.push_back({label, "live", t.whole, t.settled});
  if (recomputed) recomputed->finish(r);
  return r;
}

std::vector<std::int64_t> latestRunPerTest(const std::string& db_path) {
  return record::RecordReader(db_path).latestRunPerTest();
}

CampaignSummary loadCampaignSummary(const std::string& db_path) {
  CampaignSummary s;
  const auto runs = latestRunPerTest(db_path);
  if (runs.empty()) {
    throw InputError(db_path, 0, "runs", "the record holds no runs yet: nothing to summarise");
  }
  std::vector<estimator::ErrorMetrics> raw, est;
  bool all_pass = true;
  for (const auto id : runs) {
    // The summary reads only whole-test numbers; no plot series are needed.
    ReportOptions summary_only;
    summary_only.compare_estimators = false;
    summary_only.plot_columns = 1;
    summary_only.scatter_cell_c = 1e9;
    const TestReport t = loadTestReport(db_path, id, summary_only);
    SummaryColumn col;
    col.run_id = id;
    col.test_index = t.header.test_index;
    col.test_name = t.header.test_name;
    col.state = t.header.state;
    col.verdict = t.verdict;
    col.raw = t.raw_whole;
    col.estimate = t.estimate_whole;
    raw.push_back(col.raw);
    est.push_back(col.estimate);
    all_pass = all_pass && t.verdict == Verdict::kPass;
    s.header = t.header;  // the campaign fields; the test fields are the last run's
    s.tests_in_campaign = t.header.test_count;
    s.tests.push_back(col);
  }
  s.raw_average = estimator::averageOverTests(raw);
  s.estimate_average = estimator::averageOverTests(est);
  const bool complete = static_cast<int>(s.tests.size()) == s.tests_in_campaign;
  s.verdict = !complete ? Verdict::kIncomplete : (all_pass ? Verdict::kPass : Verdict::kFail);
  for (const auto& col : s.tests) {
    if (col.verdict == Verdict::kIncomplete) s.verdict = Verdict::kIncomplete;
  }
  if (s.verdict == Verdict::kIncomplete) {
    bool any_fail = false;
    for (const auto& col : s.tests) any_fail = any_fail || col.verdict == Verdict::kFail;
    if (any_fail) s.verdict = Verdict::kFail;  // a failed test fails the campaign regardless
  }
  return s;
}

}  // namespace tvac::reports
