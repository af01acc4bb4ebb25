// Tests of AnalysisConsumer: frames offered from a pool are judged in order on the worker thread.
#include <gtest/gtest.h>

#include <atomic>

#include "SyntheticFlames.h"
#include "capture/FramePool.h"
#include "core/curation/AnalysisConsumer.h"

namespace flame::curation {
namespace {

TEST(AnalysisConsumer, JudgesEveryOfferedFrameInOrder) {
  auto analyzer = FrameAnalyzer::create({}, AnalysisRegion::whole(96, 96));
  ASSERT_TRUE(analyzer.ok());
  AnalysisConsumer consumer(std::move(*analyzer), 64);
  EXPECT_EQ(consumer.name(), "curation");
  std::atomic<int> callbacks{0};
  consumer.setCallback([&](const FrameResult&) { ++callbacks; });
  consumer.startWorker();
  capture::FramePool pool(8, 96, 96);
  const capture::Frame one = test::renderScene(test::oneFlame(96, 96), 1);
  const capture::Frame two = test::renderScene(test::twoPlumes(96, 96), 2);
  for (uint64_t i = 0; i < 6; ++i) {
    capture::FrameRef ref;
    while (!(ref = pool.acquire())) std::this_thread::yield();  // the worker returns buffers
    (i == 2 ? two : one).image.copyTo(ref->image);
    ref->info.frameId = i < 4 ? i : i + 2;  // two frames lost before the fifth
    ref->info.bitDepth = 12;
    EXPECT_TRUE(consumer.offer(ref));
  }
  // A frame of the wrong size is counted as a failure, not a crash.
  capture::FramePool other(1, 32, 32);
  capture::FrameRef wrong = other.acquire();
  wrong->image.setTo(0);
  EXPECT_TRUE(consumer.offer(wrong));
  wrong.reset();
  consumer.finish();

  const auto results = consumer.results();
  ASSERT_EQ(results.size(), 6u);
  EXPECT_EQ(callbacks.load(), 6);
  EXPECT_EQ(consumer.acceptedCount(), 5u);
  EXPECT_TRUE(results[2].verdict.has(Reason::MultiplePlumes));
  EXPECT_EQ(results[5].info.frameId, 7u);
  for (std::size_t i = 0; i < results.size(); ++i) EXPECT_EQ(results[i].index, i);
  EXPECT_EQ(consumer.failures(), 1u);
  EXPECT_NE(consumer.firstError().find("32x32"), std::string::npos) << consumer.firstError();
  EXPECT_EQ(consumer.drops(), 0u);
}

}  // namespace
}  // namespace flame::curation
