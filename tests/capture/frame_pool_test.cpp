// FramePool: fixed buffers, counted references, exhaustion without allocation.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "capture/FramePool.h"

using namespace flame::capture;

TEST(FramePool, HandsOutEveryBufferOnceThenNothing) {
  FramePool pool(3, 8, 4);
  std::vector<FrameRef> held;
  for (int i = 0; i < 3; ++i) {
    held.push_back(pool.acquire());
    ASSERT_TRUE(held.back());
    EXPECT_EQ(held.back()->image.cols, 8);
    EXPECT_EQ(held.back()->image.rows, 4);
    EXPECT_EQ(held.back()->image.type(), CV_16UC1);
  }
  EXPECT_FALSE(pool.acquire());
  EXPECT_EQ(pool.exhaustedCount(), 1u);
  held.pop_back();
  EXPECT_EQ(pool.available(), 1u);
  EXPECT_TRUE(pool.acquire());  // temporary, released at once
  EXPECT_EQ(pool.available(), 1u);
}

TEST(FramePool, BufferReturnsOnlyWhenTheLastReferenceGoes) {
  FramePool pool(1, 4, 4);
  FrameRef a = pool.acquire();
  uint16_t* data = a->image.ptr<uint16_t>();
  FrameRef b = a;
  FrameRef c = std::move(b);
  EXPECT_FALSE(b);
  EXPECT_EQ(a.useCount(), 2);
  a.reset();
  EXPECT_EQ(pool.available(), 0u);
  c.reset();
  EXPECT_EQ(pool.available(), 1u);
  FrameRef again = pool.acquire();
  EXPECT_EQ(again->image.ptr<uint16_t>(), data);  // the same buffer, not a new allocation
  EXPECT_EQ(again->info.frameId, 0u);             // metadata reset
}

TEST(FramePool, ReferencesDroppedOnManyThreadsAllComeBack) {
  FramePool pool(8, 16, 16);
  for (int round = 0; round < 200; ++round) {
    FrameRef f = pool.acquire();
    ASSERT_TRUE(f);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) threads.emplace_back([copy = f]() mutable { copy.reset(); });
    f.reset();
    for (auto& t : threads) t.join();
  }
  EXPECT_EQ(pool.available(), 8u);
}

TEST(FramePool, AReferenceMayOutliveItsPool) {
  FrameRef kept;
  {
    FramePool pool(2, 4, 4);
    kept = pool.acquire();
    kept->image.setTo(7);
  }  // pool gone while a consumer still holds a frame
  EXPECT_EQ(kept->image.at<uint16_t>(0, 0), 7);
  kept.reset();  // the buffers are freed now (ASan checks neither leak nor use-after-free)
}
