// Robust per-pixel and per-image estimators: median, MAD, sigma-clipped mean.
#include "calibration/RobustStats.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace flame::calibration {

float medianInPlace(float* values, std::size_t n) {
  std::size_t mid = n / 2;
  std::nth_element(values, values + mid, values + n);
  float upper = values[mid];
  if (n % 2 == 1) return upper;
  float lower = *std::max_element(values, values + mid);
  return 0.5f * (lower + upper);
}

float madAround(const float* values, std::size_t n, float center, float* scratch) {
  for (std::size_t i = 0; i < n; ++i) scratch[i] = std::fabs(values[i] - center);
  return medianInPlace(scratch, n);
}

PixelEstimate meanEstimate(const float* values, std::size_t n) {
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += values[i];
  double mean = sum / static_cast<double>(n);
  double ss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double d = values[i] - mean;
    ss += d * d;
  }
  PixelEstimate e;
  e.level = static_cast<float>(mean);
  e.noise = n > 1 ? static_cast<float>(std::sqrt(ss / static_cast<double>(n - 1))) : 0.0f;
  return e;
}

PixelEstimate medianEstimate(float* values, std::size_t n, float* scratch) {
  PixelEstimate e;
  e.level = medianInPlace(values, n);
  e.noise = static_cast<float>(kMadToSigma * madAround(values, n, e.level, scratch));
  return e;
}

PixelEstimate sigmaClipEstimate(float* values, std::size_t n, float sigma, float floor, float* scratch) {
  float center = medianInPlace(values, n);
  float spread = std::max(static_cast<float>(kMadToSigma) * madAround(values, n, center, scratch), floor);
  float limit = sigma * spread;
  double sum = 0.0;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::fabs(values[i] - center) <= limit) {
      sum += values[i];
      ++kept;
    }
  }
  PixelEstimate e;
  if (kept == 0) {  // cannot happen (the median itself is within the limit) but keeps the maths total
    e.level = center;
    e.noise = spread;
    e.rejected = static_cast<int>(n);
    return e;
  }
  double mean = sum / static_cast<double>(kept);
  double ss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::fabs(values[i] - center) <= limit) {
      double d = values[i] - mean;
      ss += d * d;
    }
  }
  e.level = static_cast<float>(mean);
  e.noise = kept > 1 ? static_cast<float>(std::sqrt(ss / static_cast<double>(kept - 1))) : spread;
  e.rejected = static_cast<int>(n - kept);
  return e;
}

RobustSpread robustSpread(const cv::Mat& image, const cv::Mat& mask) {
  CV_Assert(image.type() == CV_32FC1);
  std::vector<float> values;
  values.reserve(image.total());
  for (int y = 0; y < image.rows; ++y) {
    const float* row = image.ptr<float>(y);
    const uint8_t* m = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x)
      if (!m || m[x] == 0) values.push_back(row[x]);
  }
  RobustSpread r;
  if (values.empty()) return r;
  std::vector<float> scratch(values.size());
  float med = medianInPlace(values.data(), values.size());
  r.median = med;
  r.sigma = kMadToSigma * madAround(values.data(), values.size(), med, scratch.data());
  return r;
}

}  // namespace flame::calibration
