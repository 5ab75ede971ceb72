#include "estimator/envelope.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tvac::estimator {
namespace {

/// `v` held within [min_c, max_c] (a bound that is NaN: none; a NaN estimate stays NaN).
double edge(double v, double min_c, double max_c) {
  if (!std::isfinite(v)) return v;
  return std::clamp(v, std::isfinite(min_c) ? min_c : v, std::isfinite(max_c) ? max_c : v);
}

}  // namespace

std::size_t clampToEnvelope(std::vector<double>& t4_c, std::vector<double>* sd_c, double min_c,
                            double max_c) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < t4_c.size(); ++k) {
    const double v = t4_c[k], held = edge(v, min_c, max_c);
    if (!(held != v)) continue;  // within (or NaN)
    ++n;
    t4_c[k] = held;
    if (sd_c && k < sd_c->size()) (*sd_c)[k] = std::max((*sd_c)[k], std::abs(v - held));
  }
  return n;
}

Enveloped::Enveloped(std::unique_ptr<Estimator> inner, double min_c, double max_c)
    : inner_(std::move(inner)), min_c_(min_c), max_c_(max_c) {}

double Enveloped::bound(double t4_c) {
  if (!std::isfinite(t4_c)) return t4_c;  // nothing yet (a lagged estimator's first frames)
  const double reported = edge(t4_c, min_c_, max_c_);
  excess_c_ = std::abs(t4_c - reported);
  const bool outside = excess_c_ > 0.0;
  char buf[240];
  if (outside && !outside_) {
    std::snprintf(buf, sizeof buf,
                  "estimate %.1f °C is outside what the chamber can make (%.1f .. %.1f °C with "
                  "its margin): reported as %.1f °C, its band widened to the estimate, until it "
                  "returns",
                  t4_c, min_c_, max_c_, reported);
    flags_.push_back(buf);
  } else if (!outside && outside_) {
    std::snprintf(buf, sizeof buf, "estimate back within the chamber's range (%.1f °C)", t4_c);
    flags_.push_back(buf);
  }
  outside_ = outside;
  return reported;
}

double Enveloped::step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                       double pressure_kpa) {
  return bound(inner_->step(heater_w, node_c, pressure_kpa));
}

double Enveloped::stepAfter(double dt_s, double heater_w,
                            const Eigen::Ref<const Eigen::VectorXd>& node_c, double pressure_kpa) {
  return bound(inner_->stepAfter(dt_s, heater_w, node_c, pressure_kpa));
}

double Enveloped::sd() const {
  const double sd = inner_->sd();
  return excess_c_ > 0.0 && std::isfinite(sd) ? std::max(sd, excess_c_) : sd;
}

void Enveloped::reset() {
  inner_->reset();
  excess_c_ = 0.0;
  outside_ = false;
}

std::vector<std::string> Enveloped::takeFlags() {
  auto out = inner_->takeFlags();
  out.insert(out.end(), flags_.begin(), flags_.end());
  flags_.clear();
  return out;
}

const std::vector<Estimator::Lagged>& Enveloped::lagged() const {
  lagged_ = inner_->lagged();
  for (auto& d : lagged_) {
    const double reported = edge(d.t4_c, min_c_, max_c_);
    if (!(reported != d.t4_c)) continue;  // within (or NaN)
    d.sd_c = std::max(d.sd_c, std::abs(d.t4_c - reported));
    d.t4_c = reported;
  }
  return lagged_;
}

}  // namespace tvac::estimator
