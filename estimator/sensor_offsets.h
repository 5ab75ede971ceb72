#pragma once
/// Sensor offsets from a soak (docs/estimator.md, section 8.11). In a soak the payload sits in
/// air that holds one temperature long enough for every node to reach it, so each node's reading
/// minus the reference thermometer (less the heater's own warming, by the model) is that sensor's
/// offset. A few tenths of a kelvin matter: the filter reads the air from the nodes' differences,
/// and +-0.3 K on the four sensors cost the suite's flight about 5 K.

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "estimator/estimator.h"
#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// What a soak says about the sensors.
struct SoakOffsets {
  Eigen::VectorXd offset_c;  ///< each node's mean reading less its steady temperature, K
  Eigen::VectorXd sd_c;      ///< the offset's standard error, K (noise and kSoakSdK)
  /// What an estimator takes off the readings: each offset shrunk toward 0 by its own
  /// uncertainty, o max(0, 1 - (sd / o)^2) (an offset the soak cannot tell from its noise is
  /// not applied: taking noise off the readings would cost more than it gains).
  Eigen::VectorXd applied_c;
  std::size_t samples = 0;  ///< frames with a reference reading
  double span_s = 0.0;      ///< from the first to the last of them
  /// Why the soak tells nothing (empty: it does): too short, not steady, the heater at work.
  std::string problem;
  bool measured() const { return problem.empty(); }
  /// One line for the record's events and the operator: "sensor offsets from the soak (120 s,
  /// 120 frames): heater +0.30 +- 0.01 K, ...", or why there are none.
  std::string text(const ThermalModel& model) const;
};

/// Accumulates a soak's frames and tells the offsets. The soak's frames only: whoever feeds it
/// decides where the soak is (the profile's opening soak segment).
class SoakOffsetMeter {
 public:
  explicit SoakOffsetMeter(const ThermalModel& model, double pressure_exponent = 0.317);
  /// One frame: its time, the heater power, the node readings (NaN: not measured), the reference
  /// air temperature and the chamber pressure (NaN: unknown; the last known one is used).
  /// A frame without a reference reading is left out.
  void add(double t_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
           double reference_c, double pressure_kpa);
  SoakOffsets result() const;
  std::size_t frames() const { return count_; }

  /// A soak needs at least this many frames over at least this long.
  static constexpr std::size_t kMinFrames = 10;
  static constexpr double kMinSpanS = 30.0;
  /// A node whose offset drifts more than this over the soak (and more than four times the
  /// drift its noise alone would make) was not at the air's temperature yet, K.
  static constexpr double kMaxDriftK = 0.1;
  /// The heater's own warming of a node in the soak, by the model, beyond which an offset cannot
  /// be told from the model's error in it, K.
  static constexpr double kMaxHeaterRiseK = 0.5;
  /// What a soak cannot tell from an offset, K, added to each offset's noise (in quadrature): a
  /// payload and a chamber that are not quite at one temperature. The suite's 300 s radiosonde
  /// soak reads 0.01-0.03 K on every node with no offset at all, and the offsets shrunk by their
  /// noise alone moved unbiased flights by up to 0.28 K; with this, by 0.03 K at most.
  static constexpr double kSoakSdK = 0.03;

 private:
  ThermalModel model_;
  AirLaw law_;
  double last_pressure_kpa_ = AirLaw::kReferencePressureKpa;
  std::size_t count_ = 0;
  double t0_ = 0.0, t_last_ = 0.0;
  double heater_j_ = 0.0;          // the heater power summed over the frames taken, W
  double pressure_sum_kpa_ = 0.0;  // and the pressure
  // Per node: the frames taken, the sums of t, t^2, r, r^2 and t r (t from the first frame).
  struct Sums {
    std::size_t n = 0;
    double t = 0.0, tt = 0.0, r = 0.0, rr = 0.0, tr = 0.0;
  };
  std::vector<Sums> sums_;
};

/// A test's opening soak as the bench, its replay, the reports and the suite take it: while the
/// frames are in the profile's first segment, a soak, they feed the meter; the first frame after
/// it ends the soak, and what it told is taken off every estimator's readings from that frame on
/// (before they step on it; a smoother takes it over the whole run). Once per test; a profile
/// that opens with anything but a soak has none (a ramp's lag would read as an offset).
class OpeningSoak {
 public:
  OpeningSoak(const ThermalModel& model, double pressure_exponent, bool opens_with_soak);
  /// Before the frame is stepped: the soak's result at its first frame after the soak (once),
  /// else nothing. `reference_c` NaN: no fresh reference for this frame.
  std::optional<SoakOffsets> take(int segment, double t_s, double heater_w,
                                  const Eigen::Ref<const Eigen::VectorXd>& node_c,
                                  double reference_c, double pressure_kpa);
  /// Whether there is a soak to measure (the profile opens with one, the offsets asked for).
  bool active() const { return meter_.has_value(); }
  /// Whether the soak is still being measured (frames of segment 0 so far).
  bool measuring() const { return meter_.has_value() && !done_; }
  /// The result now (a run that ended in its soak), once; nothing after take() gave it.
  std::optional<SoakOffsets> finish();

 private:
  std::optional<SoakOffsetMeter> meter_;
  bool done_ = false;
};

/// Several soaks' offsets as one (each run's soak of a campaign): the measured ones weighted by
/// their noise (less kSoakSdK, which no number of soaks removes, added back at the end), the sd
/// widened by how much the soaks disagree beyond their noise (the Birge ratio, when above 1).
/// Not measured when none of them is (the problem lists each one's).
SoakOffsets combineSoakOffsets(const std::vector<SoakOffsets>& soaks);

/// The model's sensor offsets, or zeros when it has none.
Eigen::VectorXd sensorOffsets(const ThermalModel& model);

/// A model with `offsets` as its sensor offsets (the applied ones, with their sd).
ThermalModel withSensorOffsets(const ThermalModel& model, const SoakOffsets& offsets);

/// The estimator `inner` with sensor offsets taken off every reading before it sees them
/// (makeEstimator wraps every estimator it builds in one, with the model's offsets).
class OffsetCorrected final : public Estimator {
 public:
  OffsetCorrected(std::unique_ptr<Estimator> inner, Eigen::VectorXd offset_c);
  double step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
              double pressure_kpa) override;
  double stepAfter(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                   double pressure_kpa) override;
  double sd() const override { return inner_->sd(); }
  void reset() override;
  std::string name() const override { return inner_->name(); }
  std::vector<std::string> takeFlags() override { return inner_->takeFlags(); }
  bool takesMissingReadings() const override { return inner_->takesMissingReadings(); }
  double lagS() const override { return inner_->lagS(); }
  const std::vector<Lagged>& lagged() const override { return inner_->lagged(); }
  void finishLagged() override { inner_->finishLagged(); }
  void setSensorOffsets(const Eigen::VectorXd& offset_c) override;
  void awaitSensorOffsets() override;
  const Eigen::VectorXd& sensorOffsets() const { return offset_c_; }

  /// setSensorOffsets() with the offsets it has already (a soak that told nothing): the frames
  /// kept are let go, nothing runs again.
  /// The most frames awaitSensorOffsets() keeps (a day-long soak at 50 Hz would be 4 million):
  /// beyond them the offsets are taken from setSensorOffsets() on only.
  static constexpr std::size_t kMaxKeptFrames = 100000;

 private:
  const Eigen::VectorXd& corrected(const Eigen::Ref<const Eigen::VectorXd>& node_c);
  void keep(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
            double pressure_kpa);
  std::unique_ptr<Estimator> inner_;
  Eigen::VectorXd offset_c_;
  bool any_ = false;
  Eigen::VectorXd buffer_;
  // awaitSensorOffsets(): each frame since (dt NaN: step()), heater, pressure, then its readings.
  bool keeping_ = false, overflowed_ = false;
  std::vector<double> kept_;
};

}  // namespace tvac::estimator
