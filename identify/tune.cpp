#include "identify/tune.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <stdexcept>

#include "estimator/registry.h"
#include "estimator/settings.h"

namespace tvac::estimator {
namespace {

/// The tuned gains of a settings object, by reference: the Kalman filter's from the settings
/// table (estimator/settings.h), the observer's G.
std::vector<double*> gains(EstimatorSettings& s, std::vector<std::string>& names,
                           std::vector<Range>& ranges) {
  names.clear();
  ranges.clear();
  if (estimatorKind(s.name).settings == SettingsKind::kKalman) {
    std::vector<double*> out;
    for (const auto& row : kalmanSettings()) {
      if (!row.tuned || !row.isNumber()) continue;
      if (std::any_of(row.tuned_while_positive.begin(), row.tuned_while_positive.end(),
                      [&](auto other) { return !(s.kalman.*other > 0.0); }))
        continue;
      names.emplace_back(row.key);
      ranges.push_back(row.range);
      out.push_back(&(s.kalman.*row.field));
    }
    return out;
  }
  // The observer: one gain for every node.
  if (s.gain_w_per_k_s.size() != 1) {
    throw std::invalid_argument("tuning the observer takes one gain for every node, not " +
                                std::to_string(s.gain_w_per_k_s.size()));
  }
  names = {"gain_w_per_k_s"};
  ranges = {kGainRange};
  return {&s.gain_w_per_k_s[0]};
}

}  // namespace

double tuningCost(const ThermalModel& model, const EstimatorSettings& settings,
                  const std::vector<IdentificationRun>& runs, double settle_s) {
  double total = 0.0;
  for (const auto& run : runs) {
    auto est = makeEstimator(settings, model, run.period_s);
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < run.node_c.size(); ++k) {
      const double e = est->step(run.heater_w[k], run.node_c[k], run.pressure_kpa[k]);
      if (static_cast<double>(k) * run.period_s < settle_s || !std::isfinite(run.t4_c[k])) continue;
      const double err = run.t4_c[k] - e;
      sum += err * err;
      ++n;
    }
    // A diverged estimate is a very bad, not an undefined, cost.
    const double rmse = n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
    total += std::isfinite(rmse) ? rmse : 1e6;
  }
  return runs.empty() ? 0.0 : total / static_cast<double>(runs.size());
}

TuneResult tuneEstimator(const ThermalModel& model, const EstimatorSettings& start,
                         const std::vector<IdentificationRun>& runs, const TuneOptions& options) {
  if (runs.empty()) throw std::invalid_argument("tuning needs at least one run");
  return tuneEstimatorWith(
      start,
      [&](const EstimatorSettings& s) { return tuningCost(model, s, runs, options.settle_s); },
      options);
}

TuneResult tuneEstimatorWith(const EstimatorSettings& start, const TuneCost& costOf,
                             const TuneOptions& options) {
  TuneResult out;
  EstimatorSettings work = start;
  std::vector<Range> ranges;
  const auto slots = gains(work, out.names, ranges);
  std::vector<double> x, lo, hi;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    const double g = *slots[i];
    if (!(g > 0.0)) {
      throw std::invalid_argument("a gain to tune must start above 0 (it is tuned in log space)");
    }
    if (!ranges[i].contains(g)) {
      throw std::invalid_argument(out.names[i] + " starts outside its range");
    }
    double floor = 0.0;
    for (const auto& [key, value] : options.floors)
      if (key == out.names[i]) floor = value;
    if (g < floor) {
      *slots[i] = floor;
      out.raised.push_back(out.names[i]);
    }
    out.start.push_back(*slots[i]);
    x.push_back(std::log10(*slots[i]));
    // Within the setting's own range too, so that the result is one a campaign accepts.
    lo.push_back(x.back() - options.bound_decades);
    hi.push_back(x.back() + options.bound_decades);
    if (ranges[i].min > 0.0) lo.back() = std::max(lo.back(), std::log10(ranges[i].min));
    if (floor > 0.0) lo.back() = std::max(lo.back(), std::log10(floor));
    hi.back() = std::min(hi.back(), std::log10(ranges[i].max));
  }
  out.settings = work;  // the start, raised to its floors
  out.start_cost_c = costOf(work);
  double best = out.start_cost_c;
  std::vector<double> best_x = x;
  auto cost = [&](const std::vector<double>& v) {
    for (std::size_t i = 0; i < slots.size(); ++i) *slots[i] = std::pow(10.0, v[i]);
    ++out.evaluations;
    const double j = costOf(work);
    if (j < best) {
      best = j;
      best_x = v;
    }
    return j;
  };
  const auto n = static_cast<unsigned>(x.size());
  nlopt::opt opt(n == 1 ? nlopt::LN_COBYLA : nlopt::LN_BOBYQA, n);  // BOBYQA needs n >= 2
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_maxeval(options.max_evaluations);
  opt.set_xtol_abs(1e-3);  // a thousandth of a decade
  opt.set_initial_step(0.5);
  using Fn = decltype(cost);
  opt.set_min_objective([](const std::vector<double>& v, std::vector<double>&,
                           void* data) { return (*static_cast<Fn*>(data))(v); },
                        &cost);
  double value = 0.0;
  try {
    opt.optimize(x, value);
  } catch (const nlopt::roundoff_limited&) {
    // The best point so far stands.
  }
  for (std::size_t i = 0; i < slots.size(); ++i) *slots[i] = std::pow(10.0, best_x[i]);
  out.settings = work;
  for (double* g : slots) out.value.push_back(*g);
  out.cost_c = best;
  return out;
}

}  // namespace tvac::estimator
