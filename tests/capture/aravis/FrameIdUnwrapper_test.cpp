// FrameIdUnwrapper tests: 16-bit GigE Vision block ids across the wrap, gaps, restarts, 64-bit counters.
#include <gtest/gtest.h>

#include "capture/aravis/FrameIdUnwrapper.h"

using flame::capture::FrameIdUnwrapper;

TEST(FrameIdUnwrapper, ConsecutiveIdsHaveNoGap) {
  FrameIdUnwrapper u(16);
  EXPECT_EQ(u.next(100).id, 100u);
  auto s = u.next(101);
  EXPECT_EQ(s.id, 101u);
  EXPECT_EQ(s.gap, 0u);
  EXPECT_EQ(u.span(), 2u);
}

TEST(FrameIdUnwrapper, WrapSkipsZeroWithoutCountingIt) {
  FrameIdUnwrapper u(16);
  u.next(65534);
  EXPECT_EQ(u.next(65535).gap, 0u);
  auto s = u.next(1);  // GigE Vision: 0 is not a valid block id
  EXPECT_EQ(s.gap, 0u);
  EXPECT_EQ(s.id, 65536u);
  EXPECT_FALSE(s.restarted);
  EXPECT_EQ(u.next(2).id, 65537u);
}

TEST(FrameIdUnwrapper, GapAcrossTheWrapIsCounted) {
  FrameIdUnwrapper u(16);
  u.next(65533);
  auto s = u.next(2);  // 65534, 65535, 1 missing
  EXPECT_EQ(s.gap, 3u);
  EXPECT_EQ(s.id, 65537u);
  EXPECT_EQ(u.span(), 5u);
}

TEST(FrameIdUnwrapper, CameraThatUsesZeroWrapsThroughIt) {
  FrameIdUnwrapper w(16);
  w.next(0);
  for (uint64_t i = 1; i <= 65535; ++i) w.next(i);
  auto s = w.next(0);
  EXPECT_EQ(s.gap, 0u);
  EXPECT_EQ(s.id, 65536u);
}

TEST(FrameIdUnwrapper, BackwardJumpIsARestartNotAGap) {
  FrameIdUnwrapper u(16);
  u.next(5000);
  u.next(5001);
  auto s = u.next(3);
  EXPECT_TRUE(s.restarted);
  EXPECT_EQ(s.gap, 0u);
  EXPECT_EQ(s.id, 5002u);  // ids keep increasing so recordings stay ordered
  EXPECT_EQ(u.next(5).gap, 1u);
}

TEST(FrameIdUnwrapper, SixtyFourBitCountersDoNotWrap) {
  FrameIdUnwrapper u(64);
  u.next(70000);
  auto s = u.next(70010);
  EXPECT_EQ(s.gap, 9u);
  EXPECT_EQ(s.id, 70010u);
  EXPECT_TRUE(u.next(10).restarted);
}

TEST(FrameIdUnwrapper, StaleIdOfAFailedBufferIsNotPlausibleAndTakesTheNextSlot) {
  FrameIdUnwrapper u(16);
  EXPECT_FALSE(u.plausibleNext(5));  // nothing seen yet
  u.next(65534);
  EXPECT_TRUE(u.plausibleNext(65535));
  EXPECT_TRUE(u.plausibleNext(3));       // across the wrap, a few ahead
  EXPECT_FALSE(u.plausibleNext(65518));  // a buffer's id from 16 frames ago
  EXPECT_FALSE(u.plausibleNext(65534));  // the same id again
  auto s = u.assumeNext();
  EXPECT_EQ(s.id, 65535u);
  EXPECT_EQ(s.gap, 0u);
  auto after = u.assumeNext();  // 65535 → 1 skips 0
  EXPECT_EQ(after.id, 65536u);
  auto next = u.next(2);
  EXPECT_EQ(next.gap, 0u);  // the assumed frames took their slots: no double count
  EXPECT_EQ(next.id, 65537u);
}
