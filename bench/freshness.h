#pragma once
/// Freshness as a first-class fact (docs/campaign.md, "Freshness"): for each instrument stream,
/// the bench time of its last good, new reading, and whether that is older than the stream's
/// staleness bound. Whatever the reason a stream has no fresh reading (silence, bad frames,
/// device errors, repeated old readings), it is stale once the bound has passed; a stale stream
/// is lost (reconnected, ridden out, then the run aborts) and its value is used by nothing that
/// judges (safety limits, guaranteed soaks, metrics). Pure: times come in as arguments.
///
/// Whether a stream is lost (stale(): reconnect, ride out, abort; safety limits act) is judged
/// on two clocks: its last fresh reading is older than the bound in bench time *and* in real
/// time. At speed 1 (a real chamber) the two agree. On an accelerated simulation the
/// instruments' latencies (a reply timeout, a slow commit) are real time and must not count
/// speed-fold; a stalled instrument is still found, after the bound in real seconds. Whether a
/// value is recent enough to be used as data (olderThanBound(): a sample's reference, a soak's
/// air) is a question about the physics, judged in bench time alone.

#include <vector>

#include "bench/roles.h"

namespace tvac::bench {

class Freshness {
 public:
  /// A stream that became stale, or fresh again.
  struct Change {
    Role stream = Role::kChamber;
    bool stale = false;
    double age_s = 0.0;  ///< since the last fresh reading, when the change was seen
  };

  /// Starts watching `stream` with staleness bound `bound_s`, as fresh at `now_s` (bench time)
  /// and `real_s` (real time).
  void watch(Role stream, double bound_s, double now_s, double real_s);
  /// A good, new reading of `stream` taken at bench time `t_s`, real time `real_s`.
  void fresh(Role stream, double t_s, double real_s);
  /// The streams whose state changed since the last call, in role order.
  std::vector<Change> update(double now_s, double real_s);

  /// As of the last update().
  bool stale(Role stream) const { return at(stream).stale; }
  /// The last fresh reading is older than the bound in bench time at `t_s`.
  bool olderThanBound(Role stream, double t_s) const {
    const auto& s = at(stream);
    return t_s - s.last_s > s.bound_s;
  }
  double last(Role stream) const { return at(stream).last_s; }
  double age(Role stream, double now_s) const { return now_s - last(stream); }
  double bound(Role stream) const { return at(stream).bound_s; }

 private:
  struct Stream {
    bool watched = false;
    double bound_s = 0.0;
    double last_s = 0.0;
    double last_real_s = 0.0;
    bool stale = false;
  };
  /// Throws std::logic_error for a stream that is not watched (a bug, not an input).
  const Stream& at(Role stream) const;
  PerRole<Stream> streams_;
};

}  // namespace tvac::bench
