#include "estimator/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace tvac::estimator {
namespace {

TEST(ErrorMetrics, EqualHandComputedValues) {
  ErrorAccumulator acc;
  const double ref[] = {1, 2, 3, 4};
  const double est[] = {1.5, 1.5, 3.5, 3.0};
  for (int i = 0; i < 4; ++i) acc.add(ref[i], est[i]);
  const auto m = acc.result();
  // e = ref - est = [-0.5, 0.5, -0.5, 1.0]
  EXPECT_EQ(m.count, 4u);
  EXPECT_DOUBLE_EQ(m.max_c, 1.0);
  EXPECT_DOUBLE_EQ(m.min_c, -0.5);
  EXPECT_DOUBLE_EQ(m.mean_c, 0.125);
  EXPECT_DOUBLE_EQ(m.rmse_c, std::sqrt(1.75 / 4.0));
  // est on ref: Sxx = 5, Sxy = 3.25, Syy = 3.1875
  EXPECT_NEAR(m.slope, 3.25 / 5.0, 1e-15);
  EXPECT_NEAR(m.intercept_c, 2.375 - 0.65 * 2.5, 1e-15);
  EXPECT_NEAR(m.r2, 3.25 * 3.25 / (5.0 * 3.1875), 1e-15);
}

TEST(ErrorMetrics, AreUndefinedWhereTheFormulaIs) {
  EXPECT_EQ(ErrorAccumulator().result().count, 0u);
  EXPECT_TRUE(std::isnan(ErrorAccumulator().result().rmse_c));
  ErrorAccumulator constant_ref;
  constant_ref.add(5, 1);
  constant_ref.add(5, 2);
  EXPECT_TRUE(std::isnan(constant_ref.result().slope));
  EXPECT_TRUE(std::isnan(constant_ref.result().r2));
  EXPECT_DOUBLE_EQ(constant_ref.result().mean_c, 3.5);
}

TEST(ErrorMetrics, StayAccurateFarFromZero) {
  // Streaming co-moments against a two-pass computation on data with a large offset.
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> r, e;
  ErrorAccumulator acc;
  for (int i = 0; i < 10000; ++i) {
    r.push_back(1e6 + n(rng));
    e.push_back(r.back() * 0.5 + 0.1 * n(rng) + 5e5);
    acc.add(r.back(), e.back());
  }
  double mr = 0, me = 0;
  for (int i = 0; i < 10000; ++i) mr += r[i], me += e[i];
  mr /= 10000, me /= 10000;
  double sxx = 0, sxy = 0, syy = 0;
  for (int i = 0; i < 10000; ++i) {
    sxx += (r[i] - mr) * (r[i] - mr);
    sxy += (r[i] - mr) * (e[i] - me);
    syy += (e[i] - me) * (e[i] - me);
  }
  const auto m = acc.result();
  EXPECT_NEAR(m.slope, sxy / sxx, 1e-9);
  EXPECT_NEAR(m.r2, sxy * sxy / (sxx * syy), 1e-9);
}

TEST(TestMetrics, SplitBySegmentAndSettlingTime) {
  TestMetricsAccumulator acc(10.0);
  acc.add(100.0, 0, 1.0, 0.0);  // e = 1, before settling
  acc.add(105.0, 0, 3.0, 0.0);  // e = 3, before settling
  acc.add(110.0, 1, 0.0, 2.0);  // e = -2, settled
  acc.add(115.0, 1, 0.0, 4.0);  // e = -4, settled
  const auto m = acc.result();
  EXPECT_EQ(m.whole.count, 4u);
  EXPECT_DOUBLE_EQ(m.whole.mean_c, -0.5);
  EXPECT_EQ(m.settled.count, 2u);
  EXPECT_DOUBLE_EQ(m.settled.mean_c, -3.0);
  ASSERT_EQ(m.per_segment.size(), 2u);
  EXPECT_DOUBLE_EQ(m.per_segment.at(0).mean_c, 2.0);
  EXPECT_DOUBLE_EQ(m.per_segment.at(1).max_c, -2.0);
}

TEST(TestMetrics, AverageReproducesTheAvgColumnOfTable5) {
  // Table 5 of the paper, estimate columns (Test I, II, III), and its printed AVG.
  ErrorMetrics t1, t2, t3;
  t1.max_c = 28.50, t1.mean_c = 5.27, t1.min_c = -57.85, t1.rmse_c = 12.41;
  t2.max_c = 59.02, t2.mean_c = -4.13, t2.min_c = -116.08, t2.rmse_c = 24.51;
  t3.max_c = 42.25, t3.mean_c = 4.15, t3.min_c = -24.12, t3.rmse_c = 10.36;
  const auto avg = averageOverTests({t1, t2, t3});
  EXPECT_NEAR(avg.max_c, 43.26, 0.005);
  EXPECT_NEAR(avg.mean_c, 1.76, 0.005);
  EXPECT_NEAR(avg.min_c, -66.02, 0.005);
  EXPECT_NEAR(avg.rmse_c, 15.76, 0.005);
  // and the raw T3 columns
  ErrorMetrics r1, r2, r3;
  r1.rmse_c = 36.45, r2.rmse_c = 24.40, r3.rmse_c = 25.15;
  EXPECT_NEAR(averageOverTests({r1, r2, r3}).rmse_c, 28.67, 0.005);
}

}  // namespace
}  // namespace tvac::estimator
