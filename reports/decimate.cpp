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

}  // namespace tvac::reports
