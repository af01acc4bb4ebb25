// SyntheticFlame: a swaying, flickering teardrop flame with known shape, for model tests and benchmarks.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

namespace flame::test {

/// A procedural flame: base near the bottom, pointing up, its height, sway (a travelling wave
/// that grows with height), width and brightness varying with incommensurate frequencies so that
/// no two frames are alike. Geometry scales with the frame size.
struct SyntheticFlame {
  int width = 160;
  int height = 200;
  double peak = 3000.0;  ///< DN at the brightest point (12-bit frames)
  double noise = 8.0;    ///< Gaussian read noise, DN
  double fps = 25.0;
  double tilt = 0.0;  ///< radians, clockwise lean of the whole flame
  uint32_t seed = 1;

  cv::Mat frame(int k) const {
    const double s = height / 200.0;  // geometry scale
    const double tau = k / fps;
    const double cx = width * 0.5, by = height * 0.875;
    const double h =
        120.0 * s * (1.0 + 0.08 * std::sin(2 * M_PI * 0.7 * tau) + 0.05 * std::sin(2 * M_PI * 1.9 * tau + 1.0));
    const double flicker = 1.0 + 0.1 * std::sin(2 * M_PI * 1.3 * tau) + 0.05 * std::sin(2 * M_PI * 3.1 * tau + 2.0);
    const double phaseA = 2 * M_PI * 0.9 * tau, phaseB = 2 * M_PI * 2.3 * tau + 1.0;
    cv::Mat img(height, width, CV_32F, cv::Scalar(0));
    const double ca = std::cos(tilt), sa = std::sin(tilt);
    for (int y = 0; y < height; ++y) {
      float* row = img.ptr<float>(y);
      for (int x = 0; x < width; ++x) {
        // Rotate into the flame's frame (axis up, l to the right).
        const double dx = x - cx, dy = by - y;
        const double along = dx * sa + dy * ca, lat = dx * ca - dy * sa;
        const double t = along / h;
        if (t < -0.12 || t > 1.1) continue;
        const double tc = std::clamp(t, 0.0, 1.0);
        const double off = s * tc * tc * (14.0 * std::sin(phaseA - 3.0 * tc) + 6.0 * std::sin(phaseB - 5.0 * tc));
        const double sig = s * (2.0 + 16.0 * std::sqrt(tc + 0.06) * std::pow(1.02 - tc, 0.9));
        const double f = std::exp(-std::pow((t - 0.25) / 0.5, 2)) * (t < 0 ? std::exp(-std::pow(t / 0.04, 2)) : 1.0) *
                         (t > 0.9 ? std::max(0.0, (1.1 - t) / 0.2) : 1.0);
        const double d = (lat - off) / sig;
        row[x] = static_cast<float>(peak * flicker * f * std::exp(-0.5 * d * d));
      }
    }
    std::mt19937 rng(seed * 7919u + static_cast<uint32_t>(k));
    std::normal_distribution<float> n(0.0f, static_cast<float>(noise));
    cv::Mat out(height, width, CV_16U);
    for (int y = 0; y < height; ++y) {
      const float* src = img.ptr<float>(y);
      uint16_t* dst = out.ptr<uint16_t>(y);
      for (int x = 0; x < width; ++x) {
        const float v = src[x] + (noise > 0 ? n(rng) : 0.0f);
        dst[x] = static_cast<uint16_t>(std::clamp(v + 0.5f, 0.0f, 4095.0f));
      }
    }
    return out;
  }

  std::vector<cv::Mat> frames(int first, int count) const {
    std::vector<cv::Mat> v;
    for (int k = first; k < first + count; ++k) v.push_back(frame(k));
    return v;
  }
};

/// A frame as CV_32F, as the model's conditioned frames are.
inline cv::Mat toFloat(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  return f;
}

}  // namespace flame::test
