#include "analysis/replay.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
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

  std::FILE* series = nullptr;
  if (!options.series_path.empty()) {
    series = std::fopen(options.series_path.c_str(), "wb");
    if (!series) {
      throw InputError(options.series_path, 0, "",
                       std::string("cannot create the series file: ") + std::strerror(errno));
    }
    std::fprintf(series, "# tvac-series/1\n# log: %s\n# estimator: %s\n# gain_w_per_k_s: %s\n",
                 log_path.c_str(), options.estimator.name.c_str(),
                 formatGain(options.estimator.gain_w_per_k_s).c_str());
    std::fprintf(series, "t_s,segment,T4_ref_c,%s_c,T4_est_c\n", result.raw_node.c_str());
  }
  struct Closer {
    std::FILE*& f;
    ~Closer() {
      if (f) std::fclose(f);
    }
  } closer{series};

  estimator::TestMetricsAccumulator raw_acc(options.settle_s), est_acc(options.settle_s);
  LogRow first, second, row;
  if (!reader.next(first)) throw InputError(log_path, reader.line(), "", "the log has no samples");
  bool have_second = false;
  double period = 0.0;
  if (auto it = meta.find("sample_period_s"); it != meta.end()) {
    std::from_chars(it->second.data(), it->second.data() + it->second.size(), period);
  }
  if (!(period > 0.0)) {
    have_second = reader.next(second);
    period = have_second ? second.t_s - first.t_s : 1.0;
    if (!(period > 0.0)) {
      throw InputError(log_path, reader.line(), "t_s",
                       "time does not increase between the first two samples");
    }
  }
  // An offline estimator (the fixed-interval smoother) needs the whole log, so the rows are kept
  // and scored at the end (memory grows with the log, unlike the live estimators' flat replay).
  const bool smooth = !estimator::estimatorKind(options.estimator.name).live;
  const auto est = smooth ? nullptr : estimator::makeEstimator(options.estimator, model, period);
  std::vector<LogRow> kept;
  std::vector<estimator::FilterInput> inputs;
  result.period_s = period;

  const bool takes_missing = smooth || (est && est->takesMissingReadings());
  SampleFeed feed(n, takes_missing);
  double t_prev = first.t_s;
  auto score = [&](const LogRow& r, double t4) {
    // A row with no reference (or an estimate not yet there) scores nothing.
    if (!std::isfinite(r.reference_c)) return;
    if (std::isfinite(r.node_c[raw])) raw_acc.add(r.t_s, r.segment, r.reference_c, r.node_c[raw]);
    if (std::isfinite(t4)) est_acc.add(r.t_s, r.segment, r.reference_c, t4);
    if (series) {
      std::fprintf(series, "%.3f,%d,%.4f,%.4f,%.4f\n", r.t_s, r.segment, r.reference_c,
                   r.node_c[raw], t4);
    }
  };
  auto flags = [&](double t_s) {
    for (auto& f : est->takeFlags()) result.events.emplace_back(t_s, std::move(f));
  };
  auto process = [&](const LogRow& r) {
    long skipped = 0;
    if (result.samples > 0) {
      // Rows missing from the log (a gap of whole periods) are stepped through with nothing
      // measured, as the live bench steps through missed frames.
      const double dt = r.t_s - t_prev;
      const double periods = dt / period;
      const long whole = std::lround(periods);
      if (!(dt > 0.0) || whole < 1 || std::abs(periods - static_cast<double>(whole)) > 0.01 ||
          whole > 1000000) {
        throw InputError(log_path, reader.line(), "t_s",
                         "sample interval " + std::to_string(dt) + " s is not a whole number of " +
                             "the log's " + std::to_string(period) +
                             " s periods; the estimator needs evenly spaced samples");
      }
      skipped = whole - 1;
    }
    t_prev = r.t_s;
    if (skipped > 0) {
      result.missing_samples += static_cast<std::size_t>(skipped);
      feed.takeNothing();
      for (long k = 0; k < skipped; ++k) {
        const double t_gap = r.t_s - static_cast<double>(skipped - k) * period;
        if (smooth) {
          LogRow gap = r;
          gap.t_s = t_gap;
          gap.reference_c = std::numeric_limits<double>::quiet_NaN();
          kept.push_back(gap);
          inputs.push_back({feed.heater(), feed.nodes(), std::numeric_limits<double>::quiet_NaN()});
        } else {
          (void)est->step(feed.heater(), feed.nodes(), std::numeric_limits<double>::quiet_NaN());
          flags(t_gap);
        }
      }
    }
    if (feed.take(r.node_c.data(), r.heater_w)) ++result.missing_values;
    ++result.samples;
    if (smooth) {
      kept.push_back(r);
      inputs.push_back({feed.heater(), feed.nodes(), r.pressure_kpa});
      return;
    }
    score(r, est->step(feed.heater(), feed.nodes(), r.pressure_kpa));
    flags(r.t_s);
  };
  process(first);
  if (have_second) process(second);
  while (reader.next(row)) process(row);
  if (smooth) {
    std::vector<estimator::SampleFlag> noticed;
    const auto t4 =
        estimator::smoothT4(model, options.estimator.kalman, period, inputs, nullptr, &noticed);
    for (std::size_t i = 0; i < kept.size(); ++i) score(kept[i], t4[i]);
    for (auto& f : noticed) result.events.emplace_back(kept[f.sample].t_s, std::move(f.text));
  }

  result.duration_s = t_prev - first.t_s;
  result.raw = raw_acc.result();
  result.estimate = est_acc.result();
  if (series) {
    const bool bad = std::ferror(series) != 0;
    const int rc = std::fclose(series);
    series = nullptr;
    if (bad || rc != 0) throw InputError(options.series_path, 0, "", "writing the series failed");
  }
  return result;
}

}  // namespace tvac::analysis
