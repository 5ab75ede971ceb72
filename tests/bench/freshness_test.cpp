// Freshness: the bound on both clocks for losing a stream, on the bench clock for using its value.

#include "bench/freshness.h"

#include <gtest/gtest.h>

namespace tvac::bench {
namespace {

TEST(Freshness, AStreamIsStaleOnceItsBoundHasPassedAndFreshAgainWithAGoodReading) {
  Freshness f;
  f.watch("reference", 3.0, 0.0, 0.0);
  f.watch("gauge", 5.0, 0.0, 0.0);
  EXPECT_TRUE(f.update(3.0, 3.0).empty());  // exactly at the bound: not yet
  const auto c = f.update(3.5, 3.5);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].stream, "reference");
  EXPECT_TRUE(c[0].stale);
  EXPECT_DOUBLE_EQ(c[0].age_s, 3.5);
  EXPECT_TRUE(f.stale("reference"));
  EXPECT_TRUE(f.update(4.0, 4.0).empty());  // a change is reported once
  f.fresh("reference", 4.5, 4.5);
  f.fresh("gauge", 4.5, 4.5);
  const auto back = f.update(5.0, 5.0);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_FALSE(back[0].stale);
  EXPECT_DOUBLE_EQ(f.age("reference", 5.0), 0.5);
}

TEST(Freshness, AnAcceleratedClockLosesAStreamOnlyOnceTheBoundHasPassedInRealTimeToo) {
  Freshness f;
  f.watch("chamber", 3.0, 0.0, 0.0);
  // At 1000x, a 5 ms pause of the host is 5 bench seconds: not a lost chamber.
  EXPECT_TRUE(f.update(5.0, 0.005).empty());
  EXPECT_FALSE(f.stale("chamber"));
  // ... but its value is too old to be used as data.
  EXPECT_TRUE(f.olderThanBound("chamber", 5.0));
  // A chamber that stalls for good is lost after the bound in real seconds.
  ASSERT_EQ(f.update(3001.0, 3.001).size(), 1u);
  EXPECT_TRUE(f.stale("chamber"));
}

TEST(Freshness, AReadingOutOfOrderNeverMovesTheLastFreshTimeBack) {
  Freshness f;
  f.watch("payload", 3.0, 10.0, 10.0);
  f.fresh("payload", 8.0, 8.0);
  EXPECT_DOUBLE_EQ(f.last("payload"), 10.0);
  EXPECT_THROW((void)f.stale("nothing"), std::logic_error);
}

}  // namespace
}  // namespace tvac::bench
