#pragma once
/// An augmented-state Kalman filter for T4 (docs/estimator.md, "Kalman filter"): the atmosphere
/// temperature and its rate are states beside the payload's nodes,
///
///     x = [T_0 .. T_{N-1}, T4, r, b_1 .. b_M, eta]
///     dT_i/dt = (1/c_i) [ -sum_j L_ij T_j + f(p) g_i4 (T4 - T_i) + [i = h] eta u + b_i ] + w_i
///     dT4/dt = r,   dr/dt = -r / tau_r + w_r,   db_i/dt = w_b,   deta/dt = w_eta,
///
/// with the air conductances scaled by pressure, f(p) the model's AirLaw (an identified model
/// carries one; else (p / 101.325 kPa)^n with the settings' pressure_exponent), white
/// process noise on the nodes (heat the model does not know) and on the rate (how fast the air may
/// change its trend), heat biases b_i on chosen inner nodes (unknown heat, and the model's error in
/// the heater's response), the heater's efficiency eta (what it delivers of what it reports; a
/// heater that fails while still reporting its command drives eta, not T4), and the N node
/// temperatures measured with white noise. Readings far outside their predicted spread are gated
/// (left out, counted, reported). The exact
/// zero-order-hold discretisation (transition and process covariance by Van Loan) is recomputed
/// when f(p) moves by more than 0.2 %. The same model drives the fixed-interval
/// (Rauch-Tung-Striebel) smoother for replay (smoothT4).
///
/// With a manoeuvre rate noise set, the filter is an interacting multiple model (IMM, Blom and
/// Bar-Shalom): two such filters that differ only in q_r, "steady" (the air holds or ramps on)
/// and "manoeuvre" (a ramp starts or ends), mixed every sample by a Markov switch and weighted by
/// how well each predicted the readings. A quiet prior in soaks and steady ramps, a quick one at
/// the corners.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimator/estimator.h"
#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// Something the filter noticed at one sample (a smoother's detections, by sample index).
struct SampleFlag {
  std::size_t sample = 0;
  std::string text;
};

/// One sample as the filter and the smoother take it.
struct FilterInput {
  double heater_w = 0.0;
  Eigen::VectorXd node_c;
  double pressure_kpa = std::numeric_limits<double>::quiet_NaN();
};

class KalmanT4Estimator final : public Estimator {
 public:
  /// `name` is the registry row's (estimator/registry.h).
  KalmanT4Estimator(const ThermalModel& model, const KalmanSettings& settings, double period_s,
                    std::string name);

  double step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
              double pressure_kpa) override;
  void reset() override;
  std::string name() const override { return name_; }
  /// Detections (docs/estimator.md, section 6): a sensor whose reading stays exactly the same
  /// while the others move by more than 1 K (left out of the updates until it moves again); a
  /// heater whose node's heat bias cancels most of the reported power for 30 s; a heat bias above
  /// 0.5 W for 60 s (heat the model does not know). Each is said once when it starts and once
  /// when it ends.
  std::vector<std::string> takeFlags() override;
  bool takesMissingReadings() const override { return true; }

  const Eigen::VectorXd& state() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return p_; }
  /// The last update's innovation and its covariance (for consistency checks).
  const Eigen::VectorXd& innovation() const { return nu_; }
  const Eigen::MatrixXd& innovationCovariance() const { return s_; }

  /// The discrete model at pressure factor f: x[k+1] = phi x[k] + gamma u[k] + w, cov(w) = q[j]
  /// in mode j (steady first, then the manoeuvre if there is one).
  struct Discrete {
    double f = -1.0;
    Eigen::MatrixXd phi;
    Eigen::VectorXd gamma;
    std::vector<Eigen::MatrixXd> q;
  };
  const Discrete& discreteAt(double pressure_kpa);
  /// The measurement update alone (public for the smoother): returns false if y has no finite
  /// value.
  bool update(const Eigen::VectorXd& y);
  /// The transition over one period with `heater_w` reported: phi, with the heater's input
  /// through eta when the filter carries it (then the known input term is zero).
  Eigen::MatrixXd transition(const Discrete& d, double heater_w) const;
  /// The input term of the same step: gamma u without eta, 0 with it.
  Eigen::VectorXd inputTerm(const Discrete& d, double heater_w) const;
  /// Mixing (with two modes) and the time update of every mode.
  void predict(double heater_w, double pressure_kpa);
  /// One sample's readings after its prediction: the detections, then the update without the
  /// readings they leave out. The live step and the smoother's forward pass both take this.
  void measure(const Eigen::VectorXd& y, double heater_w);
  void initialise(const Eigen::VectorXd& y);
  bool initialised() const { return started_; }
  /// Readings left out by the gate since the start.
  std::size_t gatedReadings() const { return gated_total_; }
  /// The index of eta in the state, or -1 without it.
  int efficiencyIndex() const { return eta_; }
  /// Each mode's probability after the last update: {1} for the plain filter, {steady,
  /// manoeuvre} for the IMM.
  const std::vector<double>& modeProbabilities() const { return mu_; }

 private:
  std::string name_;
  ThermalModel model_;
  KalmanSettings settings_;
  AirLaw law_;  // the model's, else a power law with the settings' pressure exponent
  double period_s_;
  int n_;  // nodes
  int m_;  // states: nodes, T4, its rate, the biases, eta
  int eta_ = -1;
  Discrete discrete_;
  /// One Gaussian per mode; x_, p_ are their mixture (the estimate), nu_, s_ the innovation of
  /// the most probable mode.
  struct Mode {
    Eigen::VectorXd x;
    Eigen::MatrixXd p;
    Eigen::VectorXd nu;
    Eigen::MatrixXd s;
  };
  double updateMode(Mode& mode, const std::vector<int>& rows, const Eigen::VectorXd& y);
  void combine();
  std::vector<Mode> modes_;
  std::vector<double> mu_;
  double switch_probability_ = 0.0;  // per sample
  Eigen::VectorXd x_, nu_;
  Eigen::MatrixXd p_, s_, r_;
  double last_heater_ = 0.0, last_pressure_ = std::numeric_limits<double>::quiet_NaN();
  bool started_ = false;

  // Detection state.
  void detectStuck(const Eigen::VectorXd& y);
  void detectHeat(double heater_w);
  std::vector<std::string> flags_;
  Eigen::VectorXd last_y_;
  std::vector<Eigen::VectorXd> anchor_;  // per sensor: every reading when it last moved
  std::vector<int> same_count_;
  std::vector<bool> stuck_;
  int heater_low_ = 0, heater_ok_ = 0;
  bool heater_flagged_ = false;
  std::vector<int> gated_run_;   // per sensor: gated samples in a row
  std::vector<bool> gate_open_;  // per sensor: gate suspended until it agrees again
  std::size_t gated_total_ = 0;
  std::vector<int> bias_high_;
  std::vector<bool> bias_flagged_;
};

/// The fixed-interval smoother over a whole record: every sample's T4 given all samples (and,
/// if wanted, its standard deviation). Memory: the filtered state and covariance per sample.
/// The forward pass is the live filter's, detections included: a sensor it leaves out is left out
/// of the smoothed estimate too, and `flags` (if given) hears what it noticed, by sample.
std::vector<double> smoothT4(const ThermalModel& model, const KalmanSettings& settings,
                             double period_s, const std::vector<FilterInput>& samples,
                             std::vector<double>* sd_c = nullptr,
                             std::vector<SampleFlag>* flags = nullptr);

}  // namespace tvac::estimator
