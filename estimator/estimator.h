#pragma once
/// The interface every live T4 estimator implements, and the factory that builds one by name
/// from the registry (estimator/registry.h: the paper's observer with either reading of eq. 20,
/// the augmented-state Kalman filter, and its smoother, which needs the whole record).

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "estimator/disturbance_observer.h"
#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// The Kalman filter's and smoother's noise model (estimator/kalman.h). The defaults were tuned
/// (tvac-bench tune) on the offline twin's Test I and III at the bench's 1 s period with the
/// model 20 % off, and checked on Test II and other seeds (docs/estimator.md, section 6).
struct KalmanSettings {
  double node_noise_k2_per_s = 4e-7;   ///< q_i: spectral density of w_i, K²/s
  double rate_noise_k2_per_s3 = 1e-9;  ///< q_r: spectral density of w_r, K²/s³ (steady)
  double sensor_noise_c = 0.1;         ///< standard deviation of a node reading
  double pressure_exponent = 0.317;    ///< n of f(p); 0: constant conductances
  double t4_initial_sd_c = 20.0;       ///< prior on T4 at the first sample (it starts at T_surface)
  double rate_initial_sd_c_per_s = 0.05;
  /// Nodes that carry a slowly varying heat bias b_i (W) of their own: heat the model does not
  /// know (electronics switching on, a heater that delivers less than it reports) and the model's
  /// own error in those nodes' heater response. Default: the heater and the mainboard (the inner
  /// nodes; the enclosed air and the surface are left to tell T4).
  std::vector<int> bias_nodes = {0, 1};
  double bias_noise_w2_per_s = 9e-4;  ///< q_b: spectral density of each bias's random walk
  /// Two ways the air may move (an interacting multiple model, docs/estimator.md): steadily, with
  /// rate_noise_k2_per_s3, or in a manoeuvre (a ramp starting or ending), with this rate noise.
  /// 0: one model only (the plain filter).
  double manoeuvre_rate_noise_k2_per_s3 = 1.2e-3;
  /// How often the air switches between the two, per second (either way).
  double mode_switch_per_s = 7e-4;
  /// How long the air keeps a trend the readings no longer confirm, s: the rate state relaxes to
  /// zero with this time constant (dr/dt = -r / tau + w_r, a Singer model). Air in a chamber or
  /// on a flight ramps for minutes and then holds; a rate that never relaxes (0: off) carries a
  /// ramp past its end until the slow readings object, the overshoot at every corner. Off by
  /// default: it helps at corners and holds (the suite's mean 0.3 K better for the nominal, the
  /// oracle and the calibrated filter) but costs the nominal filter bounds (|MEAN|, t63) and makes
  /// a long slow ramp lag, also through a gap (docs/estimator.md, section 8.6).
  double rate_decay_s = 0.0;
  /// The same for the manoeuvre mode alone (two modes): its rate relaxes with this time
  /// constant, the steady mode's with rate_decay_s; 0: as rate_decay_s. A steady trend holds
  /// and a manoeuvre ends: the corner's overshoot halves and a long ramp is followed as before
  /// (on the suite, chosen on seeds 4-9: never worse than a manoeuvre that holds its rate by
  /// more than 4 %, the mean 0.87x; docs/estimator.md, section 8.9).
  double manoeuvre_rate_decay_s = 30.0;
  /// The heater's efficiency eta (heat delivered = eta * reported power) as a state, a random walk
  /// with this spectral density, 1/s; starts at 1 +- 0.1. A heater that fails while its command is
  /// still reported drives eta to 0 instead of the estimate. 0 (the default): off; the heat bias
  /// on the heater node takes a failing heater's missing heat (the suite measured no gain from
  /// both, docs/estimator.md section 8).
  double heater_efficiency_noise_per_s = 0.0;
  /// A reading whose innovation is more than this many standard deviations off is left out of the
  /// update (gated), counted and reported; after 2 gated samples in a row it is taken again
  /// (a garbled frame is one sample; a sensor that stays off is telling the filter something).
  /// 0: no gate.
  double gate_sd = 6.0;
  /// The fixed-lag smoother ("kalman-lag"): how far behind its estimates run, s. Each sample's
  /// estimate is given once every sample up to this much later has been taken (a smoother over
  /// the window then), so it is for the frame's time minus about this much. Only kalman-lag
  /// reads it.
  double lag_s = 60.0;
};

/// Settings that select and tune an estimator; the defaults are the ones simulation favoured
/// (ESTIMATOR.md).
struct EstimatorSettings {
  std::string name = "physical";  ///< a row of the registry (estimator/registry.h)
  /// Observer gain G, W/(K s): one value for every node, or one per node.
  Eigen::VectorXd gain_w_per_k_s = Eigen::VectorXd::Constant(1, 0.05);
  InitialState initial = InitialState::kFirstMeasurement;
  KalmanSettings kalman;  ///< for "kalman"
  /// Each test's sensor offsets measured in its opening soak against the reference and taken off
  /// the readings from the soak's end on (estimator/sensor_offsets.h, OpeningSoak): the bench, its
  /// replay, the reports and the suite. A campaign's [estimator] says it for every estimator.
  bool soak_offsets = true;
  /// The physical envelope, °C (NaN: none): no estimate beyond it is reported (estimator/
  /// envelope.h). A campaign sets it to its chamber's range and kEnvelopeMarginK, the suite to
  /// each profile's.
  double envelope_min_c = std::numeric_limits<double>::quiet_NaN();
  double envelope_max_c = std::numeric_limits<double>::quiet_NaN();
};

class Estimator {
 public:
  virtual ~Estimator() = default;

  /// One sample, a period (the one the estimator was built for) after the one before: the
  /// heater power (held until the next sample), the node temperatures (°C) and the chamber
  /// pressure (kPa; NaN when unknown). Returns the T4 estimate for this sample, °C.
  virtual double step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                      double pressure_kpa) = 0;
  /// The same, `dt_s` (> 0) after the sample before, whatever the period: the models are
  /// continuous in time, so a jittered or a changing frame period, or a gap, is only a step of
  /// another length (the first sample's dt is ignored).
  virtual double stepAfter(double dt_s, double heater_w,
                           const Eigen::Ref<const Eigen::VectorXd>& node_c,
                           double pressure_kpa) = 0;
  /// The standard deviation of the last estimate, K, where the estimator knows it (the Kalman
  /// family); NaN otherwise.
  virtual double sd() const { return std::numeric_limits<double>::quiet_NaN(); }

  /// Forgets every sample; the next step() starts over.
  virtual void reset() = 0;

  virtual std::string name() const = 0;

  /// What the estimator noticed about the payload since the last call (a sensor that sticks, a
  /// heater that does not deliver, heat the model does not know): one line each, for the record's
  /// events. Most estimators notice nothing.
  virtual std::vector<std::string> takeFlags() { return {}; }

  /// Whether step() takes NaN node readings as "not measured" (a frame that never came): the
  /// Kalman filter predicts through them. Others are given the last measurement again.
  virtual bool takesMissingReadings() const { return false; }

  /// A lagged estimator (the fixed-lag smoother): its estimate of a sample comes later than the
  /// sample, once the samples up to lagS() after it are in. After each step, lagged() lists the
  /// estimates that became due with it, oldest first, each `back` samples before the one just
  /// taken (every sample gets exactly one, in order); step()'s own return value is the newest of
  /// them (NaN when none came due). finishLagged() makes every sample still waiting due (the end
  /// of a record: each from the samples there are). Other estimators: lagS() 0, nothing listed.
  struct Lagged {
    std::size_t back = 0;  ///< samples before the latest
    double t4_c = 0.0, sd_c = 0.0;
  };
  virtual double lagS() const { return 0.0; }
  virtual const std::vector<Lagged>& lagged() const {
    static const std::vector<Lagged> kNone;
    return kNone;
  }
  virtual void finishLagged() {}

  /// Sensor offsets, °C per node (a reading is its node's temperature plus its offset), taken
  /// off every reading from the next step on, in place of the model's (a soak measured them
  /// anew; estimator/sensor_offsets.h). Every estimator makeEstimator builds takes them; others
  /// throw std::logic_error.
  virtual void setSensorOffsets(const Eigen::VectorXd& offset_c);
  /// From now on the frames are kept until setSensorOffsets(), which then starts the estimator
  /// over and runs them again with the offsets taken off, so that its estimates from then on
  /// are the ones it would have given knowing the offsets from these frames' start (a soak
  /// measuring them: the estimates it gave meanwhile stay as they were). A lagged estimator (its
  /// estimates of those frames already given or waiting) takes the offsets from then on only.
  virtual void awaitSensorOffsets();
};

/// Builds the named live estimator for `model` at a sample period (estimator/registry.cpp),
/// taking the model's sensor offsets off the readings (setSensorOffsets replaces them). Throws
/// std::invalid_argument for an unknown or offline name (listing the live ones) or bad settings.
std::unique_ptr<Estimator> makeEstimator(const EstimatorSettings& settings,
                                         const ThermalModel& model, double period_s);

}  // namespace tvac::estimator
