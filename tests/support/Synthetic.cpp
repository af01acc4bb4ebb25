// Synthetic frames and recordings for tests.
#include "support/Synthetic.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "capture/RecordingReader.h"
#include "support/TestSupport.h"

namespace flame::test {

capture::Frame syntheticFrame(int width, int height, uint64_t index, int bits, uint64_t seed) {
  capture::Frame f;
  f.image.create(height, width, CV_16UC1);
  std::mt19937_64 rng(seed * 1000003ULL + index);
  std::uniform_int_distribution<int> noise(0, 40);
  const int maxv = (1 << bits) - 1;
  const double cx = width * (0.5 + 0.2 * std::sin(0.3 * static_cast<double>(index)));
  const double cy = height * 0.6, sx = width * 0.1, sy = height * 0.25;
  for (int y = 0; y < height; ++y) {
    auto* row = f.image.ptr<uint16_t>(y);
    for (int x = 0; x < width; ++x) {
      double g = std::exp(-0.5 * ((x - cx) * (x - cx) / (sx * sx) + (y - cy) * (y - cy) / (sy * sy)));
      int v = static_cast<int>(maxv * 0.8 * g) + noise(rng);
      row[x] = static_cast<uint16_t>(std::min(v, maxv));
    }
  }
  f.info.frameId = index;
  f.info.bitDepth = bits;
  f.info.deviceTimestampNs = static_cast<int64_t>(index) * 25'000'000;
  f.info.hostTimestampNs = 1'700'000'000'000'000'000LL + static_cast<int64_t>(index) * 25'000'000;
  f.info.exposureUs = 5000;
  f.info.gainDb = 1.5;
  return f;
}

void writeSyntheticRecording(const std::string& dir, int width, int height, std::size_t count, double fps,
                             const std::vector<uint64_t>& ids, bool deflate) {
  capture::RecordingInfo info;
  info.backend = "test";
  info.deviceId = "synthetic";
  info.pixelFormat = "Mono16";
  info.bitDepth = 12;
  info.width = width;
  info.height = height;
  info.fps = fps;
  capture::RecordingWriter w;
  capture::RecordingOptions o;
  o.deflate = deflate;
  o.overwrite = true;
  ASSERT_TRUE(w.open(dir, info, o).ok());
  for (std::size_t i = 0; i < count; ++i) {
    capture::Frame f = syntheticFrame(width, height, i);
    if (!ids.empty()) {
      f.info.frameId = ids[i];
      f.info.deviceTimestampNs = static_cast<int64_t>(ids[i]) * 25'000'000;
    }
    ASSERT_TRUE(w.write(f).ok());
  }
  ASSERT_TRUE(w.close(count, 0).ok());
}

std::vector<uint64_t> recordedIds(const std::string& path) {
  auto reader = capture::RecordingReader::open(path);
  EXPECT_TRUE(reader.ok()) << reader.error();
  std::vector<uint64_t> ids;
  if (reader.ok())
    for (const auto& page : (*reader)->frames()) ids.push_back(page.info.frameId);
  return ids;
}

bool consecutive(const std::vector<uint64_t>& ids) {
  for (std::size_t i = 1; i < ids.size(); ++i)
    if (ids[i] != ids[i - 1] + 1) return false;
  return !ids.empty();
}

std::vector<cv::Mat> decodeVideoFrames(const std::string& video, const std::string& dir) {
  std::filesystem::create_directories(dir);
  auto r = run({"ffmpeg", "-v", "error", "-i", video, "-pix_fmt", "rgb24", dir + "/f_%04d.png"});
  EXPECT_EQ(r.exitCode, 0) << video << ": " << r.err;
  std::vector<cv::Mat> frames;
  for (int i = 1;; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "/f_%04d.png", i);
    cv::Mat f = cv::imread(dir + name, cv::IMREAD_COLOR);
    if (f.empty()) break;
    frames.push_back(f);
  }
  return frames;
}

}  // namespace flame::test
