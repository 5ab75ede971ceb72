// The bench's last check on a reading: no faster change since the last trusted one than the
// chamber can make, plus the instrument's noise.

#include "bench/plausibility.h"

#include <gtest/gtest.h>

namespace tvac::bench {
namespace {

TEST(Plausibility, AJumpNoChamberMakesIsRefusedAndASlowOneTaken) {
  // 1.5 K/s (the default chamber's 60 K/min with a margin) and 1 K of noise.
  Plausibility air(1.5, 1.0);
  EXPECT_TRUE(air.accept(20.0, 0.0));          // the first is the first trusted
  EXPECT_TRUE(air.accept(22.4, 1.0));          // 2.4 <= 1 + 1.5 * 1
  EXPECT_FALSE(air.accept(99.0, 2.0));         // a reply of another's (the F4T's stray frame)
  EXPECT_TRUE(air.accept(24.0, 3.0));          // against 22.4 at 1 s: 1.6 <= 1 + 3
  EXPECT_FALSE(air.accept(40.0, 4.0));         // 16 > 1 + 1.5
  EXPECT_TRUE(air.accept(std::nan(""), 5.0));  // no value: judged elsewhere
}

TEST(Plausibility, ALongGapAllowsWhatTheChamberCouldDoMeanwhile) {
  Plausibility air(1.5, 1.0);
  ASSERT_TRUE(air.accept(20.0, 0.0));
  EXPECT_TRUE(air.accept(-40.0, 60.0));  // 60 K in a minute: within 1 + 90
}

TEST(Plausibility, ThreeAgreeingReadingsAtANewLevelAreTaken) {
  // A level the bench missed (its first trusted reading was the odd one): after three readings
  // that agree with each other the new level is believed.
  Plausibility air(1.5, 1.0);
  ASSERT_TRUE(air.accept(99.0, 0.0));
  EXPECT_FALSE(air.accept(20.0, 1.0));
  EXPECT_FALSE(air.accept(20.1, 2.0));
  EXPECT_TRUE(air.accept(20.0, 3.0));
  EXPECT_TRUE(air.accept(20.2, 4.0));
}

TEST(Plausibility, AGaugeIsAllowedItsRelativeError) {
  Plausibility gauge(2.5, 0.5, 0.02);
  ASSERT_TRUE(gauge.accept(100.0, 0.0));
  EXPECT_TRUE(gauge.accept(103.5, 0.5));   // 3.5 <= 0.5 + 2.07 + 1.25
  EXPECT_FALSE(gauge.accept(160.0, 1.0));  // 1.5 p + 10: another gauge's
}

}  // namespace
}  // namespace tvac::bench
