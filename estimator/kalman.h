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
/// (left out, counted, reported).
///
/// The model is continuous in time: each step is discretised exactly for its own length (zero-
/// order hold of the heater, process covariance by Van Loan, one matrix exponential per model),
/// so samples need not be evenly spaced. The discrete models are cached by step length (to the
/// microsecond) and by f(p) on a grid of 0.2 % (the model at the grid point nearest the
/// pressure's factor: within 0.1 % of it), so a run that revisits its pressures or its step
/// lengths builds each model once. The same model drives the fixed-interval
/// (Rauch-Tung-Striebel) smoother (smoothT4), in memory that grows like the square root of the
/// record beside its packed inputs.
///
/// With a manoeuvre rate noise set, the filter is an interacting multiple model (IMM, Blom and
/// Bar-Shalom): two such filters that differ only in q_r, "steady" (the air holds or ramps on)
/// and "manoeuvre" (a ramp starts or ends), mixed every sample by a Markov switch and weighted by
/// how well each predicted the readings. A quiet prior in soaks and steady ramps, a quick one at
/// the corners.
///
/// Arithmetic: the four-node payload (8 states, 9 with eta) runs on fixed-size matrices, a
/// model of up to 12 states on bounded ones (neither allocates per step), a larger one on
/// dynamic ones. The measurement update uses that H selects nodes (S = P[rows, rows] + R,
/// L L^T = S, G = P[:, rows] L^-T, P -= G G^T); the time update that the transition's lower-left
/// block is zero. A sensor that stays off its prediction past the gate is taken again as where
/// its node now is (the node let go of its correlations), in the filter and in the smoother.

#include <Eigen/Core>
#include <limits>
#include <memory>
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

/// Samples as the smoother takes them, packed (no copy of a log row): per sample the step from
/// the sample before (s; ignored for the first), the heater power reported there, the pressure
/// (NaN: unknown) and the node readings (NaN: not measured).
class FilterInputs {
 public:
  explicit FilterInputs(int nodes) : n_(nodes) {}
  void push(double dt_s, double heater_w, const double* node_c, double pressure_kpa);
  void reserve(std::size_t samples) { data_.reserve(samples * stride()); }
  std::size_t size() const { return data_.size() / stride(); }
  int nodes() const { return n_; }
  double dt(std::size_t k) const { return data_[k * stride()]; }
  double heater(std::size_t k) const { return data_[k * stride() + 1]; }
  double pressure(std::size_t k) const { return data_[k * stride() + 2]; }
  Eigen::Map<const Eigen::VectorXd> nodeReadings(std::size_t k) const {
    return Eigen::Map<const Eigen::VectorXd>(data_.data() + k * stride() + 3, n_);
  }

 private:
  std::size_t stride() const { return static_cast<std::size_t>(n_) + 3; }
  int n_;
  std::vector<double> data_;
};

class KalmanT4Estimator final : public Estimator {
 public:
  /// `name` is the registry row's (estimator/registry.h); `period_s` the step of step(). With
  /// `lag_s` > 0 it is the fixed-lag smoother: the same filter, and a window of the samples of
  /// the last lag_s seconds over which each sample is smoothed once its window is full
  /// (Estimator::lagged(); step() returns the newest estimate that came due, NaN before).
  KalmanT4Estimator(const ThermalModel& model, const KalmanSettings& settings, double period_s,
                    std::string name, double lag_s = 0.0);
  ~KalmanT4Estimator() override;
  KalmanT4Estimator(const KalmanT4Estimator& other);
  KalmanT4Estimator& operator=(const KalmanT4Estimator& other);

  double step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
              double pressure_kpa) override;
  double stepAfter(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                   double pressure_kpa) override;
  double sd() const override;
  void reset() override;
  std::string name() const override { return name_; }
  /// Detections (docs/estimator.md, section 6): a sensor whose reading stays exactly the same
  /// while the others move by more than 1 K (left out of the updates until it moves again); a
  /// heater whose node's heat bias cancels most of the reported power for 30 s; a heat bias above
  /// 0.5 W for 60 s (heat the model does not know). Each is said once when it starts and once
  /// when it ends.
  std::vector<std::string> takeFlags() override;
  bool takesMissingReadings() const override { return true; }
  double lagS() const override { return lag_s_; }
  const std::vector<Lagged>& lagged() const override;
  void finishLagged() override;

  /// The estimate (the modes' mixture) and its covariance; the last update's innovation and its
  /// covariance (of the most probable mode; for consistency checks).
  Eigen::VectorXd state() const;
  Eigen::MatrixXd covariance() const;
  Eigen::VectorXd innovation() const;
  Eigen::MatrixXd innovationCovariance() const;

  /// The discrete model of one step: x[k+1] = phi x[k] + gamma u[k] + w, cov(w) = q[j] in mode j
  /// (steady first, then the manoeuvre if there is one), at the pressure's factor f.
  struct Discrete {
    double f = -1.0, dt_s = 0.0;
    Eigen::MatrixXd phi;
    Eigen::VectorXd gamma;
    std::vector<Eigen::MatrixXd> q;
  };
  /// The model of a step of the filter's period (or of `dt_s`) at that pressure, as the filter
  /// uses it.
  Discrete discreteAt(double pressure_kpa) const;
  Discrete discreteAt(double pressure_kpa, double dt_s) const;
  /// The transition of one step with `heater_w` reported: phi, with the heater's input through
  /// eta when the filter carries it (then the known input term is zero).
  Eigen::MatrixXd transition(const Discrete& d, double heater_w) const;
  /// The input term of the same step: gamma u without eta, 0 with it.
  Eigen::VectorXd inputTerm(const Discrete& d, double heater_w) const;
  /// Mixing (with two modes) and the time update of every mode over the period (or `dt_s`).
  void predict(double heater_w, double pressure_kpa);
  void predictOver(double dt_s, double heater_w, double pressure_kpa);
  /// One sample's readings after its prediction: the detections, then the update without the
  /// readings they leave out. The live step and the smoother's forward pass both take this.
  void measure(const Eigen::VectorXd& y, double heater_w);
  /// The measurement update alone (no detections): false if y has no reading it takes.
  bool update(const Eigen::VectorXd& y);
  void initialise(const Eigen::VectorXd& y);
  bool initialised() const;
  /// Readings left out by the gate since the start.
  std::size_t gatedReadings() const;
  /// The index of eta in the state, or -1 without it.
  int efficiencyIndex() const;
  /// Each mode's probability after the last update: {1} for the plain filter, {steady,
  /// manoeuvre} for the IMM.
  std::vector<double> modeProbabilities() const;

  class Impl;

 private:
  friend class KalmanSmoother;
  std::string name_;
  double lag_s_ = 0.0;
  std::unique_ptr<Impl> impl_;
};

/// The fixed-interval smoother over a whole record: every sample's T4 given all samples (and,
/// if wanted, its standard deviation). The forward pass is the live filter's, detections
/// included: a sensor it leaves out is left out of the smoothed estimate too, and `flags` (if
/// given) hears what it noticed, by sample. Memory beside the inputs: the filter kept at every
/// B-th sample (B about the square root of the count) and one block's filtered states, which the
/// backward pass re-computes block by block from the last; `period_s` is the step of a sample
/// whose dt is not positive.
/// `threads` 2: the backward pass on two threads (KalmanSmoother::finish).
std::vector<double> smoothT4(const ThermalModel& model, const KalmanSettings& settings,
                             double period_s, const FilterInputs& samples,
                             std::vector<double>* sd_c = nullptr,
                             std::vector<SampleFlag>* flags = nullptr, int threads = 1);

/// The same smoother fed as the samples arrive (a report reading a record, a thread beside it):
/// push() runs each sample through the forward pass at once (keeping the filter at every
/// block's first sample, blocks of about the square root of `expected_samples`), finish() the
/// backward pass over everything pushed, once (no push after it). smoothT4 is this over a whole
/// FilterInputs; the results are the same to the bit whatever count it expected (the blocks
/// decide where the forward pass is kept, not what it computes).
class KalmanSmoother {
 public:
  KalmanSmoother(const ThermalModel& model, const KalmanSettings& settings, double period_s,
                 std::size_t expected_samples);
  ~KalmanSmoother();
  KalmanSmoother(const KalmanSmoother&) = delete;
  KalmanSmoother& operator=(const KalmanSmoother&) = delete;

  void push(double dt_s, double heater_w, const double* node_c, double pressure_kpa);
  std::size_t size() const { return inputs_.size(); }
  /// Every pushed sample's smoothed T4 (and sd, and what the forward pass noticed, by sample).
  /// threads 2: the backward pass's blocks re-computed on two threads (a second one of its own;
  /// the same numbers to the bit).
  std::vector<double> finish(std::vector<double>* sd_c = nullptr,
                             std::vector<SampleFlag>* flags = nullptr, int threads = 1);

 private:
  friend std::vector<double> smoothT4(const ThermalModel& model, const KalmanSettings& settings,
                                      double period_s, const FilterInputs& samples,
                                      std::vector<double>* sd_c, std::vector<SampleFlag>* flags,
                                      int threads);
  KalmanSmoother(const ThermalModel& model, const KalmanSettings& settings, double period_s,
                 std::size_t expected_samples, bool keeps_inputs);
  /// Sample k of `in` through the forward pass; the backward pass over `in` (once).
  void forwardOne(const FilterInputs& in, std::size_t k);
  std::vector<double> backward(const FilterInputs& in, std::vector<double>* sd_c,
                               std::vector<SampleFlag>* flags, int threads);
  KalmanT4Estimator forward_;
  FilterInputs inputs_;
  std::size_t block_;
  std::vector<std::unique_ptr<KalmanT4Estimator::Impl>> checkpoints_;
  std::vector<SampleFlag> flags_;
  bool finished_ = false;
};

}  // namespace tvac::estimator
