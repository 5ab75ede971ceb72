#pragma once
/// The estimators of a live run: the primary ([estimator]) and its companions ([[companion]]),
/// each stepped on every payload frame by the time since the frame before (a gap of missed
/// frames is one long step, as replay takes it), each with its own metrics against the fresh
/// reference. Frames are put on the bench's time here (estimator::FrameClock): the payload's
/// stamps, their clock's drift against the bench fitted out; a step back is a restart.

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
  /// Each companion's latest estimate (label, value), in the campaign's order.
  std::vector<std::pair<std::string, double>> companionEstimates() const;
  estimator::TestMetrics raw() const { return raw_.result(); }
  estimator::TestMetrics primary() const { return primary_.acc.result(); }
  std::map<std::string, estimator::TestMetrics> companions() const;
  bool haveFrame() const { return have_frame_; }
  /// The latest frame's node readings.
  const Eigen::Vector4d& lastNodes() const { return last_y_; }

 private:
  struct Running {
    std::string label;  // "" for the primary
    std::unique_ptr<estimator::Estimator> est;
    estimator::TestMetricsAccumulator acc;
    double last;
    double sd = std::numeric_limits<double>::quiet_NaN();
  };
  double stepOne(Running& r, const Eigen::Vector4d& y, double heater_w, double pressure_kpa);

  const estimator::ThermalModel& model_;  // the campaign's
  estimator::OpeningSoak soak_;
  Running primary_;
  std::vector<Running> companions_;
  estimator::TestMetricsAccumulator raw_;
  estimator::FrameClock clock_;
  estimator::FrameClock::Placed placed_;
  std::vector<std::string> flags_;
  bool have_frame_ = false;
  Eigen::Vector4d last_y_ = Eigen::Vector4d::Zero();
};

}  // namespace tvac::bench
