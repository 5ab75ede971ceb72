#include "reports/decimate.h"

namespace tvac::reports {

Trace decimate(const std::vector<double>& t, const std::vector<double>& v, double t0, double t1,
               int columns, double gap_s) {
  const auto first = std::lower_bound(t.begin(), t.end(), t0);
  const auto last = std::upper_bound(first, t.end(), t1);
  Decimator d(t0, t1, columns, gap_s);
  // One sample either side, so a line runs to the edges of the window.
  auto begin = first == t.begin() ? first : first - 1;
  auto end = last == t.end() ? last : last + 1;
  for (auto it = begin; it != end; ++it) {
    const auto i = static_cast<std::size_t>(it - t.begin());
    d.add(t[i], v[i]);
  }
  return d.finish();
}

void DecimationIndex::clear() {
  min_.clear();
  max_.clear();
  size_ = 0;
}

void DecimationIndex::rebuild(const std::vector<double>& v) {
  clear();
  for (std::size_t i = 0; i < v.size(); ++i) append(v, i);
}

void DecimationIndex::merge(std::uint32_t& lo, std::uint32_t& hi, std::uint32_t i,
                            const std::vector<double>& v) {
  if (i == kNone || !std::isfinite(v[i])) return;
  if (lo == kNone || v[i] < v[lo]) lo = i;
  if (hi == kNone || v[i] > v[hi]) hi = i;
}

void DecimationIndex::append(const std::vector<double>& v, std::size_t i) {
  size_ = i + 1;
  const auto idx = static_cast<std::uint32_t>(i);
  for (std::size_t k = 1;; ++k) {
    const std::size_t width = std::size_t{1} << k;
    if (k > min_.size()) {
      if (i + 1 < width) break;
      // A new level: its first run [0, width) from the two runs of the level below.
      std::uint32_t lo = kNone, hi = kNone;
      if (k == 1) {
        merge(lo, hi, 0, v);
        merge(lo, hi, 1, v);
      } else {
        for (std::size_t b = 0; b < 2; ++b) {
          merge(lo, hi, min_[k - 2][b], v);
          merge(lo, hi, max_[k - 2][b], v);
        }
      }
      min_.push_back({lo});
      max_.push_back({hi});
      continue;
    }
    auto& lo = min_[k - 1];
    auto& hi = max_[k - 1];
    const std::size_t b = i >> k;
    if (b == lo.size()) {
      lo.push_back(kNone);
      hi.push_back(kNone);
    }
    merge(lo[b], hi[b], idx, v);
  }
}

Trace DecimationIndex::query(const std::vector<double>& t, const std::vector<double>& v, double t0,
                             double t1, int columns, double gap_s) const {
  const std::size_t n = std::min({t.size(), v.size(), size_});
  auto first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.begin() + n, t0) - t.begin());
  auto last =
      static_cast<std::size_t>(std::upper_bound(t.begin() + first, t.begin() + n, t1) - t.begin());
  if (first > 0) --first;  // one sample either side: the line runs to the edges
  if (last < n) ++last;
  Decimator d(t0, t1, columns, gap_s);
  const std::size_t per_column = (last - first) / static_cast<std::size_t>(std::max(columns, 1));
  std::size_t k = 0;
  while (k < min_.size() && (std::size_t{4} << k) <= per_column) ++k;
  if (k == 0) {
    for (std::size_t i = first; i < last; ++i) d.add(t[i], v[i]);
    return d.finish();
  }
  // Raw samples up to the first whole run, whole runs, raw samples after the last whole run:
  // a run straddling the window's edge would bring an extreme from outside it.
  const std::size_t width = std::size_t{1} << k;
  const std::size_t b0 = (first + width - 1) >> k, b1 = last >> k;  // whole runs [b0, b1)
  for (std::size_t i = first; i < std::min(last, b0 << k); ++i) d.add(t[i], v[i]);
  const auto& lo = min_[k - 1];
  const auto& hi = max_[k - 1];
  for (std::size_t b = b0; b < b1 && b < lo.size(); ++b) {
    const std::uint32_t a = std::min(lo[b], hi[b]), c = std::max(lo[b], hi[b]);
    if (a != kNone) d.add(t[a], v[a]);
    if (c != kNone && c != a) d.add(t[c], v[c]);
  }
  for (std::size_t i = std::max(first, b1 << k); i < last; ++i) d.add(t[i], v[i]);
  return d.finish();
}

}  // namespace tvac::reports
