// The Kalman filter's algebra against a reference written the textbook way (issue #31): dense
// H, the Joseph form, an explicit inverse of S, every matrix a MatrixXd. The filter runs on
// fixed-size types with H as a row selection and P -= G G^T (G = P H^T L^-T); both take the
// filter's own discrete model, so what is compared is the predict and update arithmetic.

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <random>

#include "estimator/kalman.h"

namespace tvac::estimator {
namespace {

struct Reference {
  Eigen::VectorXd x;
  Eigen::MatrixXd p;
  void predict(const KalmanT4Estimator& kf, const KalmanT4Estimator::Discrete& d, double u) {
    const Eigen::MatrixXd f = kf.transition(d, u);
    x = f * x + kf.inputTerm(d, u);
    p = f * p * f.transpose() + d.q[0];
  }
  void update(const Eigen::VectorXd& y, double r) {
    const int n = static_cast<int>(y.size()), m = static_cast<int>(x.size());
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, m);
    h.leftCols(n).setIdentity();
    const Eigen::MatrixXd rm = r * Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd s = h * p * h.transpose() + rm;
    const Eigen::MatrixXd k = p * h.transpose() * s.inverse();
    x += k * (y - h * x);
    const Eigen::MatrixXd a = Eigen::MatrixXd::Identity(m, m) - k * h;
    p = a * p * a.transpose() + k * rm * k.transpose();
  }
};

void compareOnAFlight(KalmanSettings s, double dt_s) {
  s.manoeuvre_rate_noise_k2_per_s3 = 0.0;  // one mode: the reference's textbook filter
  s.gate_sd = 0.0;                         // no reading left out
  const auto model = ThermalModel::paperTable3();
  KalmanT4Estimator kf(model, s, dt_s, "kalman");
  const double pressure = 50.0;  // constant: one discrete model
  const auto d = kf.discreteAt(pressure, dt_s);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  Reference ref;
  double last_u = 0.0, worst_x = 0.0, worst_p = 0.0;
  for (int k = 0; k < 2000; ++k) {
    // Air falling 60 K over the flight, the payload behind it, the heater on and off.
    const double t = k * dt_s;
    const double air = 20.0 - 60.0 * std::min(1.0, t / 1500.0);
    Eigen::VectorXd y(4);
    for (int i = 0; i < 4; ++i)
      y[i] = air + (3 - i) * 2.0 + 10.0 * std::exp(-t / 900.0) + noise(rng);
    const double u = (k / 150) % 2 == 0 ? 0.0 : 2.0;
    kf.stepAfter(dt_s, u, y, pressure);
    if (k == 0) {
      ref.x = kf.state();
      ref.p = kf.covariance();
    } else {
      ref.predict(kf, d, last_u);
      ref.update(y, s.sensor_noise_c * s.sensor_noise_c);
    }
    last_u = u;
    worst_x = std::max(worst_x, (kf.state() - ref.x).cwiseAbs().maxCoeff());
    worst_p = std::max(worst_p, (kf.covariance() - ref.p).cwiseAbs().maxCoeff());
  }
  std::printf("dt %.0f s: largest difference, state %.2e, covariance %.2e\n", dt_s, worst_x,
              worst_p);
  EXPECT_LT(worst_x, 1e-9) << "state";
  EXPECT_LT(worst_p, 1e-9) << "covariance";
}

TEST(KalmanReference, TheFixedSizeFilterAgreesWithTheJosephFormOnAFlight) {
  compareOnAFlight(KalmanSettings{}, 1.0);
  compareOnAFlight(KalmanSettings{}, 4.0);
}

TEST(KalmanReference, TheHeaterEfficiencyStateAndTheDynamicPathAgreeToo) {
  KalmanSettings eta;
  eta.heater_efficiency_noise_per_s = 1e-4;  // nine states: the other fixed size
  compareOnAFlight(eta, 1.0);
  KalmanSettings one_bias;
  one_bias.bias_nodes = {1};  // seven states: the bounded path
  compareOnAFlight(one_bias, 1.0);
}

}  // namespace
}  // namespace tvac::estimator
