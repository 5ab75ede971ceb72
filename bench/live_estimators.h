#pragma once
/// The estimators of a live run: the primary ([estimator]) and its companions ([[companion]]),
/// each stepped on every payload frame by the time since the frame before (a gap of missed
/// frames is one long step, as replay takes it), each with its own metrics against the fresh
/// reference. Frames are put on the bench's time here (estimator::FrameClock): the payload's
/// stamps, their clock's drift against the bench fitted out; a step back is a restart.

#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "campaign/campaign.h"
#include "drivers/payload/protocol.h"
#include "estimator/estimator.h"
#include "estimator/frame_clock.h"
#include "estimator/metrics.h"
#include "estimator/sensor_offsets.h"

namespace tvac::bench {

class LiveEstimators {
 public:
  /// `opens_with_soak`: the test's profile starts with a soak, where the sensors' offsets are
  /// measured (with the campaign's [estimator] soak_offsets; estimator/sensor_offsets.h).
  LiveEstimators(const campaign::Campaign& c, bool opens_with_soak);

  /// Where a frame taken at bench time `t_s` falls on the payload's time base: frames missing
  /// since the last one (0: none), or -1 if the payload's clock went back (it restarted).
  long placeFrame(const drivers::payload::Frame& f, double t_s);
  /// Steps every estimator to this frame (placed first); returns the primary's estimate. What an
  /// estimator noticed is in flags() until the next call. The frame's bench time, segment and
  /// fresh reference reading (NaN: none) measure the opening soak: at its end its sensor
  /// offsets are taken off every estimator's readings, and flags() says what it told.
  double step(const drivers::payload::Frame& f, double pressure_kpa, double t_s, int segment,
              double reference_c);
  /// The payload clock's drift against the bench's (+0.01: 1 % fast), 0 until fitted.
  double payloadClockDrift() const { return clock_.drift(); }
  /// Every estimator's flags from the last step, the companions' prefixed "[label] ".
  const std::vector<std::string>& flags() const { return flags_; }
  /// Scores the last step's estimates against a fresh reference at bench time t_s.
  void score(double t_s, int segment, double reference_c, double raw_c);

  double primaryEstimate() const { return primary_.last; }
  /// Its standard deviation where the estimator gives one (NaN otherwise).
  double primarySd() const { return primary_.sd; }
  /// Each companion's latest estimate (label, value), in the campaign's order; a lagged
  /// companion (kalman-lag) is not among them: its estimates come later, in lateEstimates().
  std::vector<std::pair<std::string, double>> companionEstimates() const;
  /// A lagged companion's estimate of an earlier frame, due with the last step (or finish()).
  struct Late {
    std::string label;
    double t_s;  ///< the bench time of the frame it is for
    double estimate_c;
  };
  /// What came due with the last step, oldest first: each frame of a lagged companion gets one,
  /// in order, lag_s after it (scored then against that frame's reference).
  const std::vector<Late>& lateEstimates() const { return late_; }
  /// The test's end: the lagged companions' frames still waiting get theirs, from the frames
  /// there are (in lateEstimates()).
  void finish();
  estimator::TestMetrics raw() const { return raw_.result(); }
  estimator::TestMetrics primary() const { return primary_.acc.result(); }
  std::map<std::string, estimator::TestMetrics> companions() const;
  bool haveFrame() const { return have_frame_; }
  /// The latest frame's node readings.
  const Eigen::Vector4d& lastNodes() const { return last_y_; }

 private:
  struct Waiting {  // a frame a lagged companion has not given its estimate yet
    double t_s;
    int segment;
    double reference_c;
  };
  struct Running {
    std::string label;  // "" for the primary
    std::unique_ptr<estimator::Estimator> est;
    estimator::TestMetricsAccumulator acc;
    double last;
    double sd = std::numeric_limits<double>::quiet_NaN();
    std::deque<Waiting> waiting = {};  // a lagged one's frames without an estimate, oldest first
  };
  /// A lagged companion's due estimates into late_ and its metrics.
  void takeDue(Running& r);
  double stepOne(Running& r, const Eigen::Vector4d& y, double heater_w, double pressure_kpa,
                 const Waiting& frame);

  const estimator::ThermalModel& model_;  // the campaign's
  estimator::OpeningSoak soak_;
  Running primary_;
  std::vector<Running> companions_;
  estimator::TestMetricsAccumulator raw_;
  estimator::FrameClock clock_;
  estimator::FrameClock::Placed placed_;
  std::vector<std::string> flags_;
  std::vector<Late> late_;
  bool have_frame_ = false;
  Eigen::Vector4d last_y_ = Eigen::Vector4d::Zero();
};

}  // namespace tvac::bench
