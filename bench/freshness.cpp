#include "bench/freshness.h"

#include <algorithm>
#include <stdexcept>

namespace tvac::bench {

void Freshness::watch(const std::string& stream, double bound_s, double now_s, double real_s) {
  Stream s;
  s.bound_s = bound_s;
  s.last_s = now_s;
  s.last_real_s = real_s;
  s.order = static_cast<int>(streams_.size());
  if (auto it = streams_.find(stream); it != streams_.end()) s.order = it->second.order;
  streams_[stream] = s;
}

void Freshness::fresh(const std::string& stream, double t_s, double real_s) {
  auto& s = streams_.at(stream);
  s.last_s = std::max(s.last_s, t_s);
  s.last_real_s = std::max(s.last_real_s, real_s);
}

std::vector<Freshness::Change> Freshness::update(double now_s, double real_s) {
  std::vector<std::pair<int, Change>> changes;
  for (auto& [name, s] : streams_) {
    const bool stale = now_s - s.last_s > s.bound_s && real_s - s.last_real_s > s.bound_s;
    if (stale != s.stale) {
      s.stale = stale;
      changes.push_back({s.order, Change{name, stale, now_s - s.last_s}});
    }
  }
  std::sort(changes.begin(), changes.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Change> out;
  for (auto& c : changes) out.push_back(std::move(c.second));
  return out;
}

const Freshness::Stream& Freshness::at(const std::string& stream) const {
  const auto it = streams_.find(stream);
  if (it == streams_.end())
    throw std::logic_error("freshness: stream '" + stream + "' not watched");
  return it->second;
}

}  // namespace tvac::bench
