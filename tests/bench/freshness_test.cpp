// Freshness: the bound on both clocks for losing a stream, on the bench clock for using its value.

#include "bench/freshness.h"

#include <gtest/gtest.h>

namespace tvac::bench {
namespace {

TEST(Freshness, AStreamIsStaleOnceItsBoundHasPassedAndFreshAgainWithAGoodReading) {
  Freshness f;
  f.watch(Role::kReference, 3.0, 0.0, 0.0);
  f.watch(Role::kGauge, 5.0, 0.0, 0.0);
  EXPECT_TRUE(f.update(3.0, 3.0).empty());  // exactly at the bound: not yet
  const auto c = f.update(3.5, 3.5);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].stream, Role::kReference);
  EXPECT_TRUE(c[0].stale);
  EXPECT_DOUBLE_EQ(c[0].age_s, 3.5);
  EXPECT_TRUE(f.stale(Role::kReference));
  EXPECT_TRUE(f.update(4.0, 4.0).empty());  // a change is reported once
  f.fresh(Role::kReference, 4.5, 4.5);
  f.fresh(Role::kGauge, 4.5, 4.5);
  const auto back = f.update(5.0, 5.0);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_FALSE(back[0].stale);
  EXPECT_DOUBLE_EQ(f.age(Role::kReference, 5.0), 0.5);
}

TEST(Freshness, AnAcceleratedClockLosesAStreamOnlyOnceTheBoundHasPassedInRealTimeToo) {
  Freshness f;
  f.watch(Role::kChamber, 3.0, 0.0, 0.0);
  // At 1000x, a 5 ms pause of the host is 5 bench seconds: not a lost chamber.
  EXPECT_TRUE(f.update(5.0, 0.005).empty());
  EXPECT_FALSE(f.stale(Role::kChamber));
  // ... but its value is too old to be used as data.
  EXPECT_TRUE(f.olderThanBound(Role::kChamber, 5.0));
  // A chamber that stalls for good is lost after the bound in real seconds.
  ASSERT_EQ(f.update(3001.0, 3.001).size(), 1u);
  EXPECT_TRUE(f.stale(Role::kChamber));
}

TEST(Freshness, AReadingOutOfOrderNeverMovesTheLastFreshTimeBack) {
  Freshness f;
  f.watch(Role::kPayload, 3.0, 10.0, 10.0);
  f.fresh(Role::kPayload, 8.0, 8.0);
  EXPECT_DOUBLE_EQ(f.last(Role::kPayload), 10.0);
  EXPECT_THROW((void)f.stale(Role::kGauge), std::logic_error);  // not watched
}

}  // namespace
}  // namespace tvac::bench
