// Tests of BackgroundModel on recordings written to disk: a lit static scene, a flame that leaves, one that never does.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "capture/RecordingReader.h"
#include "capture/RecordingWriter.h"
#include "core/curation/BackgroundModel.h"
#include "support/TestSupport.h"

namespace flame::curation {
namespace {

// The static scene: bias 100 DN, a lit wall on the left (+800 DN) and a thin bright reflection.
cv::Mat sceneLevel(int w, int h) {
  cv::Mat level(h, w, CV_32F, cv::Scalar(100));
  level(cv::Rect(0, 0, w / 4, h)).setTo(900);
  level(cv::Rect(w * 3 / 4, 10, 2, h - 20)).setTo(1600);
  return level;
}

// Frames of the scene with a flame at the centre that flickers but never leaves, and a second
// one that sweeps across the right half (it leaves every pixel it crosses most of the time).
std::string writeScene(const std::string& dir, int frames) {
  const int w = 96, h = 96;
  const cv::Mat level = sceneLevel(w, h);
  capture::RecordingInfo info;
  info.backend = "test";
  info.width = w;
  info.height = h;
  info.fps = 40;
  info.startTime = capture::isoTimeNow();
  capture::RecordingWriter writer;
  const std::string path = dir + "/scene.flrec";
  EXPECT_TRUE(writer.open(path, info).ok());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (int i = 0; i < frames; ++i) {
    capture::Frame f;
    f.info.frameId = static_cast<uint64_t>(i);
    f.info.bitDepth = 12;
    f.image.create(h, w, CV_16UC1);
    const double amplitude = 1500.0 + 900.0 * std::sin(0.9 * i);  // flickers, never gone
    const double sweepX = 50.0 + 40.0 * static_cast<double>(i % 8) / 7.0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double dx = (x - 48.0) / 6.0, dy = (y - 55.0) / 14.0;
        const double sx = (x - sweepX) / 3.0, sy = (y - 30.0) / 5.0;
        double v = level.at<float>(y, x) + noise(rng) + amplitude * std::exp(-0.5 * (dx * dx + dy * dy)) +
                   1200.0 * std::exp(-0.5 * (sx * sx + sy * sy));
        f.image.at<uint16_t>(y, x) = static_cast<uint16_t>(std::clamp(std::lround(v), 0L, 4095L));
      }
    EXPECT_TRUE(writer.write(f).ok());
  }
  EXPECT_TRUE(writer.close().ok());
  return path;
}

TEST(BackgroundModel, RecoversALitSceneUnderAFlameThatNeverLeaves) {
  const std::string rec = writeScene(test::scratchDir(), 40);
  auto reader = capture::RecordingReader::open(rec);
  ASSERT_TRUE(reader.ok()) << reader.error();
  auto m = BackgroundModel::estimate(**reader);
  ASSERT_TRUE(m.ok()) << m.error();
  EXPECT_EQ(m->frames, 32);
  EXPECT_NEAR(m->noiseLevel, 3.0, 0.75);
  EXPECT_GT(m->filledShare, 0.0);
  const cv::Mat truth = sceneLevel(96, 96);
  // The static scene, the wall and the reflection included.
  EXPECT_NEAR(m->level.at<float>(80, 10), 900.0f, 3.0f);
  EXPECT_NEAR(m->level.at<float>(50, 73), 1600.0f, 3.0f);
  EXPECT_NEAR(m->level.at<float>(4, 40), 100.0f, 3.0f);
  // Under the flame that never leaves: filled in from around, not the flame's light.
  EXPECT_NEAR(m->level.at<float>(55, 48), 100.0f, 40.0f);
  // Where the sweeping flame passes: its low percentile is the scene.
  EXPECT_NEAR(m->level.at<float>(30, 70), 100.0f, 8.0f);
  // Nowhere does the flame's light remain: at most a few noise levels off the truth.
  cv::Mat diff = cv::abs(m->level - truth);
  double worst = 0;
  cv::minMaxLoc(diff(cv::Rect(30, 20, 36, 70)), nullptr, &worst);
  EXPECT_LT(worst, 120.0);
  EXPECT_NE(m->description().find("background estimated from 32 frames"), std::string::npos) << m->description();
}

TEST(BackgroundModel, AnEmptySequenceIsNamed) {
  const std::string dir = test::scratchDir();
  capture::RecordingInfo info;
  info.backend = "test";
  info.width = 8;
  info.height = 8;
  info.startTime = capture::isoTimeNow();
  capture::RecordingWriter writer;
  ASSERT_TRUE(writer.open(dir + "/empty.flrec", info).ok());
  ASSERT_TRUE(writer.close().ok());
  auto reader = capture::RecordingReader::open(dir + "/empty.flrec");
  ASSERT_TRUE(reader.ok()) << reader.error();
  auto m = BackgroundModel::estimate(**reader);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().find("empty.flrec"), std::string::npos) << m.error();
}

}  // namespace
}  // namespace flame::curation
