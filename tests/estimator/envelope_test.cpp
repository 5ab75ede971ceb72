// The physical envelope (docs/estimator.md, section 8.12): an estimate beyond the chamber's range
// and its margin is reported at the edge, its sd widened to reach what the estimator said, one
// event as it leaves and one as it returns; within it nothing changes, to the bit.

#include "estimator/envelope.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "estimator/estimator.h"
#include "estimator/thermal_model.h"

namespace tvac::estimator {
namespace {

TEST(Envelope, AnEstimateBeyondTheChambersRangeIsClampedWidenedAndSaid) {
  const auto model = ThermalModel::paperTable3();
  EstimatorSettings s;
  s.name = "kalman";
  const auto free = makeEstimator(s, model, 1.0);
  s.envelope_min_c = -50.0;
  s.envelope_max_c = 95.0;
  const auto bounded = makeEstimator(s, model, 1.0);
  // A surface sensor that runs away to +300 °C while the others sit at 20 °C, then comes back:
  // the filter's T4 follows it far past anything the chamber can make.
  int flags_out = 0, flags_back = 0, clamped = 0, left = 0, returned = 0;
  bool outside = false;
  double worst_free = 0.0;
  for (int k = 0; k < 600; ++k) {
    const double surface = k < 100 ? 20.0 : k < 300 ? 20.0 + 2.0 * (k - 100) : 20.0;
    const Eigen::Vector4d y(20.0, 20.0, 20.0, std::min(surface, 300.0));
    const double a = free->step(0.0, y, 100.0);
    const double b = bounded->step(0.0, y, 100.0);
    worst_free = std::max(worst_free, std::abs(a));
    const double edge = std::clamp(a, -50.0, 95.0);
    if (a != edge) {
      ++clamped;
      EXPECT_EQ(b, edge) << k;
      EXPECT_NEAR(bounded->sd(), std::max(free->sd(), std::abs(a - edge)), 1e-9) << k;
    } else {
      EXPECT_EQ(a, b) << k;
      EXPECT_EQ(free->sd(), bounded->sd()) << k;
    }
    if ((a != edge) != outside) ++(outside ? returned : left);
    outside = a != edge;
    for (const auto& f : bounded->takeFlags()) {
      if (f.find("outside what the chamber can make") != std::string::npos) ++flags_out;
      if (f.find("back within the chamber's range") != std::string::npos) ++flags_back;
    }
    (void)free->takeFlags();
  }
  ASSERT_GT(worst_free, 95.0) << "the run never left the envelope";
  EXPECT_GT(clamped, 10);
  EXPECT_GE(left, 1);
  EXPECT_EQ(flags_out, left);
  EXPECT_EQ(flags_back, returned);
  // An empty envelope is a mistake of whoever set it.
  s.envelope_min_c = 10.0;
  s.envelope_max_c = 0.0;
  EXPECT_THROW(makeEstimator(s, model, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace tvac::estimator
