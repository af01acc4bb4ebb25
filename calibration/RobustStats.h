// RobustStats: median, MAD and sigma-clipped mean, the robust estimators the dark builder and its checks share.
#pragma once

#include <cstddef>

#include <opencv2/core.hpp>

namespace flame::calibration {

/// 1.4826 · MAD estimates σ for Gaussian data (the factor astropy's mad_std uses).
inline constexpr double kMadToSigma = 1.482602218505602;

/// Median of `n` values; reorders them. n > 0. The mean of the two middle values for even n.
float medianInPlace(float* values, std::size_t n);

/// Median absolute deviation from `center`; overwrites `scratch` (n floats). n > 0.
float madAround(const float* values, std::size_t n, float center, float* scratch);

/// Result of combining one pixel's samples.
struct PixelEstimate {
  float level = 0.0f;  ///< combined value
  float noise = 0.0f;  ///< temporal spread of the samples the estimate used (σ)
  int rejected = 0;    ///< samples clipped away (sigma-clip only)
};

/// Mean and sample standard deviation.
PixelEstimate meanEstimate(const float* values, std::size_t n);
/// Median, with 1.4826·MAD as the spread; reorders `values`, uses `scratch`.
PixelEstimate medianEstimate(float* values, std::size_t n, float* scratch);
/// One pass of clipping around the median at ±sigma·max(1.4826·MAD, floor), then mean and standard
/// deviation of the samples kept — astropy ccdproc's Combiner.sigma_clipping(func=median,
/// dev_func=mad_std) followed by average_combine. `floor` keeps integer data whose MAD is 0 from
/// clipping everything but the median. Reorders `values`, uses `scratch`.
PixelEstimate sigmaClipEstimate(float* values, std::size_t n, float sigma, float floor, float* scratch);

/// Median and 1.4826·MAD of the pixels of a CV_32FC1 image where `mask` (CV_8UC1, may be empty) is 0.
struct RobustSpread {
  double median = 0.0;
  double sigma = 0.0;
};
RobustSpread robustSpread(const cv::Mat& image, const cv::Mat& mask = cv::Mat());

}  // namespace flame::calibration
