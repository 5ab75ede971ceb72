#include "analysis/replay.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <limits>
#include <sstream>

#include "analysis/log_csv.h"
#include "common/input_error.h"
#include "estimator/kalman.h"
#include "estimator/registry.h"

namespace tvac::analysis {
namespace {

std::map<int, std::string> parseSegmentNames(const std::string& text) {
  // "0=ground;1=ascent;..."
  std::map<int, std::string> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ';')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) continue;
    int index = 0;
    const auto r = std::from_chars(item.data(), item.data() + eq, index);
    if (r.ec == std::errc()) out[index] = item.substr(eq + 1);
  }
  return out;
}

}  // namespace

std::string formatGain(const Eigen::VectorXd& gain) {
  std::string s;
  for (Eigen::Index i = 0; i < gain.size(); ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%g", i ? "," : "", gain[i]);
    s += buf;
  }
  return s;
}

Eigen::VectorXd parseGain(const std::string& text) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const auto comma = text.find(',', start);
    const auto item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    double v = 0.0;
    const auto r = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || r.ec != std::errc() || r.ptr != item.data() + item.size()) {
      throw std::invalid_argument("gain: '" + item + "' is not a number (give G or G0,G1,...)");
    }
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return Eigen::Map<Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

int rawNode(const estimator::ThermalModel& model) {
  for (int i = 0; i < model.size(); ++i) {
    if (model.nodeName(i) == "surface") return i;
  }
  return model.size() - 1;
}

SampleFeed::SampleFeed(int nodes, bool takes_missing)
    : takes_missing_(takes_missing),
      y_(Eigen::VectorXd::Constant(nodes, std::numeric_limits<double>::quiet_NaN())),
      held_(y_) {}

bool SampleFeed::take(const double* node_c, double heater_w) {
  bool any_missing = !std::isfinite(heater_w);
  if (std::isfinite(heater_w)) heater_w_ = heater_w;
  for (Eigen::Index i = 0; i < y_.size(); ++i) {
    if (std::isfinite(node_c[i])) {
      held_[i] = y_[i] = node_c[i];
    } else {
      any_missing = true;
      y_[i] = takes_missing_ ? std::numeric_limits<double>::quiet_NaN() : held_[i];
    }
  }
  return any_missing;
}

void SampleFeed::takeNothing() {
  y_ = takes_missing_
           ? Eigen::VectorXd::Constant(y_.size(), std::numeric_limits<double>::quiet_NaN())
           : held_;
}

namespace {

/// The series file of a replay (docs/formats.md, tvac-series/1): one row per scored sample.
class SeriesFile {
 public:
  SeriesFile(const std::string& path, const std::string& log_path,
             const estimator::EstimatorSettings& settings, const std::string& raw_node)
      : path_(path) {
    if (path.empty()) return;
    file_ = std::fopen(path.c_str(), "wb");
    if (!file_) {
      throw InputError(path, 0, "",
                       std::string("cannot create the series file: ") + std::strerror(errno));
    }
    std::fprintf(file_, "# tvac-series/1\n# log: %s\n# estimator: %s\n# gain_w_per_k_s: %s\n",
                 log_path.c_str(), settings.name.c_str(),
                 formatGain(settings.gain_w_per_k_s).c_str());
    // A lagged estimator's rows are the times its estimates are for; lag_s says how much later
    // each was given (its lag, or less for the last ones, given at the log's end).
    lagged_ = settings.name == estimator::kLaggedFilter;
    if (lagged_) std::fprintf(file_, "# lag_s: %g\n", settings.kalman.lag_s);
    std::fprintf(file_, "t_s,segment,T4_ref_c,%s_c,T4_est_c,sd_c%s\n", raw_node.c_str(),
                 lagged_ ? ",lag_s" : "");
  }
  ~SeriesFile() {
    if (file_) std::fclose(file_);
  }
  SeriesFile(const SeriesFile&) = delete;
  SeriesFile& operator=(const SeriesFile&) = delete;
  bool open() const { return file_ != nullptr; }
  void row(double t_s, int segment, double ref, double raw, double t4, double sd,
           double lag_s = 0.0) {
    if (!file_) return;
    if (lagged_) {
      std::fprintf(file_, "%.3f,%d,%.4f,%.4f,%.4f,%.4f,%.3f\n", t_s, segment, ref, raw, t4, sd,
                   lag_s);
    } else {
      std::fprintf(file_, "%.3f,%d,%.4f,%.4f,%.4f,%.4f\n", t_s, segment, ref, raw, t4, sd);
    }
  }
  void close() {
    if (!file_) return;
    const bool bad = std::ferror(file_) != 0;
    const int rc = std::fclose(file_);
    file_ = nullptr;
    if (bad || rc != 0) throw InputError(path_, 0, "", "writing the series failed");
  }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  bool lagged_ = false;
};

/// What the steps between rows say: their lengths' range, and the rows missing in gaps. A gap is
/// a step of 1.9 or more times the typical step both before and after it (the median of four),
/// so that neither jitter (a step up to 1.8 times the period at 40 %) nor a change of the period
/// (the steps after it are as long) is taken for one; each step is judged four steps late.
class StepWatch {
 public:
  void add(double dt, ReplayResult& r) {
    r.min_step_s = count_ == 0 ? dt : std::min(r.min_step_s, dt);
    r.max_step_s = std::max(r.max_step_s, dt);
    ++count_;
    window_[static_cast<std::size_t>(count_ % kWindow)] = dt;
    // The step kHalf back has its kHalf followers now.
    if (count_ > kHalf) judge(count_ - kHalf, r);
  }
  /// The last steps, with fewer followers.
  void finish(ReplayResult& r) {
    for (std::size_t k = count_ > kHalf ? count_ - kHalf + 1 : 1; k <= count_; ++k) judge(k, r);
  }

 private:
  static constexpr std::size_t kHalf = 4, kWindow = 2 * kHalf + 1;
  /// Step k is a gap when it is at least 1.9 times the longer of the typical steps (medians)
  /// before it and after it.
  void judge(std::size_t k, ReplayResult& r) const {
    const double before = median(k > kHalf ? k - kHalf : 1, k - 1);
    const double after = median(k + 1, std::min(count_, k + kHalf));
    const double typical = std::max(before, after);
    const double dt = window_[k % kWindow];
    if (typical > 0.0 && dt >= 1.9 * typical)
      r.missing_samples += static_cast<std::size_t>(std::lround(dt / typical)) - 1;
  }
  /// The median of steps [from, to] (0 for none).
  double median(std::size_t from, std::size_t to) const {
    if (from > to) return 0.0;
    std::array<double, kHalf> steps{};
    std::size_t n = 0;
    for (std::size_t j = from; j <= to; ++j) steps[n++] = window_[j % kWindow];
    std::nth_element(steps.begin(), steps.begin() + n / 2, steps.begin() + n);
    return steps[n / 2];
  }
  std::array<double, kWindow> window_{};
  std::size_t count_ = 0;  // steps seen; step k (from 1) is at window_[k % kWindow]
};

/// What the smoother keeps of a row to score it afterwards (not the row; the raw reading is in
/// its inputs): 24 bytes.
struct ToScore {
  double t_s, reference_c;
  int segment;
};

/// A log's whole-file checks, at its end: enough rows, every node measured at least once, the
/// metadata's period not contradicted by the rows.
void checkLog(const LogReader& reader, const ReplayResult& r, const std::vector<bool>& measured,
              const estimator::ThermalModel& model) {
  const auto& path = reader.path();
  if (r.samples < 2) {
    throw InputError(path, reader.line(), "",
                     "the log has one sample: replay needs at least two (the estimator's first "
                     "step is its second row)");
  }
  for (int i = 0; i < model.size(); ++i) {
    if (measured[static_cast<std::size_t>(i)]) continue;
    throw InputError(path, 0, "T" + std::to_string(i) + "_c",
                     "has no value in the whole log (every row empty or nan): " +
                         model.nodeName(i) + " was never measured");
  }
  const auto meta = reader.metadataPeriod();
  if (meta && !r.period_forced && !(*meta >= 0.75 * r.min_step_s && *meta <= 1.25 * r.max_step_s)) {
    char apart[64], buf[240];
    if (r.max_step_s - r.min_step_s <= 1e-3 * r.max_step_s)
      std::snprintf(apart, sizeof apart, "%.3g s", r.max_step_s);
    else
      std::snprintf(apart, sizeof apart, "%.3g-%.3g s", r.min_step_s, r.max_step_s);
    std::snprintf(buf, sizeof buf,
                  "says %g s, but the rows are %s apart: correct or delete the line (it is a "
                  "hint, checked against the rows' own times, which are used)",
                  *meta, apart);
    throw InputError(path, reader.metadataLine("sample_period_s"), "sample_period_s", buf);
  }
}

}  // namespace

ReplayResult replayLog(const std::string& log_path, const estimator::ThermalModel& model,
                       const ReplayOptions& options) {
  const int n = model.size();
  LogReader reader(log_path, n);
  ReplayResult result;
  result.log_path = log_path;
  const auto& meta = reader.metadata();
  result.test_name =
      meta.count("profile") ? meta.at("profile") : std::filesystem::path(log_path).stem().string();
  if (meta.count("segments")) result.segment_names = parseSegmentNames(meta.at("segments"));
  const int raw = rawNode(model);
  result.raw_node = model.nodeName(raw);
  SeriesFile series(options.series_path, log_path, options.estimator, result.raw_node);

  LogRow row;
  const auto head_bytes = reader.consumed();
  if (!reader.next(row)) throw InputError(log_path, reader.line(), "", "the log has no samples");
  const auto first_row_bytes = reader.consumed() - head_bytes;
  // The estimator's nominal period: forced, the metadata's hint, or the first step.
  LogRow first = row;
  bool have_second = false;
  result.period_forced = options.period_s > 0.0;
  double period = options.period_s;
  if (!(period > 0.0)) period = reader.metadataPeriod().value_or(0.0);
  if (!(period > 0.0)) {
    have_second = reader.next(row);
    period = have_second ? row.t_s - first.t_s : 1.0;
  }
  result.period_s = period;
  // An offline estimator (the fixed-interval smoother) needs the whole log: its inputs are kept,
  // packed, and the rows scored at the end.
  const bool smooth = !estimator::estimatorKind(options.estimator.name).live;
  const auto est = smooth ? nullptr : estimator::makeEstimator(options.estimator, model, period);
  estimator::FilterInputs inputs(n);
  std::vector<ToScore> kept;

  estimator::TestMetricsAccumulator raw_acc(options.settle_s), est_acc(options.settle_s);
  auto score = [&](double t_s, int segment, double ref, double raw_c, double t4, double sd,
                   double lag_s = 0.0) {
    // A row with no reference (or an estimate not yet there) scores nothing.
    if (!std::isfinite(ref)) return;
    if (std::isfinite(raw_c)) raw_acc.add(t_s, segment, ref, raw_c);
    if (std::isfinite(t4)) est_acc.add(t_s, segment, ref, t4);
    series.row(t_s, segment, ref, raw_c, t4, sd, lag_s);
  };
  const bool takes_missing = smooth || (est && est->takesMissingReadings());
  SampleFeed feed(n, takes_missing);
  std::vector<bool> measured(static_cast<std::size_t>(n), false);
  StepWatch steps;
  double t_prev = first.t_s;
  // A lagged estimator's rows wait for their estimates (each comes lag_s later, oldest first).
  const bool lagged = est && est->lagS() > 0.0;
  struct Waiting {
    double t_s, reference_c, raw_c;
    int segment;
  };
  std::deque<Waiting> waiting;
  auto scoreDue = [&](double now_s) {
    for (const auto& due : est->lagged()) {
      const Waiting& w = waiting.front();
      score(w.t_s, w.segment, w.reference_c, w.raw_c, due.t4_c, due.sd_c, now_s - w.t_s);
      waiting.pop_front();
    }
  };
  auto process = [&](const LogRow& r) {
    double dt = period;
    if (result.samples > 0) {
      if (!result.period_forced) dt = r.t_s - t_prev;
      steps.add(dt, result);
    }
    t_prev = r.t_s;
    for (int i = 0; i < n; ++i) {
      if (std::isfinite(r.node_c[static_cast<std::size_t>(i)]))
        measured[static_cast<std::size_t>(i)] = true;
    }
    if (feed.take(r.node_c.data(), r.heater_w)) ++result.missing_values;
    ++result.samples;
    if (smooth) {
      inputs.push(dt, feed.heater(), feed.nodes().data(), r.pressure_kpa);
      kept.push_back({r.t_s, r.reference_c, r.segment});
      return;
    }
    if (lagged) waiting.push_back({r.t_s, r.reference_c, r.node_c[raw], r.segment});
    const double t4 = est->stepAfter(dt, feed.heater(), feed.nodes(), r.pressure_kpa);
    if (lagged) {
      scoreDue(r.t_s);
    } else {
      score(r.t_s, r.segment, r.reference_c, r.node_c[raw], t4, est->sd());
    }
    for (auto& f : est->takeFlags()) result.events.emplace_back(r.t_s, std::move(f));
  };
  // The smoother keeps every row: room for the rest of the file at the first rows' length, so
  // that its vectors do not grow by copying (their peak would be half again the data).
  if (smooth) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(log_path, ec);
    if (!ec && first_row_bytes > 0 && size > reader.consumed()) {
      // Rows a little shorter than the first allowed for (a sign, a digit less); a log's later
      // rows are longer as a rule (their times have more digits).
      const auto rows = static_cast<std::size_t>(1.08 * static_cast<double>(size - head_bytes) /
                                                 static_cast<double>(first_row_bytes)) +
                        16;
      inputs.reserve(rows);
      kept.reserve(rows);
    }
  }
  process(first);
  if (have_second) process(row);
  forEachRow(reader, process);  // the parsing a batch ahead, on the other core
  if (lagged) {
    // The log's last lag_s seconds: each from the samples there are (as a bench at a test's end).
    est->finishLagged();
    scoreDue(t_prev);
  }
  steps.finish(result);
  result.repeated_rows = reader.repeatedRows();
  checkLog(reader, result, measured, model);
  if (smooth) {
    std::vector<estimator::SampleFlag> noticed;
    // The sd per sample only for the series that shows it (8 bytes a sample otherwise spent).
    std::vector<double> sd;
    // Its backward pass on both cores (the same numbers as on one).
    const auto t4 = estimator::smoothT4(model, options.estimator.kalman, period, inputs,
                                        series.open() ? &sd : nullptr, &noticed, 2);
    for (std::size_t i = 0; i < kept.size(); ++i)
      score(kept[i].t_s, kept[i].segment, kept[i].reference_c, inputs.nodeReadings(i)[raw], t4[i],
            i < sd.size() ? sd[i] : std::numeric_limits<double>::quiet_NaN());
    for (auto& f : noticed) result.events.emplace_back(kept[f.sample].t_s, std::move(f.text));
  }
  result.duration_s = t_prev - first.t_s;
  result.raw = raw_acc.result();
  result.estimate = est_acc.result();
  series.close();
  return result;
}

}  // namespace tvac::analysis
