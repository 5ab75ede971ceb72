#pragma once
/// Min/max decimation for drawing (the "M4" scheme): per pixel column the first, smallest,
/// largest and last point, in time order. Drawn as a line it covers the same pixels as the full
/// series, and no extreme is lost. A gap in the data longer than `gap_s` breaks the line (a NaN
/// point). Used by the reports' plots and the GUI's charts; the data itself is never thinned.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace tvac::reports {

/// A decimated time series: a NaN value breaks the line.
struct Trace {
  std::vector<double> t, v;
};

/// Streaming: feed samples in time order, then finish().
class Decimator {
 public:
  Decimator(double t0, double t1, int columns, double gap_s)
      : t0_(t0), width_((t1 > t0 ? t1 - t0 : 1.0) / std::max(columns, 1)), gap_s_(gap_s) {}

  void add(double t, double v) {
    if (!std::isfinite(v)) return;
    if (have_last_ && t - last_t_ > gap_s_) {
      flush();
      out_.t.push_back(t);
      out_.v.push_back(std::numeric_limits<double>::quiet_NaN());
    }
    const long col = static_cast<long>(std::floor((t - t0_) / width_));
    if (!open_ || col != col_) {
      flush();
      open_ = true;
      col_ = col;
      first_ = min_ = max_ = last_ = {t, v};
    } else {
      if (v < min_.v) min_ = {t, v};
      if (v > max_.v) max_ = {t, v};
      last_ = {t, v};
    }
    have_last_ = true;
    last_t_ = t;
  }

  Trace finish() {
    flush();
    return std::move(out_);
  }

 private:
  struct Point {
    double t = 0.0, v = 0.0;
  };
  void flush() {
    if (!open_) return;
    open_ = false;
    Point pts[4] = {first_, min_, max_, last_};
    std::sort(pts + 1, pts + 3, [](const Point& a, const Point& b) { return a.t < b.t; });
    double prev_t = std::numeric_limits<double>::quiet_NaN();
    for (const auto& p : pts) {
      if (p.t == prev_t && !out_.v.empty() && out_.v.back() == p.v) continue;
      out_.t.push_back(p.t);
      out_.v.push_back(p.v);
      prev_t = p.t;
    }
  }

  double t0_, width_, gap_s_;
  bool open_ = false, have_last_ = false;
  long col_ = 0;
  double last_t_ = 0.0;
  Point first_, min_, max_, last_;
  Trace out_;
};

/// The samples of (t, v) with t in [t0, t1] decimated to `columns` columns. `t` sorted.
Trace decimate(const std::vector<double>& t, const std::vector<double>& v, double t0, double t1,
               int columns, double gap_s = std::numeric_limits<double>::infinity());

/// A min/max pyramid over a growing series, so that decimating any window costs about the
/// window's pixel columns, not its samples: level k holds, for each run of 2^k samples, the
/// index of its smallest and of its largest finite value. A query walks the coarsest level that
/// still has at least two runs per column and feeds those extremes, in time order, to a
/// Decimator. It keeps every extreme (a one-sample spike survives); a column's first and last
/// point come from the runs at its edges. Memory: two 32-bit indices per sample in all.
class DecimationIndex {
 public:
  void clear();
  /// Call after v[i] was appended, for i = 0, 1, 2, ... in order.
  void append(const std::vector<double>& v, std::size_t i);
  void rebuild(const std::vector<double>& v);
  std::size_t size() const { return size_; }
  Trace query(const std::vector<double>& t, const std::vector<double>& v, double t0, double t1,
              int columns, double gap_s = std::numeric_limits<double>::infinity()) const;

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  void merge(std::uint32_t& lo, std::uint32_t& hi, std::uint32_t i, const std::vector<double>& v);
  std::vector<std::vector<std::uint32_t>> min_, max_;  // [k - 1][bucket]
  std::size_t size_ = 0;
};

}  // namespace tvac::reports
