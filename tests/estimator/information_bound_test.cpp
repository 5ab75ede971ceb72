// The Cramér-Rao bound on T4 after a corner (docs/estimator.md, section 8.7), against a second
// computation: a Kalman filter over (nodes, T4) with no process noise, T4's prior diffuse and the
// nodes' prior the bound's, whose T4 variance after the same readings is that bound (for a
// linear Gaussian model the information filter and the covariance filter agree).

#include "estimator/information_bound.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <unsupported/Eigen/MatrixFunctions>

#include "estimator/io/model_file.h"

namespace tvac::estimator {
namespace {

double filterSd(const ThermalParameters& model, double pressure_kpa, double period_s, double sigma,
                double prior_sd, double seconds) {
  const auto sys = airLinkedSystem(model, model.air_law.value_or(AirLaw{}).factor(pressure_kpa));
  const int n = static_cast<int>(sys.a.rows());
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + 1, n + 1);
  aug.topLeftCorner(n, n) = sys.a;
  aug.block(0, n, n, 1) = sys.b.col(1);
  const Eigen::MatrixXd f = (aug * period_s).exp();  // T4 holds: the last row stays [0 1]
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(n + 1, n + 1);
  for (int i = 0; i < n; ++i) p(i, i) = prior_sd * prior_sd;
  p(n, n) = 1e10;  // diffuse
  const Eigen::MatrixXd h = Eigen::MatrixXd::Identity(n, n + 1);
  const Eigen::MatrixXd r = sigma * sigma * Eigen::MatrixXd::Identity(n, n);
  for (int k = 1; k * period_s <= seconds + 1e-9; ++k) {
    p = f * p * f.transpose();
    const Eigen::MatrixXd s = h * p * h.transpose() + r;
    const Eigen::MatrixXd gain = p * h.transpose() * s.inverse();
    p = (Eigen::MatrixXd::Identity(n + 1, n + 1) - gain * h) * p;
    p = 0.5 * (p + p.transpose());
  }
  return std::sqrt(p(n, n));
}

TEST(InformationBound, IsWhatAFilterWithTheTrueModelAndNoProcessNoiseReaches) {
  const auto model = defaultModelFile().model.parameters();
  const std::vector<double> after = {60.0, 100.0, 160.0, 300.0};
  for (const double pressure : {20.0, 100.0}) {
    for (const double period : {4.0, 1.0}) {
      for (const double prior : {0.1, 1e-3}) {
        const auto bound = t4BoundSd(model, pressure, period, 0.1, prior, after);
        ASSERT_EQ(bound.size(), after.size());
        for (std::size_t i = 0; i < after.size(); ++i) {
          const double kf = filterSd(model, pressure, period, 0.1, prior, after[i]);
          EXPECT_NEAR(bound[i], kf, 2e-3 * kf) << pressure << " kPa, " << period << " s, prior "
                                               << prior << ", " << after[i] << " s";
          if (i > 0) {
            EXPECT_LT(bound[i], bound[i - 1]);  // more readings, more information
          }
        }
      }
    }
  }
}

// Issue #24's independent figures for this payload at 20 kPa, 4 s frames, 0.1 K sensors:
// 7.3 / 3.6 / 1.9 K after 60 / 100 / 160 s with the nodes known to one reading, 3.6 / 1.7 /
// 0.8 K with them known exactly. The bound falls with sqrt of the frames' rate and grows with
// the sensors' noise in proportion.
TEST(InformationBound, MatchesTheIndependentCheckAndScalesAsTheInformationDoes) {
  const auto model = defaultModelFile().model.parameters();
  const std::vector<double> after = {60.0, 100.0, 160.0};
  const auto reading = t4BoundSd(model, 20.0, 4.0, 0.1, 0.1, after);
  const auto exact = t4BoundSd(model, 20.0, 4.0, 0.1, 0.0, after);
  const double want_reading[] = {7.3, 3.6, 1.9}, want_exact[] = {3.6, 1.7, 0.8};
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_NEAR(reading[i], want_reading[i], 0.06 * want_reading[i]) << after[i] << " s";
    EXPECT_NEAR(exact[i], want_exact[i], 0.08 * want_exact[i]) << after[i] << " s";
  }
  for (const double pressure : {20.0, 100.0}) {
    for (const double period : {4.0, 1.0}) {
      const auto r = t4BoundSd(model, pressure, period, 0.1, 0.1, {60.0, 100.0, 160.0, 300.0});
      const auto x = t4BoundSd(model, pressure, period, 0.1, 0.0, {60.0, 100.0, 160.0, 300.0});
      std::printf(
          "%5.0f kPa, %.0f s frames: sd(T4) after 60/100/160/300 s %.2f / %.2f / %.2f / "
          "%.2f K (nodes known to one reading), %.2f / %.2f / %.2f / %.2f K (exactly)\n",
          pressure, period, r[0], r[1], r[2], r[3], x[0], x[1], x[2], x[3]);
    }
  }
  // What it puts into an RMSE scored from 60 s after the corner (Test I's settle window starts
  // about there) over the next 20 minutes: the root of the bound's mean square.
  std::vector<double> window;
  for (double t = 60.0; t <= 1260.0; t += 4.0) window.push_back(t);
  for (const double prior : {0.1, 0.0}) {
    const auto b = t4BoundSd(model, 20.0, 4.0, 0.1, prior, window);
    double ms = 0.0;
    for (const double v : b) ms += v * v / static_cast<double>(b.size());
    std::printf("20 kPa, 4 s frames, nodes known %s: the bound's RMS over 60-1260 s %.2f K\n",
                prior > 0.0 ? "to one reading" : "exactly", std::sqrt(ms));
    EXPECT_LT(std::sqrt(ms), 3.0);  // the bound does not force Test I's 3 K
  }
  const auto noisy = t4BoundSd(model, 20.0, 4.0, 0.2, 0.0, after);
  for (std::size_t i = 0; i < after.size(); ++i) EXPECT_NEAR(noisy[i], 2.0 * exact[i], 1e-9);
  EXPECT_THROW(t4BoundSd(model, 20.0, 0.0, 0.1, 0.1, after), std::invalid_argument);
  EXPECT_THROW(t4BoundSd(model, 20.0, 4.0, 0.1, 0.1, {100.0, 60.0}), std::invalid_argument);
  EXPECT_TRUE(std::isinf(t4BoundSd(model, 20.0, 4.0, 0.1, 0.1, {2.0})[0]));  // no reading yet
}

}  // namespace
}  // namespace tvac::estimator
