// SensorModel: a seeded simulated sensor (bias map, fixed-pattern noise, dark current, hot pixels, read and shot noise)
// for the dark tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <opencv2/core.hpp>

#include "capture/Frame.h"

namespace flame::test {

/// Truth the calibration tests compare against. Units are DN with 1 e⁻/DN, so the shot noise of a
/// dark signal of d DN is √d DN.
struct SensorModel {
  int width = 256;
  int height = 256;
  int bitDepth = 12;
  double gainDb = 0.0;
  double readNoise = 2.0;        ///< DN, Gaussian
  double biasLevel = 100.0;      ///< DN
  double pixelFpn = 8.0;         ///< DN, per-pixel bias offsets
  double columnFpn = 4.0;        ///< DN, per-column bias offsets
  double darkRate = 50.0;        ///< DN/s, typical pixel
  double darkRateSpread = 10.0;  ///< DN/s, spread between typical pixels
  double hotFraction = 0.005;
  double hotRateMin = 1000.0;  ///< DN/s; hot pixels are log-uniform in [min, max]
  double hotRateMax = 20000.0;

  cv::Mat bias;  ///< CV_32FC1 truth
  cv::Mat rate;  ///< CV_32FC1 dark current, DN/s
  cv::Mat hot;   ///< CV_8UC1, 255 at injected hot pixels

  explicit SensorModel(uint64_t seed = 1, int w = 256, int h = 256) : width(w), height(h), rng_(seed) { build(); }

  void build() {
    std::normal_distribution<double> n01(0.0, 1.0);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    bias.create(height, width, CV_32FC1);
    rate.create(height, width, CV_32FC1);
    hot = cv::Mat::zeros(height, width, CV_8UC1);
    std::vector<double> column(width);
    for (double& c : column) c = columnFpn * n01(rng_);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        bias.at<float>(y, x) = static_cast<float>(biasLevel + column[x] + pixelFpn * n01(rng_));
        double r = std::max(0.0, darkRate + darkRateSpread * n01(rng_));
        if (u01(rng_) < hotFraction) {
          r = hotRateMin * std::pow(hotRateMax / hotRateMin, u01(rng_));
          hot.at<uint8_t>(y, x) = 255;
        }
        rate.at<float>(y, x) = static_cast<float>(r);
      }
    }
  }

  /// Expected raw value and temporal σ of each pixel at an exposure.
  cv::Mat expectedLevel(double exposureUs) const { return bias + rate * (exposureUs * 1e-6); }
  cv::Mat expectedSigma(double exposureUs) const {
    cv::Mat var = rate * (exposureUs * 1e-6) + (readNoise * readNoise + 1.0 / 12.0);
    cv::Mat s;
    cv::sqrt(var, s);
    return s;
  }

  /// One raw dark frame: bias + Poisson(dark signal) + Gaussian read noise, rounded and clipped.
  capture::Frame frame(double exposureUs, uint64_t frameId = 0) {
    capture::Frame f;
    f.image.create(height, width, CV_16UC1);
    f.info.frameId = frameId;
    f.info.exposureUs = exposureUs;
    f.info.gainDb = gainDb;
    f.info.bitDepth = bitDepth;
    f.info.hostTimestampNs = 1765800000000000000 + static_cast<int64_t>(frameId) * 10000000;
    std::normal_distribution<double> read(0.0, readNoise);
    const double t = exposureUs * 1e-6, full = (1 << bitDepth) - 1;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        double mean = rate.at<float>(y, x) * t;
        double signal = mean > 0 ? static_cast<double>(std::poisson_distribution<int>(mean)(rng_)) : 0.0;
        double v = std::round(bias.at<float>(y, x) + signal + read(rng_));
        f.image.at<uint16_t>(y, x) = static_cast<uint16_t>(std::clamp(v, 0.0, full));
      }
    }
    return f;
  }

  std::mt19937_64& rng() { return rng_; }

 private:
  std::mt19937_64 rng_;
};

}  // namespace flame::test
