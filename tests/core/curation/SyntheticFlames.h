// SyntheticFlames: test frames with gaussian flame blobs on a noisy dark background, for curation tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Frame.h"

namespace flame::test {

/// One elongated gaussian blob: peak `amplitude` DN above the background at (cx, cy).
struct Blob {
  double cx = 0, cy = 0;
  double sx = 10, sy = 25;
  double amplitude = 2000;
};

struct Scene {
  int width = 200;
  int height = 200;
  double bias = 100.0;  ///< background level, DN
  double noise = 3.0;   ///< gaussian read noise, DN rms
  int bitDepth = 12;
  std::vector<Blob> blobs;
  std::vector<cv::Point> hotPixels;  ///< set to full scale
  cv::Mat offsets;                   ///< optional per-pixel offset added to the bias (CV_32F)
};

/// Renders a scene into a 16-bit frame (clipped to the bit depth), deterministic for a seed.
inline capture::Frame renderScene(const Scene& s, uint32_t seed, uint64_t frameId = 0) {
  capture::Frame f;
  f.info.frameId = frameId;
  f.info.bitDepth = s.bitDepth;
  f.image.create(s.height, s.width, CV_16UC1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, s.noise);
  const double top = (1u << s.bitDepth) - 1u;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      double v = s.bias + gauss(rng);
      if (!s.offsets.empty()) v += s.offsets.at<float>(y, x);
      for (const auto& b : s.blobs) {
        const double dx = (x - b.cx) / b.sx, dy = (y - b.cy) / b.sy;
        const double e = 0.5 * (dx * dx + dy * dy);
        if (e < 30) v += b.amplitude * std::exp(-e);
      }
      f.image.at<uint16_t>(y, x) = static_cast<uint16_t>(std::clamp(std::lround(v), 0L, static_cast<long>(top)));
    }
  for (const auto& p : s.hotPixels) f.image.at<uint16_t>(p) = static_cast<uint16_t>(top);
  return f;
}

/// A one-flame scene centred in the frame.
inline Scene oneFlame(int width = 200, int height = 200) {
  Scene s;
  s.width = width;
  s.height = height;
  s.blobs.push_back({width * 0.5, height * 0.55, width * 0.05, height * 0.12, 2000});
  return s;
}

/// Two disjoint plumes side by side.
inline Scene twoPlumes(int width = 200, int height = 200) {
  Scene s = oneFlame(width, height);
  s.blobs[0].cx = width * 0.3;
  s.blobs.push_back({width * 0.72, height * 0.4, width * 0.04, height * 0.08, 1200});
  return s;
}

}  // namespace flame::test
