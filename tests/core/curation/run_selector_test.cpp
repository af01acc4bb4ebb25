// Tests of RunSelector: clean runs never bridge rejected frames or frame-id gaps; the choice and overrides.
#include <gtest/gtest.h>

#include "core/curation/RunSelector.h"

namespace flame::curation {
namespace {

// Pages with frame ids 0..n-1, all accepted, constant area.
std::vector<RunFrame> pages(std::size_t n) {
  std::vector<RunFrame> f(n);
  for (std::size_t i = 0; i < n; ++i) f[i] = {i, true, 1000.0, 0};
  return f;
}

TEST(RunSelector, RejectedFramesSplitRuns) {
  auto f = pages(20);
  f[5].accepted = false;
  f[6].accepted = false;
  f[19].accepted = false;
  RunSelector s(f);
  ASSERT_EQ(s.runs().size(), 2u);
  EXPECT_EQ(s.runs()[0], (FrameRun{0, 4}));
  EXPECT_EQ(s.runs()[1], (FrameRun{7, 18}));
}

TEST(RunSelector, DroppedFramesSplitRuns) {
  auto f = pages(30);
  // Frame ids jump after page 9 (two dropped) and after page 19 (one dropped).
  for (std::size_t i = 10; i < 30; ++i) f[i].frameId += 2;
  for (std::size_t i = 20; i < 30; ++i) f[i].frameId += 1;
  RunSelector s(f);
  ASSERT_EQ(s.runs().size(), 3u);
  EXPECT_EQ(s.runs()[0], (FrameRun{0, 9}));
  EXPECT_EQ(s.runs()[1], (FrameRun{10, 19}));
  EXPECT_EQ(s.runs()[2], (FrameRun{20, 29}));
  // No run of 11 exists although 30 frames in a row are accepted.
  auto chosen = s.choose(11);
  ASSERT_FALSE(chosen.ok());
  EXPECT_EQ(chosen.error(), "--length 11: no clean run is that long; the longest has 10 frames (0-9)");
  // A user choice across the gap is refused too.
  auto across = s.checkUserRun(5, 14);
  ASSERT_FALSE(across.ok());
  EXPECT_NE(across.error().find("not inside one clean run"), std::string::npos) << across.error();
}

TEST(RunSelector, FrameIdsGoingBackBreakARun) {
  auto f = pages(10);
  for (std::size_t i = 5; i < 10; ++i) f[i].frameId = i - 5;  // the camera restarted its counter
  EXPECT_EQ(RunSelector(f).runs().size(), 2u);
}

TEST(RunSelector, PrefersTheLongestRunThenTheSteadiest) {
  auto f = pages(60);
  f[20].accepted = false;
  // Run 0-19 (20 frames) is steady; run 21-59 (39 frames) flickers except around 40-49.
  for (std::size_t i = 21; i < 60; ++i) f[i].area = (i % 2) ? 1500.0 : 500.0;
  for (std::size_t i = 40; i < 50; ++i) f[i].area = 1000.0 + static_cast<double>(i % 2);
  RunSelector s(f);
  auto ten = s.choose(10);
  ASSERT_TRUE(ten.ok());
  EXPECT_EQ(*ten, (FrameRun{40, 49}));  // in the longest run, its steadiest window
  auto whole = s.choose(0);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(*whole, (FrameRun{21, 59}));
}

TEST(RunSelector, FewerClippedPixelsBreakTies) {
  auto f = pages(30);
  for (std::size_t i = 0; i < 10; ++i) f[i].saturatedPixels = 3;
  auto chosen = RunSelector(f).choose(10);
  ASSERT_TRUE(chosen.ok());
  EXPECT_EQ(chosen->first, 10u);
}

TEST(RunSelector, NoAcceptedFramesOrNoFrames) {
  auto f = pages(5);
  for (auto& p : f) p.accepted = false;
  auto none = RunSelector(f).choose(1);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().find("no frame was accepted"), std::string::npos);
  auto empty = RunSelector({}).choose(1);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.error().find("no frames"), std::string::npos);
}

TEST(RunSelector, UserRunsAreValidated) {
  auto f = pages(20);
  f[10].accepted = false;
  RunSelector s(f);
  auto good = s.checkUserRun(2, 8);
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, (FrameRun{2, 8}));
  EXPECT_NE(s.checkUserRun(8, 2).error().find("comes after"), std::string::npos);
  EXPECT_NE(s.checkUserRun(12, 25).error().find("frames 0-19"), std::string::npos);
  EXPECT_NE(s.checkUserRun(10, 12).error().find("frame 10 is not in a clean run"), std::string::npos);
  EXPECT_EQ(s.checkUserRun(5, 15).error(),
            "--first 5 --last 15: not inside one clean run; the clean run from frame 5 is 0-9");
}

}  // namespace
}  // namespace flame::curation
