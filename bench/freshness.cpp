#include "bench/freshness.h"

#include <algorithm>
#include <stdexcept>

namespace tvac::bench {

void Freshness::watch(Role stream, double bound_s, double now_s, double real_s) {
  streams_[stream] = Stream{true, bound_s, now_s, real_s, false};
}

void Freshness::fresh(Role stream, double t_s, double real_s) {
  (void)at(stream);
  auto& s = streams_[stream];
  s.last_s = std::max(s.last_s, t_s);
  s.last_real_s = std::max(s.last_real_s, real_s);
}

std::vector<Freshness::Change> Freshness::update(double now_s, double real_s) {
  std::vector<Change> out;
  for (const Role role : kRoles) {
    auto& s = streams_[role];
    if (!s.watched) continue;
    const bool stale = now_s - s.last_s > s.bound_s && real_s - s.last_real_s > s.bound_s;
    if (stale != s.stale) {
      s.stale = stale;
      out.push_back(Change{role, stale, now_s - s.last_s});
    }
  }
  return out;
}

const Freshness::Stream& Freshness::at(Role stream) const {
  const auto& s = streams_[stream];
  if (!s.watched) throw std::logic_error("freshness: " + roleText(stream) + " is not watched");
  return s;
}

}  // namespace tvac::bench
