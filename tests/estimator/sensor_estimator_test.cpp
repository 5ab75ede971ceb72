#include "estimator/sensor_estimator.h"

#include <gtest/gtest.h>

#include <random>

namespace tvac::estimator {
namespace {

TEST(SensorEstimator, PhysicalVariantUsesTheDerivedWeights) {
  const auto m = ThermalModel::paperTable3();
  const auto s = makeSensorEstimator(SensorVariant::kPhysical, m);
  const double b = 1.0 / (2.63e-4 + 7.28e-3 + 2.00e-2 + 8.63e-2);
  EXPECT_NEAR(b, 8.784, 0.001);  // ESTIMATOR.md: -b = 8.784 K/W in the paper's signs
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(s.disturbance_weight_k_per_w[i], b);
  EXPECT_NEAR(s.temperature_weight.sum(), 1.0, 1e-15);
  EXPECT_NEAR(s.temperature_weight[3], 0.758, 0.001);  // the surface carries the estimate
  EXPECT_NEAR(s.temperature_weight[0], 0.002, 0.001);
}

TEST(SensorEstimator, PhysicalVariantIsExactForTrueDisturbances) {
  // d_i = g_i4 (T4 - y_i) for any y: the estimate must return T4.
  const auto m = ThermalModel::paperTable3();
  const auto s = makeSensorEstimator(SensorVariant::kPhysical, m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-60.0, 40.0);
  for (int trial = 0; trial < 100; ++trial) {
    const double t4 = u(rng);
    const Eigen::Vector4d y(u(rng), u(rng), u(rng), u(rng));
    const Eigen::VectorXd d = m.airHeatFlow(y, t4);
    EXPECT_NEAR(s.estimate(d, y), t4, 1e-9);
  }
}

TEST(SensorEstimator, PaperVariantAppliesThePrintedA) {
  const auto m = ThermalModel::paperTable3();
  const auto p = makeSensorEstimator(SensorVariant::kPaper, m);
  const auto s = makeSensorEstimator(SensorVariant::kPhysical, m);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(p.disturbance_weight_k_per_w[i], 0.25);
  EXPECT_TRUE(p.temperature_weight.isApprox(s.temperature_weight));
  const Eigen::Vector4d d(0.1, 0.2, 0.3, 0.4), y(1, 2, 3, 4);
  EXPECT_NEAR(p.estimate(d, y), 0.25 * 1.0 + s.temperature_weight.dot(y), 1e-12);
}

TEST(SensorEstimator, RefusesAModelWithoutAirConductance) {
  ThermalParameters p;
  p.capacity_j_per_k = Eigen::Vector2d(1, 1);
  p.conductance_w_per_k = Eigen::Matrix2d{{0, 1}, {1, 0}};
  p.air_conductance_w_per_k = Eigen::Vector2d::Zero();
  EXPECT_THROW(makeSensorEstimator(SensorVariant::kPhysical, ThermalModel(p)),
               std::invalid_argument);
}

}  // namespace
}  // namespace tvac::estimator
