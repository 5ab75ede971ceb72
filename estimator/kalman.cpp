#include "estimator/kalman.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <unsupported/Eigen/MatrixFunctions>

#include "common/check.h"
#include "estimator/settings.h"

namespace tvac::estimator {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// A reading is gated at most this many samples in a row: a garbled frame is one sample; a
/// sensor that stays off its prediction is telling the filter something (a failing heater).
constexpr int kGateRun = 2;
/// The pressure factor's grid: models at f = kGrid^i, the nearest to f(p) (within 0.1 %).
const double kLogGrid = std::log(1.002);
/// Models kept per payload model and settings at most (each step length and pressure grid point
/// a key).
constexpr std::size_t kMaxModels = 2048;
/// States up to which the filter runs on bounded-size matrices.
constexpr int kSmall = 12;

/// The storage a filter runs on: M states and N nodes, fixed at compile time for the models the
/// bench ships (Eigen unrolls and vectorises the products), bounded by MaxM and MaxN (no heap),
/// or dynamic. The readings a step takes (k <= N: a gated or missing one is left out) are
/// bounded by MaxN.
template <int M, int N, int MaxM, int MaxN>
struct Types {
  static constexpr int D = Eigen::Dynamic;
  using Vec = Eigen::Matrix<double, M, 1, 0, MaxM, 1>;
  using Mat = Eigen::Matrix<double, M, M, 0, MaxM, MaxM>;
  using NVec = Eigen::Matrix<double, N, 1, 0, MaxN, 1>;
  using KVec = Eigen::Matrix<double, D, 1, 0, MaxN, 1>;
  using KMat = Eigen::Matrix<double, D, D, 0, MaxN, MaxN>;
  using PK = Eigen::Matrix<double, M, D, 0, MaxM, MaxN>;  // P[:, rows]
  using KT = Eigen::Matrix<double, D, M, 0, MaxN, MaxM>;  // K^T
};

std::string nodeText(const std::vector<std::string>& names, int i) {
  return names[static_cast<std::size_t>(i)];
}

}  // namespace

void FilterInputs::push(double dt_s, double heater_w, const double* node_c, double pressure_kpa) {
  data_.push_back(dt_s);
  data_.push_back(heater_w);
  data_.push_back(pressure_kpa);
  data_.insert(data_.end(), node_c, node_c + n_);
}

/// What every filter of one model and settings shares, whatever its storage.
class KalmanT4Estimator::Impl {
 public:
  virtual ~Impl() = default;
  virtual std::unique_ptr<Impl> clone() const = 0;
  virtual void reset() = 0;
  virtual void initialise(const Eigen::VectorXd& y) = 0;
  virtual void predictOver(double dt_s, double heater_w, double pressure_kpa) = 0;
  virtual void measure(const Eigen::VectorXd& y, double heater_w) = 0;
  virtual bool updateOnly(const Eigen::VectorXd& y) = 0;
  virtual double stepAfter(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& y,
                           double pressure_kpa) = 0;
  virtual double t4() const = 0;
  virtual double t4Variance() const = 0;
  virtual Eigen::VectorXd state() const = 0;
  virtual Eigen::MatrixXd covariance() const = 0;
  virtual Eigen::VectorXd innovation() const = 0;
  virtual Eigen::MatrixXd innovationCovariance() const = 0;
  virtual Discrete discrete(double pressure_kpa, double dt_s) = 0;
  virtual Eigen::MatrixXd transition(const Discrete& d, double heater_w) const = 0;
  virtual Eigen::VectorXd inputTerm(const Discrete& d, double heater_w) const = 0;
  /// The smoother (KalmanSmoother): sample k of `in` through the forward pass, this filter's
  /// state kept in `checkpoints` first when k starts a block; then the backward pass over them.
  virtual void smoothPush(const FilterInputs& in, std::size_t k, std::size_t block,
                          std::vector<std::unique_ptr<Impl>>& checkpoints) = 0;
  /// threads 2: the blocks' re-computation on two threads (the same numbers).
  virtual std::vector<double> smoothFinish(const FilterInputs& in,
                                           const std::vector<std::unique_ptr<Impl>>& checkpoints,
                                           std::size_t block, std::vector<double>* sd_c,
                                           int threads) = 0;
  /// The fixed-lag smoother's window (lag_s > 0; 0: none), its due estimates after each step.
  virtual void setLag(double lag_s) = 0;
  virtual const std::vector<Estimator::Lagged>& lagged() const = 0;
  virtual void finishLagged() = 0;
  std::vector<std::string> takeFlags() {
    std::vector<std::string> out;
    out.swap(flags_);
    return out;
  }
  bool started() const { return started_; }
  std::size_t gated() const { return gated_total_; }
  int eta() const { return eta_; }
  const std::vector<double>& mu() const { return mu_; }
  double period() const { return period_s_; }
  /// The time constant with which the air's rate relaxes in a manoeuvre (0: it does not).
  double manoeuvreDecay() const {
    return settings_.manoeuvre_rate_decay_s > 0.0 ? settings_.manoeuvre_rate_decay_s
                                                  : settings_.rate_decay_s;
  }

 protected:
  Impl(const ThermalModel& model, const KalmanSettings& settings, double period_s)
      : model_(model),
        settings_(settings),
        law_(model.parameters().air_law.value_or(AirLaw{settings.pressure_exponent, 0.0})),
        period_s_(period_s),
        n_(model.size()) {
    m_ = n_ + 2 + static_cast<int>(settings.bias_nodes.size());
    if (settings.heater_efficiency_noise_per_s > 0.0) eta_ = m_++;
    modes_ = settings.manoeuvre_rate_noise_k2_per_s3 > 0.0 ? 2 : 1;
  }
  Impl(const Impl&) = default;

  ThermalModel model_;
  KalmanSettings settings_;
  AirLaw law_;  // the model's, else a power law with the settings' pressure exponent
  double period_s_;
  int n_;  // nodes
  int m_;  // states: nodes, T4, its rate, the biases, eta
  int eta_ = -1;
  int modes_ = 1;
  std::vector<double> mu_;
  bool started_ = false;
  double last_heater_ = 0.0, last_pressure_ = kNaN;
  std::vector<std::string> flags_;
  std::size_t gated_total_ = 0;
  /// The nodes the last update let go after a gated run, and their variance then (the smoother
  /// lets them go at the same step).
  std::uint32_t released_mask_ = 0;
  std::vector<double> released_var_;
};

namespace {

/// The filter on one kind of storage (bounded for small models, dynamic for large).
template <int M, int N, int MaxM = M, int MaxN = N>
class Filter final : public KalmanT4Estimator::Impl {
  using T = Types<M, N, MaxM, MaxN>;
  using Vec = typename T::Vec;
  using Mat = typename T::Mat;
  using NVec = typename T::NVec;
  using KVec = typename T::KVec;
  using KMat = typename T::KMat;
  using Discrete = KalmanT4Estimator::Discrete;

  /// A step's discrete model as the filter keeps it.
  struct Model {
    Mat phi[2];            // per mode: the same unless the manoeuvre's rate relaxes at its own pace
    bool own_phi = false;  // phi[1] is not phi[0]
    Vec gamma;
    Mat q[2];
    double switch_probability = 0.0;  // of the Markov switch over the step
  };
  struct Key {
    std::int64_t dt_us, f_index;
    bool operator==(const Key& o) const { return dt_us == o.dt_us && f_index == o.f_index; }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      return std::hash<std::int64_t>()(k.dt_us * 1000003 + k.f_index);
    }
  };
  /// One Gaussian per mode; x_, p_ are their mixture (the estimate), nu_, s_ the innovation of
  /// the most probable mode.
  struct Mode {
    Vec x;
    Mat p;
    KVec nu;
    KMat s;
  };

 public:
  Filter(const ThermalModel& model, const KalmanSettings& settings, double period_s)
      : Impl(model, settings, period_s), models_(sharedCache(fingerprint())) {
    r_ = settings.sensor_noise_c * settings.sensor_noise_c;
    reset();
  }

  std::unique_ptr<KalmanT4Estimator::Impl> clone() const override {
    return std::make_unique<Filter>(*this);
  }

  void reset() override {
    started_ = false;
    x_ = Vec::Zero(m_);
    p_ = Mat::Zero(m_, m_);
    nu_ = KVec::Zero(n_);
    s_ = KMat::Identity(n_, n_);
    for (int j = 0; j < modes_; ++j) mode_[j] = {x_, p_, nu_, s_};
    mu_.assign(static_cast<std::size_t>(modes_), 1.0 / modes_);
    last_heater_ = 0.0;
    last_pressure_ = kNaN;
    last_y_ = NVec::Constant(n_, kNaN);
    anchor_.assign(static_cast<std::size_t>(n_), last_y_);
    same_count_.assign(static_cast<std::size_t>(n_), 0);
    stuck_.assign(static_cast<std::size_t>(n_), false);
    heater_low_s_ = heater_ok_s_ = 0.0;
    heater_flagged_ = false;
    gated_run_.assign(static_cast<std::size_t>(n_), 0);
    gate_open_.assign(static_cast<std::size_t>(n_), false);
    gated_total_ = 0;
    released_mask_ = 0;
    released_var_.assign(static_cast<std::size_t>(n_), 0.0);
    bias_high_s_.assign(settings_.bias_nodes.size(), 0.0);
    bias_flagged_.assign(settings_.bias_nodes.size(), false);
    flags_.clear();
    lag_count_ = lag_first_ = 0;
    lag_now_ = 0.0;
    due_.clear();
  }

  void initialise(const Eigen::VectorXd& y) override {
    x_ = Vec::Zero(m_);
    p_ = Mat::Zero(m_, m_);
    double mean = 0.0;
    int finite = 0;
    for (int i = 0; i < n_; ++i) {
      if (std::isfinite(y[i])) {
        mean += y[i];
        ++finite;
      }
    }
    mean = finite > 0 ? mean / finite : 0.0;
    for (int i = 0; i < n_; ++i) {
      x_[i] = std::isfinite(y[i]) ? y[i] : mean;
      p_(i, i) = r_;
    }
    // T4 starts at the surface node's reading (the node nearest the air), widely uncertain.
    x_[n_] = x_[n_ - 1];
    p_(n_, n_) = settings_.t4_initial_sd_c * settings_.t4_initial_sd_c;
    p_(n_ + 1, n_ + 1) = settings_.rate_initial_sd_c_per_s * settings_.rate_initial_sd_c_per_s;
    for (int j = n_ + 2; j < n_ + 2 + static_cast<int>(settings_.bias_nodes.size()); ++j)
      p_(j, j) = 0.25;  // biases start at 0 W, +-0.5 W
    if (eta_ >= 0) {
      x_[eta_] = 1.0;  // the heater delivers what it reports, +-10 %
      p_(eta_, eta_) = 0.01;
    }
    for (int j = 0; j < modes_; ++j) {
      mode_[j].x = x_;
      mode_[j].p = p_;
    }
    mu_.assign(static_cast<std::size_t>(modes_), 1.0 / modes_);
    started_ = true;
  }

  double stepAfter(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& y,
                   double pressure_kpa) override {
    const bool first = !started_;
    stepFilter(dt_s, heater_w, y, pressure_kpa);
    if (lag_s_ > 0.0) lagAdvance(first ? 0.0 : dt_s, heater_w, pressure_kpa);
    return x_[n_];
  }

  void stepFilter(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& y,
                  double pressure_kpa) {
    if (!started_) {
      initialise(y);
      for (int i = 0; i < n_; ++i) last_y_[i] = y[i];
      anchor_.assign(static_cast<std::size_t>(n_), last_y_);
    } else {
      if (!(dt_s > 0.0)) throw std::invalid_argument("Kalman filter: a step must be positive");
      predictOver(dt_s, last_heater_, std::isfinite(pressure_kpa) ? pressure_kpa : last_pressure_);
      for (int i = 0; i < n_; ++i) y_[i] = y[i];
      measureVec(y_, last_heater_, dt_s);
    }
    last_heater_ = heater_w;
    if (std::isfinite(pressure_kpa)) last_pressure_ = pressure_kpa;
  }

  void predictOver(double dt_s, double heater_w, double pressure_kpa) override {
    const Model& d = modelAt(pressure_kpa, dt_s);
    if (modes_ == 2) mix(d.switch_probability);
    for (int j = 0; j < modes_; ++j) {
      auto& mode = mode_[j];
      if (eta_ < 0) {
        tmp_v_.noalias() = d.phi[j].lazyProduct(mode.x);
        mode.x = tmp_v_ + d.gamma * heater_w;
        propagate(d.phi[j], mode.p, d.q[j]);
      } else {
        // x[k+1] = phi x[k] + gamma u eta[k]: the heater's input through eta.
        f_ = d.phi[j];
        f_.col(eta_) += d.gamma * heater_w;
        tmp_v_.noalias() = f_.lazyProduct(mode.x);
        mode.x = tmp_v_;
        propagate(f_, mode.p, d.q[j]);
      }
    }
    combine();
  }

  void measure(const Eigen::VectorXd& y, double heater_w) override {
    for (int i = 0; i < n_; ++i) y_[i] = y[i];
    measureVec(y_, heater_w, period_s_);
  }

  bool updateOnly(const Eigen::VectorXd& y) override {
    for (int i = 0; i < n_; ++i) y_[i] = y[i];
    return update(y_);
  }

  double t4() const override { return x_[n_]; }
  double t4Variance() const override { return p_(n_, n_); }
  Eigen::VectorXd state() const override { return x_; }
  Eigen::MatrixXd covariance() const override { return p_; }
  Eigen::VectorXd innovation() const override { return nu_; }
  Eigen::MatrixXd innovationCovariance() const override { return s_; }

  Discrete discrete(double pressure_kpa, double dt_s) override {
    const Model& d = modelAt(pressure_kpa, dt_s);
    Discrete out;
    out.f = gridFactor(pressure_kpa);
    out.dt_s = dt_s;
    out.phi = d.phi[0];  // the steady mode's (the manoeuvre's differs only with its own decay)
    out.gamma = d.gamma;
    for (int j = 0; j < modes_; ++j) out.q.push_back(d.q[j]);
    return out;
  }

  Eigen::MatrixXd transition(const Discrete& d, double heater_w) const override {
    if (eta_ < 0) return d.phi;
    Eigen::MatrixXd f = d.phi;
    f.col(eta_) += d.gamma * heater_w;
    return f;
  }

  Eigen::VectorXd inputTerm(const Discrete& d, double heater_w) const override {
    if (eta_ >= 0) return Eigen::VectorXd::Zero(m_);
    return d.gamma * heater_w;
  }

  void smoothPush(const FilterInputs& in, std::size_t k, std::size_t block,
                  std::vector<std::unique_ptr<KalmanT4Estimator::Impl>>& checkpoints) override {
    if (k % block == 0) checkpoints.push_back(clone());
    forwardSample(in, k);
  }
  std::vector<double> smoothFinish(
      const FilterInputs& in,
      const std::vector<std::unique_ptr<KalmanT4Estimator::Impl>>& checkpoints, std::size_t block,
      std::vector<double>* sd_c, int threads) override;
  /// The step into sample k of the smoother's inputs: its dt, or the period where that is not
  /// positive.
  double stepInto(const FilterInputs& in, std::size_t k) const {
    return in.dt(k) > 0.0 ? in.dt(k) : period_s_;
  }
  /// One sample through the smoother's forward pass: the step from the sample before, then its
  /// readings.
  void forwardSample(const FilterInputs& in, std::size_t k) {
    smooth_y_ = in.nodeReadings(k);
    if (const auto& o = model_.parameters().sensor_offset_c; o.size() == n_) smooth_y_ -= o;
    if (k == 0) {
      reset();
      stepAfter(period_s_, in.heater(0), smooth_y_, in.pressure(0));
    } else {
      stepAfter(stepInto(in, k), in.heater(k), smooth_y_, in.pressure(k));
    }
  }

  void setLag(double lag_s) override {
    lag_s_ = lag_s;
    lag_count_ = lag_first_ = 0;
    due_.clear();
  }
  const std::vector<Estimator::Lagged>& lagged() const override { return due_; }
  void finishLagged() override { lagEmit(lag_count_); }

 private:
  /// The backward (Rauch-Tung-Striebel) gain of the step k -> k+1 as the forward pass took it:
  /// from the filtered x_f[k], P_f[k], the heater reported at k, the pressure and length of the
  /// step into k+1, the manoeuvre's probability after it and the nodes it let go, the predicted
  /// x_p[k+1], P_p[k+1] and C = P_f[k] F^T P_p[k+1]^-1. The smoother and the fixed-lag window
  /// both take it.
  void backwardGain(const Vec& xf, const Mat& pf, double heater, double p_next, double dt_next,
                    double manoeuvre_next, std::uint32_t released_next,
                    const double* released_var_next, Mat& c, Vec& xp, Mat& pp);
  /// One backward step: x_s[k] = x_f[k] + C (x_s[k+1] - x_p[k+1]),
  /// P_s[k] = P_f[k] + C (P_s[k+1] - P_p[k+1]) C^T, in place of x_s, P_s.
  static void backwardStep(const Vec& xf, const Mat& pf, const Mat& c, const Vec& xp, const Mat& pp,
                           Vec& xs, Mat& ps, Mat& scratch);
  /// The window after a step (dt_s 0 for the first sample): the gain of the step into this
  /// sample, this sample's filtered state, and the samples that came due.
  void lagAdvance(double dt_s, double heater_w, double pressure_kpa);
  /// The first `due` samples of the window smoothed on everything in it, listed, and dropped.
  void lagEmit(std::size_t due);

  /// The fixed-lag window: each sample whose estimate is not given yet, oldest first, in a ring
  /// that grows to the window's length (no allocation per step once it has).
  struct LagStep {
    Vec xf;
    Mat pf, c, pp;  // the gain of the step into the next sample, once it is there
    Vec xp;
    double t = 0.0, heater = 0.0, pressure = kNaN;  // pressure: the last known at this sample
  };
  LagStep& lagAt(std::size_t i) { return lag_ring_[(lag_first_ + i) % lag_ring_.size()]; }
  double lag_s_ = 0.0, lag_now_ = 0.0;
  std::vector<LagStep> lag_ring_;
  std::size_t lag_first_ = 0, lag_count_ = 0;
  std::vector<Estimator::Lagged> due_;
  Vec lag_xs_;
  Mat lag_ps_, lag_scratch_, lag_f_, lag_q_;
  Eigen::VectorXd smooth_y_;  // the smoother's readings of one sample

  /// The discrete models of one payload model and noise settings, shared by every filter of
  /// them in the process (the suite's and tune's scenarios, the smoother's checkpoints, a live
  /// filter and its replay). A miss is built under the lock; past kMaxModels keys the map is
  /// cleared (a filter holds its last model itself, so a clear leaves nobody's model dangling).
  struct Cache {
    std::mutex mutex;
    std::unordered_map<Key, std::shared_ptr<const Model>, KeyHash> models;
  };

  /// Everything build() reads: the payload's parameters and the settings of the noises, the
  /// states and the modes (not the air law: a key's f is its grid point, whatever the law).
  std::vector<double> fingerprint() const {
    const auto& prm = model_.parameters();
    const auto& st = settings_;
    std::vector<double> f = {static_cast<double>(m_),
                             static_cast<double>(modes_),
                             static_cast<double>(eta_),
                             static_cast<double>(prm.heater_node),
                             st.node_noise_k2_per_s,
                             st.rate_noise_k2_per_s3,
                             st.manoeuvre_rate_noise_k2_per_s3,
                             st.mode_switch_per_s,
                             st.bias_noise_w2_per_s,
                             st.heater_efficiency_noise_per_s,
                             st.rate_decay_s,
                             st.manoeuvre_rate_decay_s};
    for (int node : st.bias_nodes) f.push_back(node);
    f.insert(f.end(), prm.capacity_j_per_k.data(),
             prm.capacity_j_per_k.data() + prm.capacity_j_per_k.size());
    f.insert(f.end(), prm.conductance_w_per_k.data(),
             prm.conductance_w_per_k.data() + prm.conductance_w_per_k.size());
    f.insert(f.end(), prm.air_conductance_w_per_k.data(),
             prm.air_conductance_w_per_k.data() + prm.air_conductance_w_per_k.size());
    return f;
  }

  /// The cache of a fingerprint: the one a live filter of it holds, else a new one. The last
  /// few are kept alive after their filters end (the suite flies one filter after another).
  static std::shared_ptr<Cache> sharedCache(const std::vector<double>& fingerprint) {
    struct Registry {
      std::mutex mutex;
      std::map<std::vector<double>, std::weak_ptr<Cache>> caches;
      std::deque<std::shared_ptr<Cache>> recent;
    };
    static Registry registry;
    constexpr std::size_t kKept = 8;
    std::lock_guard<std::mutex> lock(registry.mutex);
    auto& weak = registry.caches[fingerprint];
    auto cache = weak.lock();
    if (!cache) {
      cache = std::make_shared<Cache>();
      weak = cache;
      registry.recent.push_back(cache);
      if (registry.recent.size() > kKept) registry.recent.pop_front();
      if (registry.caches.size() > 4 * kKept) {
        for (auto it = registry.caches.begin(); it != registry.caches.end();)
          it = it->second.expired() ? registry.caches.erase(it) : std::next(it);
      }
    }
    return cache;
  }

  double gridFactor(double pressure_kpa) const {
    const double f = std::isfinite(pressure_kpa) ? law_.factor(pressure_kpa) : 1.0;
    return std::exp(std::round(std::log(f) / kLogGrid) * kLogGrid);
  }

  /// The model of a step of `dt_s` at the pressure's grid factor: built once per key (one
  /// matrix exponential, Van Loan's, with the heater as an input and, for two modes, the
  /// manoeuvre's noise as a third block).
  const Model& modelAt(double pressure_kpa, double dt_s) {
    // The grid index of the last pressure again without its power law and logarithm.
    const bool same_p =
        pressure_kpa == key_pressure_ || (std::isnan(pressure_kpa) && std::isnan(key_pressure_));
    if (!same_p) {
      // log f(p): for a pure power law n log(p / p0), one logarithm and no power.
      double log_f = 0.0;
      if (std::isfinite(pressure_kpa)) {
        log_f = law_.floor == 0.0 ? law_.exponent * std::log(std::max(pressure_kpa, 0.1) /
                                                             AirLaw::kReferencePressureKpa)
                                  : std::log(law_.factor(pressure_kpa));
      }
      key_f_index_ = std::llround(log_f / kLogGrid);
      key_pressure_ = pressure_kpa;
    }
    const Key key{std::llround(dt_s * 1e6), key_f_index_};
    if (last_model_ && key == last_key_) return *last_model_;
    const double f = std::exp(static_cast<double>(key.f_index) * kLogGrid);
    const double dt = static_cast<double>(key.dt_us) * 1e-6;
    std::lock_guard<std::mutex> lock(models_->mutex);
    auto& models = models_->models;
    auto it = models.find(key);
    if (it == models.end()) {
      if (models.size() >= kMaxModels) models.clear();
      it = models.emplace(key, std::make_shared<const Model>(build(f, dt))).first;
    }
    last_key_ = key;
    last_model_ = it->second;
    return *last_model_;
  }

  Model build(double f, double dt) const {
    const auto& prm = model_.parameters();
    const int m = m_;
    const auto payload = airLinkedSystem(prm, f);
    // The augmented system with the heater as a state that holds: [x; u].
    const int a1 = m + 1;
    auto augmented = [&](double decay_s) {
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(a1, a1);
      a.topLeftCorner(n_, n_) = payload.a;
      a.block(0, n_, n_, 1) = payload.b.col(1);  // T4, now a state
      a(n_, n_ + 1) = 1.0;
      if (decay_s > 0.0) a(n_ + 1, n_ + 1) = -1.0 / decay_s;
      for (std::size_t j = 0; j < settings_.bias_nodes.size(); ++j) {
        const int node = settings_.bias_nodes[j];
        a(node, n_ + 2 + static_cast<int>(j)) = 1.0 / prm.capacity_j_per_k[node];
      }
      a.block(0, m, n_, 1) = payload.b.col(0);  // the heater
      return a;
    };
    const Eigen::MatrixXd a = augmented(settings_.rate_decay_s);
    Eigen::MatrixXd qc = Eigen::MatrixXd::Zero(a1, a1);
    for (int i = 0; i < n_; ++i) qc(i, i) = settings_.node_noise_k2_per_s;
    qc(n_ + 1, n_ + 1) = settings_.rate_noise_k2_per_s3;
    for (int j = n_ + 2; j < n_ + 2 + static_cast<int>(settings_.bias_nodes.size()); ++j)
      qc(j, j) = settings_.bias_noise_w2_per_s;
    if (eta_ >= 0) qc(eta_, eta_) = settings_.heater_efficiency_noise_per_s;
    // The transition's lower-left block: T4, its rate, the biases and the heater's efficiency do
    // not depend on the nodes, so it is zero (the exponential leaves rounding there at most),
    // which propagate() uses.
    auto transitionOf = [&](const Eigen::MatrixXd& phi_aug) {
      Mat phi = phi_aug.topLeftCorner(m, m);
      TVAC_CHECK(phi.bottomLeftCorner(m - n_, n_).cwiseAbs().maxCoeff() < 1e-9,
                 "the Kalman transition's lower-left block is zero");
      phi.bottomLeftCorner(m - n_, n_).setZero();
      return phi;
    };
    // Van Loan: exp([[-A, Qc, Qm], [0, A^T, 0], [0, 0, A^T]] T): the (2,2) block is Phi^T, and
    // Q = Phi M12 for Qc (Phi M13 for the manoeuvre's extra rate noise Qm). A manoeuvre whose
    // rate relaxes at its own pace has an A of its own: its own exponential, below.
    const bool own_decay = modes_ == 2 && manoeuvreDecay() != settings_.rate_decay_s;
    const int blocks = modes_ == 2 && !own_decay ? 3 : 2;
    Eigen::MatrixXd vl = Eigen::MatrixXd::Zero(blocks * a1, blocks * a1);
    vl.topLeftCorner(a1, a1) = -a;
    vl.block(0, a1, a1, a1) = qc;
    for (int b = 1; b < blocks; ++b) vl.block(b * a1, b * a1, a1, a1) = a.transpose();
    if (blocks == 3) {
      vl(n_ + 1, 2 * a1 + n_ + 1) =
          settings_.manoeuvre_rate_noise_k2_per_s3 - settings_.rate_noise_k2_per_s3;
    }
    const Eigen::MatrixXd e = (vl * dt).exp();
    const Eigen::MatrixXd phi_aug = e.block(a1, a1, a1, a1).transpose();
    Model d;
    d.phi[0] = d.phi[1] = transitionOf(phi_aug);
    d.gamma = phi_aug.block(0, m, m, 1);
    const Eigen::MatrixXd q = phi_aug.topLeftCorner(m, m) * e.block(0, a1, m, m);
    d.q[0] = 0.5 * (q + q.transpose());
    if (blocks == 3) {
      const Eigen::MatrixXd qm = phi_aug.topLeftCorner(m, m) * e.block(0, 2 * a1, m, m);
      d.q[1] = d.q[0] + 0.5 * (qm + qm.transpose());
    } else if (own_decay) {
      // The heater reaches the nodes only, whose rows the rate's decay does not enter: the same
      // gamma for both modes.
      const Eigen::MatrixXd am = augmented(manoeuvreDecay());
      Eigen::MatrixXd qcm = qc;
      qcm(n_ + 1, n_ + 1) = settings_.manoeuvre_rate_noise_k2_per_s3;
      Eigen::MatrixXd vm = Eigen::MatrixXd::Zero(2 * a1, 2 * a1);
      vm.topLeftCorner(a1, a1) = -am;
      vm.block(0, a1, a1, a1) = qcm;
      vm.block(a1, a1, a1, a1) = am.transpose();
      const Eigen::MatrixXd em = (vm * dt).exp();
      const Eigen::MatrixXd phi_m = em.block(a1, a1, a1, a1).transpose();
      d.phi[1] = transitionOf(phi_m);
      d.own_phi = true;
      const Eigen::MatrixXd qm = phi_m.topLeftCorner(m, m) * em.block(0, a1, m, m);
      d.q[1] = 0.5 * (qm + qm.transpose());
    }
    d.switch_probability = 1.0 - std::exp(-settings_.mode_switch_per_s * dt);
    return d;
  }

  /// F P and F P F^T into `fp` and `fpf` (which may be `p` itself: it is read before).
  static void products(const Mat& f, const Mat& p, Mat& fp, Mat& fpf) {
    // Coefficient-based products: at these sizes the blocked (GEMM) path costs more in packing
    // than it saves.
    if constexpr (M != Eigen::Dynamic && N != Eigen::Dynamic) {
      // F = [A B; 0 D] (build()): F P by its top rows and D, then (F P) F^T by the same blocks,
      // a quarter fewer products.
      constexpr int R = M - N;
      const auto d = f.template bottomRightCorner<R, R>();
      fp.template topRows<N>().noalias() = f.template topRows<N>().lazyProduct(p);
      fp.template bottomRows<R>().noalias() = d.lazyProduct(p.template bottomRows<R>());
      fpf.template leftCols<N>().noalias() = fp.lazyProduct(f.template topRows<N>().transpose());
      fpf.template rightCols<R>().noalias() = fp.template rightCols<R>().lazyProduct(d.transpose());
    } else {
      fp.noalias() = f.lazyProduct(p);
      fpf.noalias() = fp.lazyProduct(f.transpose());
    }
  }

  /// P = F P F^T + Q, through a kept temporary (no allocation).
  void propagate(const Mat& f, Mat& p, const Mat& q) {
    products(f, p, tmp_m_, p);
    p += q;
    // Symmetric again (the product's rounding is not): the update keeps it so.
    for (int i = 0; i < m_; ++i) {
      for (int j = i + 1; j < m_; ++j) p(i, j) = p(j, i) = 0.5 * (p(i, j) + p(j, i));
    }
  }

  /// IMM mixing: each mode starts this step from the mixture of where the modes could have
  /// come from, weighted by the Markov switch (symmetric, probability `sw` over the step).
  void mix(double sw) {
    const double pij[2][2] = {{1.0 - sw, sw}, {sw, 1.0 - sw}};
    double c[2] = {0.0, 0.0};
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i) c[j] += pij[i][j] * mu_[static_cast<std::size_t>(i)];
    }
    for (int j = 0; j < 2; ++j) {
      const double w0 = pij[0][j] * mu_[0] / c[j], w1 = pij[1][j] * mu_[1] / c[j];
      mixed_[j].x = w0 * mode_[0].x + w1 * mode_[1].x;
      dx_ = mode_[0].x - mixed_[j].x;
      mixed_[j].p = w0 * mode_[0].p;
      mixed_[j].p.noalias() += w0 * dx_ * dx_.transpose();
      dx_ = mode_[1].x - mixed_[j].x;
      mixed_[j].p.noalias() += w1 * mode_[1].p;
      mixed_[j].p.noalias() += w1 * dx_ * dx_.transpose();
    }
    for (int j = 0; j < 2; ++j) {
      mode_[j].x = mixed_[j].x;
      mode_[j].p = mixed_[j].p;
    }
    mu_[0] = c[0];  // the predicted mode probabilities, until the update weighs them
    mu_[1] = c[1];
  }

  void combine() {
    if (modes_ == 1) {
      x_ = mode_[0].x;
      p_ = mode_[0].p;
      nu_ = mode_[0].nu;
      s_ = mode_[0].s;
      return;
    }
    x_ = mu_[0] * mode_[0].x + mu_[1] * mode_[1].x;
    p_ = mu_[0] * mode_[0].p + mu_[1] * mode_[1].p;
    for (int j = 0; j < 2; ++j) {
      dx_ = mode_[j].x - x_;
      p_.noalias() += mu_[static_cast<std::size_t>(j)] * dx_ * dx_.transpose();
    }
    const auto& top = mode_[mu_[1] > mu_[0] ? 1 : 0];
    nu_ = top.nu;
    s_ = top.s;
  }

  /// The update of one mode with the readings `rows_` of y (H selects them): S = P[rows, rows]
  /// + R, K = P[:, rows] S^-1, x += K nu, P -= K S K^T. Returns log N(nu; 0, S) up to the
  /// constant every mode shares (only the IMM needs it). Every reading taken (the usual step)
  /// runs on K = N fixed-size types; fewer on bounded ones.
  double updateMode(Mode& mode, const NVec& y) {
    if constexpr (N != Eigen::Dynamic) {
      if (rows_count_ == N) return updateRows<N>(mode, y);
    }
    return updateRows<Eigen::Dynamic>(mode, y);
  }

// GCC 12 warns of a negative size in Eigen's copies of bounded-size matrices here, sizes it
// cannot see are 1..N (rows_count_ > 0 is checked before): a false positive.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-overflow"
  template <int K>
  double updateRows(Mode& mode, const NVec& y) {
    constexpr int MaxK = K == Eigen::Dynamic ? MaxN : K;
    using KV = Eigen::Matrix<double, K, 1, 0, MaxK, 1>;
    using KM = Eigen::Matrix<double, K, K, 0, MaxK, MaxK>;
    using PKt = Eigen::Matrix<double, M, K, 0, MaxM, MaxK>;
    const int k = rows_count_;
    KV nu(k);
    KM sm(k, k);
    PKt pk(m_, k);  // P[:, rows]
    for (int j = 0; j < k; ++j) {
      const int row = rows_[j];
      nu[j] = y[row] - mode.x[row];
      pk.col(j) = mode.p.col(row);
    }
    for (int a = 0; a < k; ++a) {
      for (int b = 0; b < k; ++b) sm(a, b) = pk(rows_[a], b);
      sm(a, a) += r_;
    }
    // S = L L^T by hand (S is at most the nodes' size: loops beat a blocked solver there).
    KM l = sm;
    double det = 1.0;  // of L, as a product: one logarithm at the end
    for (int j = 0; j < k; ++j) {
      double d = l(j, j);
      for (int c = 0; c < j; ++c) d -= l(j, c) * l(j, c);
      if (!(d > 0.0)) d = 1e-300;  // a singular S: the reading says nothing; keep going
      const double ljj = std::sqrt(d);
      l(j, j) = ljj;
      det *= ljj;
      for (int i = j + 1; i < k; ++i) {
        double v = l(i, j);
        for (int c = 0; c < j; ++c) v -= l(i, c) * l(j, c);
        l(i, j) = v / ljj;
      }
    }
    // G = P[:, rows] L^-T (m x k): K = G L^-1, so K nu = G (L^-1 nu) and K S K^T = G G^T.
    for (int c = 0; c < k; ++c) {
      for (int i = 0; i < c; ++i) pk.col(c) -= l(c, i) * pk.col(i);
      pk.col(c) /= l(c, c);
    }
    KV z = nu;  // L^-1 nu
    for (int i = 0; i < k; ++i) {
      for (int c = 0; c < i; ++c) z[i] -= l(i, c) * z[c];
      z[i] /= l(i, i);
    }
    mode.x.noalias() += pk.lazyProduct(z);
    mode.p.noalias() -= pk.lazyProduct(pk.transpose());
    mode.nu = nu;
    mode.s = sm;
    return modes_ == 2 ? -0.5 * z.squaredNorm() - std::log(std::max(det, 1e-300)) : 0.0;
  }
#pragma GCC diagnostic pop

  /// A sensor that stayed off its prediction for kGateRun readings is taken again as where its
  /// node now is: its node's correlations with the rest are dropped and its variance made what
  /// the jump says, so that the update moves that node to the reading instead of explaining an
  /// impossible heat flow with the air (a 5 K step of every sensor in 20 ms drove T4 to
  /// +2,200 °C before).
  void releaseNode(int i, double reading) {
    if (i < 32) released_mask_ |= 1u << i;  // (a model of more nodes: the smoother is not told)
    for (int j = 0; j < modes_; ++j) {
      auto& mode = mode_[j];
      const double jump = reading - mode.x[i];
      const double var = jump * jump + r_;
      mode.p.row(i).setZero();
      mode.p.col(i).setZero();
      mode.p(i, i) = var;
    }
    p_.row(i).setZero();
    p_.col(i).setZero();
    p_(i, i) = (reading - x_[i]) * (reading - x_[i]) + r_;
    released_var_[static_cast<std::size_t>(i)] = p_(i, i);
  }

  /// The gate and the stuck sensors choose the rows; then every mode's update and Bayes on the
  /// modes. Returns false when no reading is left.
  bool update(const NVec& y) {
    const auto& names = model_.parameters().node_names;
    char buf[200];
    rows_count_ = 0;
    released_mask_ = 0;
    for (int i = 0; i < n_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (!std::isfinite(y[i]) || stuck_[ui]) continue;
      // The gate, on the prediction every mode shares (their mixture).
      const double sd = std::sqrt(p_(i, i) + r_);
      const double off = (y[i] - x_[i]) / sd;
      // After a run of gated readings was taken again, the gate stays open for that sensor until
      // its innovations are back inside it: a payload that changed is followed, not fought.
      if (gate_open_[ui] && std::abs(off) <= settings_.gate_sd) gate_open_[ui] = false;
      if (settings_.gate_sd > 0.0 && !gate_open_[ui] && std::abs(off) > settings_.gate_sd &&
          gated_run_[ui] < kGateRun) {
        if (gated_run_[ui] == 0) {
          std::snprintf(buf, sizeof buf,
                        "reading of %s %.2f °C is %.1f sd off its prediction: left out (gated)",
                        names[ui].c_str(), y[i], off);
          flags_.push_back(buf);
        }
        ++gated_run_[ui];
        ++gated_total_;
        continue;
      }
      if (gated_run_[ui] > 0) {
        std::snprintf(buf, sizeof buf, "%s taken again after %d gated reading%s%s",
                      names[ui].c_str(), gated_run_[ui], gated_run_[ui] == 1 ? "" : "s",
                      gated_run_[ui] >= kGateRun
                          ? " (it stayed off: the payload changed, not a garbled reading; no "
                            "gate for it until it agrees again)"
                          : "");
        flags_.push_back(buf);
        gate_open_[ui] = gated_run_[ui] >= kGateRun;
        if (gate_open_[ui]) releaseNode(i, y[i]);
        gated_run_[ui] = 0;
      }
      rows_[rows_count_++] = i;
    }
    if (rows_count_ == 0) return false;
    double log_l[2] = {0.0, 0.0};
    for (int j = 0; j < modes_; ++j) log_l[j] = updateMode(mode_[j], y);
    if (modes_ == 2) {
      // Bayes on the modes; a floor keeps either from being ruled out for good.
      const double top = std::max(log_l[0], log_l[1]);
      double total = 0.0;
      for (std::size_t j = 0; j < 2; ++j) {
        mu_[j] *= std::exp(log_l[j] - top);
        total += mu_[j];
      }
      for (double& mu : mu_) mu = std::max(mu / total, 1e-9);
      const double sum = mu_[0] + mu_[1];
      for (double& mu : mu_) mu /= sum;
    }
    combine();
    return true;
  }

  void measureVec(const NVec& y, double heater_w, double dt_s) {
    detectStuck(y);
    update(y);
    detectHeat(heater_w, dt_s);
  }

  void detectStuck(const NVec& y) {
    // A live sensor with 0.1 K noise on a 1/16 K grid repeats its last reading with a
    // probability of about 0.18, nine times in a row about 2e-7: once in some thousand 25-minute
    // runs of four sensors at 1 s. Nine repeats at 4 s frames are 36 s, inside the 40 s the suite
    // asks for.
    constexpr int kStuckRepeats = 9;
    const auto& names = model_.parameters().node_names;
    char buf[200];
    // A sensor that sticks: exactly the same reading kStuckRepeats times or more while another
    // sensor has moved by more than 0.3 K since it stood still. (Quantised sensors repeat in a
    // soak, but then the others stand still too; the nodes are coupled too tightly for one to
    // stay put alone.)
    for (int i = 0; i < n_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (!std::isfinite(y[i])) continue;
      if (y[i] != last_y_[i]) {
        if (stuck_[ui]) {
          std::snprintf(buf, sizeof buf, "sensor %s moves again (%.2f °C): back in the estimate",
                        names[ui].c_str(), y[i]);
          flags_.push_back(buf);
        }
        stuck_[ui] = false;
        same_count_[ui] = 0;
        anchor_[ui] = y;
        continue;
      }
      ++same_count_[ui];
      if (stuck_[ui] || same_count_[ui] < kStuckRepeats) continue;
      double moved = 0.0;
      for (int j = 0; j < n_; ++j) {
        if (j != i && std::isfinite(y[j]) && std::isfinite(anchor_[ui][j]))
          moved = std::max(moved, std::abs(y[j] - anchor_[ui][j]));
      }
      if (moved > 0.3) {
        stuck_[ui] = true;
        std::snprintf(buf, sizeof buf,
                      "sensor %s stuck at %.2f °C for %d samples while the others moved %.1f K: "
                      "left out of the estimate",
                      names[ui].c_str(), y[i], same_count_[ui], moved);
        flags_.push_back(buf);
      }
    }
    last_y_ = y;
  }

  void detectHeat(double heater_w, double dt_s) {
    const auto& prm = model_.parameters();
    char buf[200];
    // A heater that does not deliver: its efficiency falls, or its node's heat bias cancels most
    // of the reported power (whichever of the two the filter carries), for 30 s.
    int heater_bias = -1;
    for (std::size_t j = 0; j < settings_.bias_nodes.size(); ++j)
      if (settings_.bias_nodes[j] == prm.heater_node) heater_bias = n_ + 2 + static_cast<int>(j);
    if (eta_ >= 0 || heater_bias >= 0) {
      const double b = heater_bias >= 0 ? x_[heater_bias] : 0.0;
      const double delivered = (eta_ >= 0 ? x_[eta_] : 1.0) * heater_w + b;
      const bool low = heater_w > 0.5 && delivered < 0.4 * heater_w;
      heater_low_s_ = low ? heater_low_s_ + dt_s : 0.0;
      heater_ok_s_ = (heater_w <= 0.5 || delivered > 0.7 * heater_w) ? heater_ok_s_ + dt_s : 0.0;
      if (!heater_flagged_ && heater_low_s_ >= 30.0 - 1e-9) {
        heater_flagged_ = true;
        std::snprintf(buf, sizeof buf,
                      "heater delivers about %.2f W of the %.2f W it reports (for 30 s or more)",
                      std::max(0.0, delivered), heater_w);
        flags_.push_back(buf);
      } else if (heater_flagged_ && heater_ok_s_ >= 30.0 - 1e-9) {
        heater_flagged_ = false;
        flags_.push_back("heater delivers what it reports again");
      }
    }
    for (std::size_t j = 0; j < settings_.bias_nodes.size(); ++j) {
      const int node = settings_.bias_nodes[j];
      const double b = x_[n_ + 2 + static_cast<int>(j)];
      // While the heater runs (or is flagged), its node's bias is the heater's, not a load.
      if (node == prm.heater_node && (heater_flagged_ || heater_w > 0.5)) continue;
      // 0.5 W: a model 20 % off shows biases up to about 0.3 W in the simulated Test I-III.
      const bool high = std::abs(b) > 0.5;
      bias_high_s_[j] =
          high ? bias_high_s_[j] + dt_s : (std::abs(b) < 0.25 ? 0.0 : bias_high_s_[j]);
      if (!bias_flagged_[j] && bias_high_s_[j] >= 60.0 - 1e-9) {
        bias_flagged_[j] = true;
        std::snprintf(buf, sizeof buf, "heat the model does not know on %s: about %+.2f W",
                      nodeText(prm.node_names, node).c_str(), b);
        flags_.push_back(buf);
      } else if (bias_flagged_[j] && bias_high_s_[j] == 0.0) {
        bias_flagged_[j] = false;
        std::snprintf(buf, sizeof buf, "unknown heat on %s has gone",
                      nodeText(prm.node_names, node).c_str());
        flags_.push_back(buf);
      }
    }
  }

  std::shared_ptr<Cache> models_;
  Key last_key_{-1, 0};
  std::shared_ptr<const Model> last_model_;  // the last key's, held past a clear of the cache
  double key_pressure_ = -1.0;               // the pressure key_f_index_ is for (-1: none yet)
  std::int64_t key_f_index_ = 0;
  double r_ = 0.0;  // a reading's variance
  Mode mode_[2], mixed_[2];
  Vec x_, tmp_v_, dx_;
  NVec y_ = NVec::Zero(n_);
  KVec nu_;
  Mat p_, f_, tmp_m_;
  KMat s_;
  int rows_[MaxN == Eigen::Dynamic ? 64 : MaxN] = {};
  int rows_count_ = 0;

  // Detection state.
  NVec last_y_;
  std::vector<NVec> anchor_;  // per sensor: every reading when it last moved
  std::vector<int> same_count_;
  std::vector<bool> stuck_;
  double heater_low_s_ = 0.0, heater_ok_s_ = 0.0;
  bool heater_flagged_ = false;
  std::vector<int> gated_run_;   // per sensor: gated samples in a row
  std::vector<bool> gate_open_;  // per sensor: gate suspended until it agrees again
  std::vector<double> bias_high_s_;
  std::vector<bool> bias_flagged_;
};

/// Solves A X = B in place of B for a symmetric positive definite A (Cholesky, by loops: at
/// the filter's sizes they beat a blocked solver). A pivot that is not positive is floored.
/// The substitutions run a row of B at a time, every column of it at once (independent chains
/// instead of one long one per column), and multiply by each pivot's inverse (one division per
/// row, not one per row and column).
template <typename MatA, typename MatB>
void choleskySolve(MatA a, MatB& b) {
  const Eigen::Index m = a.rows();
  double inverse[64];
  TVAC_CHECK(m <= 64, "choleskySolve: at most 64 rows");
  for (Eigen::Index j = 0; j < m; ++j) {
    double d = a(j, j);
    for (Eigen::Index c = 0; c < j; ++c) d -= a(j, c) * a(j, c);
    a(j, j) = std::sqrt(std::max(d, 1e-300));
    inverse[j] = 1.0 / a(j, j);
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double v = a(i, j);
      for (Eigen::Index c = 0; c < j; ++c) v -= a(i, c) * a(j, c);
      a(i, j) = v * inverse[j];
    }
  }
  for (Eigen::Index i = 0; i < m; ++i) {  // L Y = B
    for (Eigen::Index c = 0; c < i; ++c) b.row(i) -= a(i, c) * b.row(c);
    b.row(i) *= inverse[i];
  }
  for (Eigen::Index i = m; i-- > 0;) {  // L^T X = Y
    for (Eigen::Index c = i + 1; c < m; ++c) b.row(i) -= a(c, i) * b.row(c);
    b.row(i) *= inverse[i];
  }
}

template <int M, int N, int MaxM, int MaxN>
std::vector<double> Filter<M, N, MaxM, MaxN>::smoothFinish(
    const FilterInputs& in,
    const std::vector<std::unique_ptr<KalmanT4Estimator::Impl>>& checkpoints, std::size_t block,
    std::vector<double>* sd_c, int threads) {
  const std::size_t count = in.size();
  std::vector<double> out(count, kNaN);
  if (sd_c) sd_c->assign(count, kNaN);
  if (count == 0) return out;
  // Backward (Rauch-Tung-Striebel), block by block from the last: the block's filtered states
  // again from its checkpoint, one step past its end for the transition into the next block,
  // and each step's gain (prepare: the blocks independent of each other), then the backward
  // steps through them (chain: each block needs the next one's result).
  // x_s[k] = x_f[k] + C (x_s[k+1] - x_p[k+1]), C = P_f[k] F^T P_p[k+1]^-1.
  struct Prepared {
    std::vector<Vec> xf, xp;
    std::vector<Mat> pf, c, pp;
    std::vector<double> heater, manoeuvre, dt, pressure, released_var;
    std::vector<std::uint32_t> released;
    explicit Prepared(std::size_t size, int nodes)
        : xf(size),
          xp(size),
          pf(size),
          c(size),
          pp(size),
          heater(size),
          manoeuvre(size, 0.0),
          dt(size),
          pressure(size),
          released_var(size * static_cast<std::size_t>(nodes), 0.0),
          released(size, 0) {}
  };
  const std::size_t blocks = checkpoints.size();
  auto range = [&](std::size_t b) {
    const std::size_t first = b * block;
    return std::make_pair(first, std::min(count, first + block));  // [first, last)
  };
  auto prepare = [&](std::size_t b, Prepared& w) {
    const auto [first, last] = range(b);
    const std::size_t end = std::min(count, last + 1);
    Filter f = static_cast<const Filter&>(*checkpoints[b]);
    double last_p = f.last_pressure_;
    for (std::size_t k = first; k < end; ++k) {
      const std::size_t i = k - first;
      f.forwardSample(in, k);
      w.released[i] = f.released_mask_;
      if (f.released_mask_ != 0)
        std::copy(f.released_var_.begin(), f.released_var_.end(),
                  w.released_var.begin() + static_cast<std::ptrdiff_t>(i) * n_);
      f.flags_.clear();
      if (std::isfinite(in.pressure(k))) last_p = in.pressure(k);
      w.xf[i] = f.x_;
      w.pf[i] = f.p_;
      w.heater[i] = in.heater(k);
      w.pressure[i] = last_p;  // the pressure the step into k+1 starts from, if k+1 has none
      w.dt[i] = stepInto(in, k);
      w.manoeuvre[i] = modes_ == 2 ? f.mu_[1] : 0.0;
    }
    for (std::size_t k = std::min(last, count - 1); k-- > first;) {
      // The step k -> k+1, as the forward pass took it.
      const std::size_t i = k - first;
      const double p_next = std::isfinite(in.pressure(k + 1)) ? in.pressure(k + 1) : w.pressure[i];
      f.backwardGain(
          w.xf[i], w.pf[i], w.heater[i], p_next, w.dt[i + 1], w.manoeuvre[i + 1], w.released[i + 1],
          w.released_var.data() + (i + 1) * static_cast<std::size_t>(n_), w.c[i], w.xp[i], w.pp[i]);
    }
  };
  Vec xs;
  Mat ps, scratch;
  const int t4 = n_;
  auto chain = [&](std::size_t b, const Prepared& w) {
    const auto [first, last] = range(b);
    if (b == blocks - 1) {
      xs = w.xf[last - 1 - first];
      ps = w.pf[last - 1 - first];
      out[last - 1] = xs[t4];
      if (sd_c) (*sd_c)[last - 1] = std::sqrt(std::max(ps(t4, t4), 0.0));
    }
    for (std::size_t k = std::min(last, count - 1); k-- > first;) {
      const std::size_t i = k - first;
      backwardStep(w.xf[i], w.pf[i], w.c[i], w.xp[i], w.pp[i], xs, ps, scratch);
      out[k] = xs[t4];
      if (sd_c) (*sd_c)[k] = std::sqrt(std::max(ps(t4, t4), 0.0));
    }
  };
  if (threads < 2 || blocks < 4) {
    Prepared w(block + 1, n_);
    for (std::size_t b = blocks; b-- > 0;) {
      prepare(b, w);
      chain(b, w);
    }
    reset();
    return out;
  }
  // Two threads: the j-th block from the last is prepared here for even j, by the helper for odd
  // j (into two slots it fills in turn, at most two ahead of the chain); the chain runs here.
  // The same arithmetic in the same order per block: the same numbers as one thread.
  Prepared mine(block + 1, n_);
  std::vector<Prepared> slots(2, Prepared(block + 1, n_));
  std::mutex mutex;
  std::condition_variable changed;
  std::size_t produced = 0, consumed = 0;  // the helper's blocks prepared / chained
  bool abort = false;
  std::exception_ptr error;
  std::thread helper([&] {
    try {
      for (std::size_t h = 0; 2 * h + 1 < blocks; ++h) {
        {
          std::unique_lock<std::mutex> lock(mutex);
          changed.wait(lock, [&] { return abort || consumed + 2 > h; });
          if (abort) return;
        }
        prepare(blocks - 1 - (2 * h + 1), slots[h % 2]);
        {
          std::lock_guard<std::mutex> lock(mutex);
          produced = h + 1;
        }
        changed.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      error = std::current_exception();
      abort = true;
      changed.notify_all();
    }
  });
  auto stop = [&] {
    {
      std::lock_guard<std::mutex> lock(mutex);
      abort = true;
    }
    changed.notify_all();
    if (helper.joinable()) helper.join();
  };
  try {
    for (std::size_t j = 0; j < blocks; ++j) {
      const std::size_t b = blocks - 1 - j;
      if (j % 2 == 0) {
        prepare(b, mine);
        chain(b, mine);
        continue;
      }
      const std::size_t h = j / 2;
      {
        std::unique_lock<std::mutex> lock(mutex);
        changed.wait(lock, [&] { return produced > h || error; });
        if (error) break;
      }
      chain(b, slots[h % 2]);
      {
        std::lock_guard<std::mutex> lock(mutex);
        consumed = h + 1;
      }
      changed.notify_all();
    }
  } catch (...) {
    stop();
    throw;
  }
  stop();
  if (error) std::rethrow_exception(error);
  reset();
  return out;
}

template <int M, int N, int MaxM, int MaxN>
void Filter<M, N, MaxM, MaxN>::backwardGain(const Vec& xf, const Mat& pf, double heater,
                                            double p_next, double dt_next, double manoeuvre_next,
                                            std::uint32_t released_next,
                                            const double* released_var_next, Mat& c, Vec& xp,
                                            Mat& pp) {
  const Model& d = modelAt(p_next, dt_next);
  Mat& fk = lag_f_;
  if (d.own_phi) {
    // Modes with transitions of their own (the manoeuvre's rate relaxes at its own pace): the
    // step k -> k+1 as the mixture of the modes by their probabilities after it, its moments
    // matched: x_p = sum w_j F_j x_f, Cov(x_k+1, x_k) = sum w_j F_j P_f, P_p = sum w_j (F_j P_f
    // F_j^T + Q_j + (F_j x_f - x_p)(F_j x_f - x_p)^T). (One mixed F in a plain RTS step would
    // leave out the modes' spread: P_p too small, the gain too large.)
    const double w[2] = {1.0 - manoeuvre_next, manoeuvre_next};
    Vec xj[2];
    Mat fp, fpf;
    xp.setZero();
    c.setZero();
    pp.setZero();
    for (int j = 0; j < 2; ++j) {
      fk = d.phi[j];
      if (eta_ >= 0) fk.col(eta_) += d.gamma * heater;
      xj[j].noalias() = fk * xf;
      if (eta_ < 0) xj[j] += d.gamma * heater;
      products(fk, pf, fp, fpf);
      xp += w[j] * xj[j];
      c += w[j] * fp;
      pp += w[j] * (fpf + d.q[j]);
    }
    for (int j = 0; j < 2; ++j) {
      const Vec dx = xj[j] - xp;
      pp.noalias() += w[j] * dx * dx.transpose();
    }
  } else {
    // One transition: with the IMM, the step's process noise is the mixture of the modes' by
    // their probabilities after that step (an approximation of IMM smoothing that keeps the
    // smoother a plain RTS pass).
    fk = d.phi[0];
    if (eta_ >= 0) fk.col(eta_) += d.gamma * heater;
    xp.noalias() = fk * xf;
    if (eta_ < 0) xp += d.gamma * heater;
    if (modes_ == 2) {
      lag_q_ = (1.0 - manoeuvre_next) * d.q[0] + manoeuvre_next * d.q[1];
    } else {
      lag_q_ = d.q[0];
    }
    products(fk, pf, c, pp);  // F P_f, F P_f F^T
    pp += lag_q_;
  }
  // A node the forward pass let go at k+1 (its sensor jumped) is let go here too: no covariance
  // with what came before, its variance the jump's; what the node says after the jump does not
  // flow back, what the other states say does.
  for (int j = 0; j < std::min(n_, 32); ++j) {
    if (!(released_next & (1u << j))) continue;
    c.row(j).setZero();
    pp.row(j).setZero();
    pp.col(j).setZero();
    pp(j, j) = released_var_next[j];
  }
  // C^T = P_p^-1 (F P_f): P_p = L L^T by hand, then each column by forward and back substitution
  // (the library's solver takes its blocked path for a matrix right side).
  choleskySolve(pp, c);
  c.transposeInPlace();  // P_f F^T P_p^-1
}

template <int M, int N, int MaxM, int MaxN>
void Filter<M, N, MaxM, MaxN>::backwardStep(const Vec& xf, const Mat& pf, const Mat& c,
                                            const Vec& xp, const Mat& pp, Vec& xs, Mat& ps,
                                            Mat& scratch) {
  xs = xf + c * (xs - xp);
  ps -= pp;
  scratch.noalias() = c.lazyProduct(ps);  // C (P_s - P_p)
  ps = pf;
  ps.noalias() += scratch.lazyProduct(c.transpose());
}

template <int M, int N, int MaxM, int MaxN>
void Filter<M, N, MaxM, MaxN>::lagAdvance(double dt_s, double heater_w, double pressure_kpa) {
  due_.clear();
  double last_known = pressure_kpa;
  if (lag_count_ > 0) {
    // The gain of the step from the window's newest sample into this one.
    LagStep& prev = lagAt(lag_count_ - 1);
    const double p_next = std::isfinite(pressure_kpa) ? pressure_kpa : prev.pressure;
    backwardGain(prev.xf, prev.pf, prev.heater, p_next, dt_s, modes_ == 2 ? mu_[1] : 0.0,
                 released_mask_, released_var_.data(), prev.c, prev.xp, prev.pp);
    lag_now_ += dt_s;
    if (!std::isfinite(last_known)) last_known = prev.pressure;
  } else {
    lag_now_ = 0.0;
  }
  if (lag_count_ == lag_ring_.size()) {
    // Grow the ring (doubling), its samples in order from the start.
    std::vector<LagStep> grown(std::max<std::size_t>(16, 2 * lag_ring_.size()));
    for (std::size_t i = 0; i < lag_count_; ++i) grown[i] = std::move(lagAt(i));
    lag_ring_ = std::move(grown);
    lag_first_ = 0;
  }
  LagStep& s = lagAt(lag_count_++);
  s.xf = x_;
  s.pf = p_;
  s.t = lag_now_;
  s.heater = heater_w;
  s.pressure = last_known;
  std::size_t due = 0;
  while (due < lag_count_ && lagAt(due).t <= lag_now_ - lag_s_ + 1e-9) ++due;
  lagEmit(due);
}

template <int M, int N, int MaxM, int MaxN>
void Filter<M, N, MaxM, MaxN>::lagEmit(std::size_t due) {
  due_.clear();
  if (due == 0 || lag_count_ == 0) return;
  const int t4 = n_;
  // Backward from the newest sample (its filtered state is its smoothed one given the window)
  // to the oldest due one, each due estimate taken on the way.
  due_.resize(due);
  lag_xs_ = lagAt(lag_count_ - 1).xf;
  lag_ps_ = lagAt(lag_count_ - 1).pf;
  for (std::size_t i = lag_count_; i-- > 0;) {
    if (i + 1 < lag_count_) {
      const LagStep& s = lagAt(i);
      backwardStep(s.xf, s.pf, s.c, s.xp, s.pp, lag_xs_, lag_ps_, lag_scratch_);
    }
    if (i < due)
      due_[i] = {lag_count_ - 1 - i, lag_xs_[t4], std::sqrt(std::max(lag_ps_(t4, t4), 0.0))};
  }
  lag_first_ = (lag_first_ + due) % lag_ring_.size();
  lag_count_ -= due;
}

std::unique_ptr<KalmanT4Estimator::Impl> makeImpl(const ThermalModel& model,
                                                  const KalmanSettings& settings, double period_s) {
  const int states = model.size() + 2 + static_cast<int>(settings.bias_nodes.size()) +
                     (settings.heater_efficiency_noise_per_s > 0.0 ? 1 : 0);
  constexpr int D = Eigen::Dynamic;
  // The shipped four-node models: two biases (the default), and with the heater's efficiency.
  if (model.size() == 4 && states == 8)
    return std::make_unique<Filter<8, 4>>(model, settings, period_s);
  if (model.size() == 4 && states == 9)
    return std::make_unique<Filter<9, 4>>(model, settings, period_s);
  if (states <= kSmall)
    return std::make_unique<Filter<D, D, kSmall, kSmall>>(model, settings, period_s);
  return std::make_unique<Filter<D, D, D, D>>(model, settings, period_s);
}

}  // namespace

KalmanT4Estimator::KalmanT4Estimator(const ThermalModel& model, const KalmanSettings& settings,
                                     double period_s, std::string name, double lag_s)
    : name_(std::move(name)), lag_s_(lag_s) {
  if (!(lag_s >= 0.0)) throw std::invalid_argument("Kalman filter: a lag must not be negative");
  if (!(period_s > 0.0)) throw std::invalid_argument("the Kalman filter needs a period > 0");
  // The settings table's ranges and the model's nodes: the one check (estimator/settings.h).
  if (const auto problem = kalmanSettingsProblem(settings, model.size())) {
    throw std::invalid_argument("Kalman filter: " + problem->key + " " + problem->message);
  }
  impl_ = makeImpl(model, settings, period_s);
  impl_->setLag(lag_s_);
}

KalmanT4Estimator::~KalmanT4Estimator() = default;
KalmanT4Estimator::KalmanT4Estimator(const KalmanT4Estimator& other)
    : Estimator(other), name_(other.name_), lag_s_(other.lag_s_), impl_(other.impl_->clone()) {}
KalmanT4Estimator& KalmanT4Estimator::operator=(const KalmanT4Estimator& other) {
  if (this != &other) {
    name_ = other.name_;
    lag_s_ = other.lag_s_;
    impl_ = other.impl_->clone();
  }
  return *this;
}

double KalmanT4Estimator::step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                               double pressure_kpa) {
  return stepAfter(impl_->period(), heater_w, node_c, pressure_kpa);
}
double KalmanT4Estimator::stepAfter(double dt_s, double heater_w,
                                    const Eigen::Ref<const Eigen::VectorXd>& node_c,
                                    double pressure_kpa) {
  const double t4 = impl_->stepAfter(dt_s, heater_w, node_c, pressure_kpa);
  if (lag_s_ <= 0.0) return t4;
  const auto& due = impl_->lagged();
  return due.empty() ? kNaN : due.back().t4_c;
}
double KalmanT4Estimator::sd() const {
  if (lag_s_ > 0.0) {
    const auto& due = impl_->lagged();
    return due.empty() ? kNaN : due.back().sd_c;
  }
  return impl_->started() ? std::sqrt(std::max(impl_->t4Variance(), 0.0)) : kNaN;
}
const std::vector<Estimator::Lagged>& KalmanT4Estimator::lagged() const { return impl_->lagged(); }
void KalmanT4Estimator::finishLagged() { impl_->finishLagged(); }
void KalmanT4Estimator::reset() { impl_->reset(); }
std::vector<std::string> KalmanT4Estimator::takeFlags() { return impl_->takeFlags(); }
Eigen::VectorXd KalmanT4Estimator::state() const { return impl_->state(); }
Eigen::MatrixXd KalmanT4Estimator::covariance() const { return impl_->covariance(); }
Eigen::VectorXd KalmanT4Estimator::innovation() const { return impl_->innovation(); }
Eigen::MatrixXd KalmanT4Estimator::innovationCovariance() const {
  return impl_->innovationCovariance();
}
KalmanT4Estimator::Discrete KalmanT4Estimator::discreteAt(double pressure_kpa) const {
  return impl_->discrete(pressure_kpa, impl_->period());
}
KalmanT4Estimator::Discrete KalmanT4Estimator::discreteAt(double pressure_kpa, double dt_s) const {
  return impl_->discrete(pressure_kpa, dt_s);
}
Eigen::MatrixXd KalmanT4Estimator::transition(const Discrete& d, double heater_w) const {
  return impl_->transition(d, heater_w);
}
Eigen::VectorXd KalmanT4Estimator::inputTerm(const Discrete& d, double heater_w) const {
  return impl_->inputTerm(d, heater_w);
}
void KalmanT4Estimator::predict(double heater_w, double pressure_kpa) {
  impl_->predictOver(impl_->period(), heater_w, pressure_kpa);
}
void KalmanT4Estimator::predictOver(double dt_s, double heater_w, double pressure_kpa) {
  impl_->predictOver(dt_s, heater_w, pressure_kpa);
}
void KalmanT4Estimator::measure(const Eigen::VectorXd& y, double heater_w) {
  impl_->measure(y, heater_w);
}
bool KalmanT4Estimator::update(const Eigen::VectorXd& y) { return impl_->updateOnly(y); }
void KalmanT4Estimator::initialise(const Eigen::VectorXd& y) { impl_->initialise(y); }
bool KalmanT4Estimator::initialised() const { return impl_->started(); }
std::size_t KalmanT4Estimator::gatedReadings() const { return impl_->gated(); }
int KalmanT4Estimator::efficiencyIndex() const { return impl_->eta(); }
std::vector<double> KalmanT4Estimator::modeProbabilities() const { return impl_->mu(); }

std::vector<double> smoothT4(const ThermalModel& model, const KalmanSettings& settings,
                             double period_s, const FilterInputs& samples,
                             std::vector<double>* sd_c, std::vector<SampleFlag>* flags,
                             int threads) {
  // The same passes as a KalmanSmoother fed these samples, over the caller's inputs (no copy).
  KalmanSmoother smoother(model, settings, period_s, samples.size(), false);
  for (std::size_t k = 0; k < samples.size(); ++k) smoother.forwardOne(samples, k);
  return smoother.backward(samples, sd_c, flags, threads);
}

KalmanSmoother::KalmanSmoother(const ThermalModel& model, const KalmanSettings& settings,
                               double period_s, std::size_t expected_samples)
    : KalmanSmoother(model, settings, period_s, expected_samples, true) {}

KalmanSmoother::KalmanSmoother(const ThermalModel& model, const KalmanSettings& settings,
                               double period_s, std::size_t expected_samples, bool keeps_inputs)
    : forward_(model, settings, period_s, "the smoother's forward pass"),
      inputs_(model.size()),
      block_(std::max<std::size_t>(16, static_cast<std::size_t>(std::ceil(
                                           std::sqrt(static_cast<double>(expected_samples)))))) {
  if (keeps_inputs) inputs_.reserve(expected_samples);
  checkpoints_.reserve(expected_samples / block_ + 1);
}

KalmanSmoother::~KalmanSmoother() = default;

void KalmanSmoother::push(double dt_s, double heater_w, const double* node_c, double pressure_kpa) {
  TVAC_CHECK(!finished_, "KalmanSmoother: a sample pushed after finish()");
  inputs_.push(dt_s, heater_w, node_c, pressure_kpa);
  forwardOne(inputs_, inputs_.size() - 1);
}

void KalmanSmoother::forwardOne(const FilterInputs& in, std::size_t k) {
  forward_.impl_->smoothPush(in, k, block_, checkpoints_);
  for (auto& text : forward_.impl_->takeFlags()) flags_.push_back({k, std::move(text)});
}

std::vector<double> KalmanSmoother::finish(std::vector<double>* sd_c,
                                           std::vector<SampleFlag>* flags, int threads) {
  return backward(inputs_, sd_c, flags, threads);
}

std::vector<double> KalmanSmoother::backward(const FilterInputs& in, std::vector<double>* sd_c,
                                             std::vector<SampleFlag>* flags, int threads) {
  TVAC_CHECK(!finished_, "KalmanSmoother: finish() twice");
  finished_ = true;
  auto out = forward_.impl_->smoothFinish(in, checkpoints_, block_, sd_c, threads);
  if (flags) flags->insert(flags->end(), flags_.begin(), flags_.end());
  return out;
}

}  // namespace tvac::estimator
