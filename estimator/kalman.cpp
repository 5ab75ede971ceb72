#include "estimator/kalman.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "estimator/settings.h"

namespace tvac::estimator {
namespace {

/// A reading is gated at most this many samples in a row: a garbled frame is one sample; a
/// sensor that stays off its prediction is telling the filter something (a failing heater).
constexpr int kGateRun = 2;

}  // namespace

KalmanT4Estimator::KalmanT4Estimator(const ThermalModel& model, const KalmanSettings& settings,
                                     double period_s, std::string name)
    : name_(std::move(name)),
      model_(model),
      settings_(settings),
      law_(model.parameters().air_law.value_or(AirLaw{settings.pressure_exponent, 0.0})),
      period_s_(period_s),
      n_(model.size()) {
  if (!(period_s > 0.0)) throw std::invalid_argument("the Kalman filter needs a period > 0");
  // The settings table's ranges and the model's nodes: the one check (estimator/settings.h).
  if (const auto problem = kalmanSettingsProblem(settings, n_)) {
    throw std::invalid_argument("Kalman filter: " + problem->key + " " + problem->message);
  }
  m_ = n_ + 2 + static_cast<int>(settings.bias_nodes.size());
  if (settings.heater_efficiency_noise_per_s > 0.0) eta_ = m_++;
  modes_.resize(settings.manoeuvre_rate_noise_k2_per_s3 > 0.0 ? 2 : 1);
  switch_probability_ = 1.0 - std::exp(-settings.mode_switch_per_s * period_s);
  r_ = Eigen::MatrixXd::Identity(n_, n_) * settings.sensor_noise_c * settings.sensor_noise_c;
  reset();
}

void KalmanT4Estimator::reset() {
  started_ = false;
  x_ = Eigen::VectorXd::Zero(m_);
  p_ = Eigen::MatrixXd::Zero(m_, m_);
  nu_ = Eigen::VectorXd::Zero(n_);
  s_ = Eigen::MatrixXd::Identity(n_, n_);
  for (auto& mode : modes_) mode = {x_, p_, nu_, s_};
  mu_.assign(modes_.size(), 1.0 / static_cast<double>(modes_.size()));
  last_heater_ = 0.0;
  last_pressure_ = std::numeric_limits<double>::quiet_NaN();
  last_y_ = Eigen::VectorXd::Constant(n_, std::numeric_limits<double>::quiet_NaN());
  anchor_.assign(static_cast<std::size_t>(n_), last_y_);
  same_count_.assign(static_cast<std::size_t>(n_), 0);
  stuck_.assign(static_cast<std::size_t>(n_), false);
  heater_low_ = heater_ok_ = 0;
  heater_flagged_ = false;
  gated_run_.assign(static_cast<std::size_t>(n_), 0);
  gate_open_.assign(static_cast<std::size_t>(n_), false);
  gated_total_ = 0;
  bias_high_.assign(settings_.bias_nodes.size(), 0);
  bias_flagged_.assign(settings_.bias_nodes.size(), false);
  flags_.clear();
}

std::vector<std::string> KalmanT4Estimator::takeFlags() {
  std::vector<std::string> out;
  out.swap(flags_);
  return out;
}

void KalmanT4Estimator::detectStuck(const Eigen::VectorXd& y) {
  // A live sensor with 0.1 K noise on a 1/16 K grid repeats its last reading with a probability
  // of about 0.18, nine times in a row about 2e-7: once in some thousand 25-minute runs of four
  // sensors at 1 s. Nine repeats at 4 s frames are 36 s, inside the 40 s the suite asks for.
  constexpr int kStuckRepeats = 9;
  const auto& names = model_.parameters().node_names;
  char buf[200];
  // A sensor that sticks: exactly the same reading kStuckRepeats times or more while another
  // sensor has moved by more than 0.3 K since it stood still. (Quantised sensors repeat in a soak,
  // but then the others stand still too; the nodes are coupled too tightly for one to stay put
  // alone.)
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

void KalmanT4Estimator::detectHeat(double heater_w) {
  const auto& prm = model_.parameters();
  char buf[200];
  const int per_30s = std::max(1, static_cast<int>(std::ceil(30.0 / period_s_)));
  // A heater that does not deliver: its efficiency falls, or its node's heat bias cancels most
  // of the reported power (whichever of the two the filter carries).
  int heater_bias = -1;
  for (std::size_t j = 0; j < settings_.bias_nodes.size(); ++j)
    if (settings_.bias_nodes[j] == prm.heater_node) heater_bias = n_ + 2 + static_cast<int>(j);
  if (eta_ >= 0 || heater_bias >= 0) {
    const double b = heater_bias >= 0 ? x_[heater_bias] : 0.0;
    const double delivered = (eta_ >= 0 ? x_[eta_] : 1.0) * heater_w + b;
    const bool low = heater_w > 0.5 && delivered < 0.4 * heater_w;
    heater_low_ = low ? heater_low_ + 1 : 0;
    heater_ok_ = (heater_w <= 0.5 || delivered > 0.7 * heater_w) ? heater_ok_ + 1 : 0;
    if (!heater_flagged_ && heater_low_ >= per_30s) {
      heater_flagged_ = true;
      std::snprintf(buf, sizeof buf,
                    "heater delivers about %.2f W of the %.2f W it reports (for 30 s or more)",
                    std::max(0.0, delivered), heater_w);
      flags_.push_back(buf);
    } else if (heater_flagged_ && heater_ok_ >= per_30s) {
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
    bias_high_[j] = high ? bias_high_[j] + 1 : (std::abs(b) < 0.25 ? 0 : bias_high_[j]);
    if (!bias_flagged_[j] && bias_high_[j] >= 2 * per_30s) {
      bias_flagged_[j] = true;
      std::snprintf(buf, sizeof buf, "heat the model does not know on %s: about %+.2f W",
                    prm.node_names[static_cast<std::size_t>(node)].c_str(), b);
      flags_.push_back(buf);
    } else if (bias_flagged_[j] && bias_high_[j] == 0) {
      bias_flagged_[j] = false;
      std::snprintf(buf, sizeof buf, "unknown heat on %s has gone",
                    prm.node_names[static_cast<std::size_t>(node)].c_str());
      flags_.push_back(buf);
    }
  }
}

const KalmanT4Estimator::Discrete& KalmanT4Estimator::discreteAt(double pressure_kpa) {
  const double f = std::isfinite(pressure_kpa) ? law_.factor(pressure_kpa) : 1.0;
  if (discrete_.f > 0.0 && std::abs(f - discrete_.f) <= 0.002 * discrete_.f) return discrete_;
  const auto& prm = model_.parameters();
  const int m = m_;
  const auto payload = airLinkedSystem(prm, f);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(m, m);
  a.topLeftCorner(n_, n_) = payload.a;
  a.block(0, n_, n_, 1) = payload.b.col(1);  // T4, now a state
  a(n_, n_ + 1) = 1.0;
  if (settings_.rate_decay_s > 0.0) a(n_ + 1, n_ + 1) = -1.0 / settings_.rate_decay_s;
  for (std::size_t j = 0; j < settings_.bias_nodes.size(); ++j) {
    const int node = settings_.bias_nodes[j];
    a(node, n_ + 2 + static_cast<int>(j)) = 1.0 / prm.capacity_j_per_k[node];
  }
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(m, 1);
  b.topRows(n_) = payload.b.col(0);
  const Eigen::MatrixXd zoh = zeroOrderHold(a, b, period_s_);
  discrete_.f = f;
  discrete_.phi = zoh.leftCols(m);
  discrete_.gamma = zoh.col(m);
  // Van Loan: exp([[-A, Qc], [0, A^T]] T) = [[., M12], [0, M22]]; Phi = M22^T, Q = Phi M12.
  discrete_.q.clear();
  for (std::size_t mode = 0; mode < modes_.size(); ++mode) {
    Eigen::MatrixXd qc = Eigen::MatrixXd::Zero(m, m);
    for (int i = 0; i < n_; ++i) qc(i, i) = settings_.node_noise_k2_per_s;
    qc(n_ + 1, n_ + 1) =
        mode == 0 ? settings_.rate_noise_k2_per_s3 : settings_.manoeuvre_rate_noise_k2_per_s3;
    for (int j = n_ + 2; j < n_ + 2 + static_cast<int>(settings_.bias_nodes.size()); ++j)
      qc(j, j) = settings_.bias_noise_w2_per_s;
    if (eta_ >= 0) qc(eta_, eta_) = settings_.heater_efficiency_noise_per_s;
    Eigen::MatrixXd vl = Eigen::MatrixXd::Zero(2 * m, 2 * m);
    vl.topLeftCorner(m, m) = -a;
    vl.topRightCorner(m, m) = qc;
    vl.bottomRightCorner(m, m) = a.transpose();
    const Eigen::MatrixXd e = (vl * period_s_).exp();
    const Eigen::MatrixXd q = discrete_.phi * e.topRightCorner(m, m);
    discrete_.q.push_back(0.5 * (q + q.transpose()));
  }
  return discrete_;
}

void KalmanT4Estimator::initialise(const Eigen::VectorXd& y) {
  x_ = Eigen::VectorXd::Zero(m_);
  p_ = Eigen::MatrixXd::Zero(m_, m_);
  for (int i = 0; i < n_; ++i) {
    x_[i] = std::isfinite(y[i]) ? y[i] : y.array().isFinite().select(y, 0.0).sum() / n_;
    p_(i, i) = settings_.sensor_noise_c * settings_.sensor_noise_c;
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
  for (auto& mode : modes_) {
    mode.x = x_;
    mode.p = p_;
  }
  mu_.assign(modes_.size(), 1.0 / static_cast<double>(modes_.size()));
  started_ = true;
}

Eigen::MatrixXd KalmanT4Estimator::transition(const Discrete& d, double heater_w) const {
  if (eta_ < 0) return d.phi;
  Eigen::MatrixXd f = d.phi;
  f.col(eta_) += d.gamma * heater_w;  // x[k+1] = phi x[k] + gamma u eta[k]
  return f;
}

Eigen::VectorXd KalmanT4Estimator::inputTerm(const Discrete& d, double heater_w) const {
  if (eta_ >= 0) return Eigen::VectorXd::Zero(m_);
  return d.gamma * heater_w;
}

void KalmanT4Estimator::predict(double heater_w, double pressure_kpa) {
  const auto& d = discreteAt(pressure_kpa);
  const Eigen::MatrixXd f = transition(d, heater_w);
  const Eigen::VectorXd u = inputTerm(d, heater_w);
  if (modes_.size() == 2) {
    // Mixing: each mode starts this step from the mixture of where the modes could have come
    // from, weighted by the Markov switch (symmetric, probability `switch_probability_`).
    const double sw = switch_probability_;
    const double pij[2][2] = {{1.0 - sw, sw}, {sw, 1.0 - sw}};
    std::vector<Mode> mixed = modes_;
    std::vector<double> c(2, 0.0);
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i) c[j] += pij[i][j] * mu_[i];
      mixed[j].x.setZero();
      for (int i = 0; i < 2; ++i) mixed[j].x += pij[i][j] * mu_[i] / c[j] * modes_[i].x;
      mixed[j].p.setZero();
      for (int i = 0; i < 2; ++i) {
        const Eigen::VectorXd dx = modes_[i].x - mixed[j].x;
        mixed[j].p += pij[i][j] * mu_[i] / c[j] * (modes_[i].p + dx * dx.transpose());
      }
    }
    modes_ = std::move(mixed);
    mu_ = c;  // the predicted mode probabilities, until the update weighs them
  }
  for (std::size_t j = 0; j < modes_.size(); ++j) {
    auto& mode = modes_[j];
    mode.x = f * mode.x + u;
    mode.p = f * mode.p * f.transpose() + d.q[j];
  }
  combine();
}

double KalmanT4Estimator::updateMode(Mode& mode, const std::vector<int>& rows,
                                     const Eigen::VectorXd& y) {
  const int k = static_cast<int>(rows.size());
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(k, m_);
  Eigen::VectorXd z(k);
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(k, k);
  for (int j = 0; j < k; ++j) {
    const int row = rows[static_cast<std::size_t>(j)];
    h(j, row) = 1.0;
    z[j] = y[row];
    r(j, j) = r_(row, row);
  }
  mode.nu = z - h * mode.x;
  mode.s = h * mode.p * h.transpose() + r;
  const Eigen::LLT<Eigen::MatrixXd> llt(mode.s);
  const Eigen::MatrixXd gain = llt.solve(h * mode.p).transpose();  // P H^T S^-1
  mode.x += gain * mode.nu;
  // Joseph form: stays symmetric and positive.
  const Eigen::MatrixXd i_kh = Eigen::MatrixXd::Identity(m_, m_) - gain * h;
  mode.p = i_kh * mode.p * i_kh.transpose() + gain * r * gain.transpose();
  // log N(nu; 0, S), up to the constant every mode shares.
  const Eigen::MatrixXd l = llt.matrixL();
  return -0.5 * mode.nu.dot(llt.solve(mode.nu)) - l.diagonal().array().log().sum();
}

bool KalmanT4Estimator::update(const Eigen::VectorXd& y) {
  // Only the finite readings: a sensor that dropped out is left out of this update.
  std::vector<int> rows;
  const auto& names = model_.parameters().node_names;
  char buf[200];
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (!std::isfinite(y[i]) || stuck_[ui]) continue;
    // The gate, on the prediction every mode shares (their mixture).
    const double sd = std::sqrt(p_(i, i) + r_(i, i));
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
      std::snprintf(buf, sizeof buf, "%s taken again after %d gated reading%s%s", names[ui].c_str(),
                    gated_run_[ui], gated_run_[ui] == 1 ? "" : "s",
                    gated_run_[ui] >= kGateRun
                        ? " (it stayed off: the payload changed, not a garbled reading; no gate "
                          "for it until it agrees again)"
                        : "");
      flags_.push_back(buf);
      gate_open_[ui] = gated_run_[ui] >= kGateRun;
      gated_run_[ui] = 0;
    }
    rows.push_back(i);
  }
  if (rows.empty()) return false;
  std::vector<double> log_l(modes_.size());
  for (std::size_t j = 0; j < modes_.size(); ++j) log_l[j] = updateMode(modes_[j], rows, y);
  if (modes_.size() == 2) {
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

void KalmanT4Estimator::combine() {
  if (modes_.size() == 1) {
    x_ = modes_[0].x;
    p_ = modes_[0].p;
    nu_ = modes_[0].nu;
    s_ = modes_[0].s;
    return;
  }
  x_ = mu_[0] * modes_[0].x + mu_[1] * modes_[1].x;
  p_.setZero();
  for (std::size_t j = 0; j < 2; ++j) {
    const Eigen::VectorXd dx = modes_[j].x - x_;
    p_ += mu_[j] * (modes_[j].p + dx * dx.transpose());
  }
  const auto& top = modes_[mu_[1] > mu_[0] ? 1 : 0];
  nu_ = top.nu;
  s_ = top.s;
}

void KalmanT4Estimator::measure(const Eigen::VectorXd& y, double heater_w) {
  detectStuck(y);
  update(y);
  detectHeat(heater_w);
}

double KalmanT4Estimator::step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                               double pressure_kpa) {
  const Eigen::VectorXd y = node_c;
  if (!started_) {
    initialise(y);
    last_y_ = y;
    anchor_.assign(static_cast<std::size_t>(n_), y);
  } else {
    predict(last_heater_, std::isfinite(pressure_kpa) ? pressure_kpa : last_pressure_);
    measure(y, last_heater_);
  }
  last_heater_ = heater_w;
  if (std::isfinite(pressure_kpa)) last_pressure_ = pressure_kpa;
  return x_[n_];
}

std::vector<double> smoothT4(const ThermalModel& model, const KalmanSettings& settings,
                             double period_s, const std::vector<FilterInput>& samples,
                             std::vector<double>* sd_c, std::vector<SampleFlag>* flags) {
  const std::size_t count = samples.size();
  std::vector<double> out(count, std::numeric_limits<double>::quiet_NaN());
  if (sd_c) sd_c->assign(count, std::numeric_limits<double>::quiet_NaN());
  if (count == 0) return out;
  KalmanT4Estimator kf(model, settings, period_s, "the smoother's forward pass");
  const int t4 = model.size();  // the T4 state's index
  std::vector<Eigen::VectorXd> xf(count);
  std::vector<Eigen::MatrixXd> pf(count);
  // The discrete models used forward (few: one per pressure step of 0.2 %), and which one took
  // each step k -> k+1; the backward pass uses exactly the same.
  std::vector<KalmanT4Estimator::Discrete> models;
  std::vector<std::uint32_t> model_of(count, 0);
  // With the IMM, the backward pass takes each step's process noise as the mixture of the modes'
  // by their probabilities after that step (an approximation of IMM smoothing that keeps the
  // smoother a plain RTS pass): the manoeuvre mode's weight per step.
  std::vector<double> manoeuvre(count, 0.0);
  double last_p = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < count; ++k) {
    const auto& s = samples[k];
    if (k == 0) {
      kf.step(s.heater_w, s.node_c, s.pressure_kpa);
    } else {
      const double p = std::isfinite(s.pressure_kpa) ? s.pressure_kpa : last_p;
      kf.predict(samples[k - 1].heater_w, p);
      const auto& d = kf.discreteAt(p);
      if (models.empty() || models.back().f != d.f) models.push_back(d);
      model_of[k - 1] = static_cast<std::uint32_t>(models.size() - 1);
      kf.measure(s.node_c, samples[k - 1].heater_w);
      if (kf.modeProbabilities().size() == 2) manoeuvre[k - 1] = kf.modeProbabilities()[1];
    }
    if (std::isfinite(s.pressure_kpa)) last_p = s.pressure_kpa;
    xf[k] = kf.state();
    pf[k] = kf.covariance();
    for (auto& text : kf.takeFlags()) {
      if (flags) flags->push_back({k, std::move(text)});
    }
  }
  // Backward pass (Rauch-Tung-Striebel): x_s[k] = x_f[k] + C (x_s[k+1] - x_p[k+1]),
  // C = P_f[k] Phi^T P_p[k+1]^-1, with the prediction recomputed from the filtered state.
  Eigen::VectorXd xs = xf[count - 1];
  Eigen::MatrixXd ps = pf[count - 1];
  out[count - 1] = xs[t4];
  if (sd_c) (*sd_c)[count - 1] = std::sqrt(ps(t4, t4));
  for (std::size_t k = count - 1; k-- > 0;) {
    const auto& d = models[model_of[k]];
    const Eigen::MatrixXd f = kf.transition(d, samples[k].heater_w);
    const Eigen::VectorXd xp = f * xf[k] + kf.inputTerm(d, samples[k].heater_w);
    const Eigen::MatrixXd q =
        d.q.size() == 2 ? Eigen::MatrixXd((1.0 - manoeuvre[k]) * d.q[0] + manoeuvre[k] * d.q[1])
                        : d.q[0];
    const Eigen::MatrixXd pp = f * pf[k] * f.transpose() + q;
    const Eigen::MatrixXd c = pp.llt().solve(f * pf[k]).transpose();  // P_f F^T P_p^-1
    xs = xf[k] + c * (xs - xp);
    ps = pf[k] + c * (ps - pp) * c.transpose();
    out[k] = xs[t4];
    if (sd_c) (*sd_c)[k] = std::sqrt(std::max(ps(t4, t4), 0.0));
  }
  return out;
}

}  // namespace tvac::estimator
