// Quality: how faithfully a rendered frame reproduces the original — PSNR over the flame region and the whole frame,
// and NCC.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace flame::model {

/// Figures for one frame. PSNR uses the full scale of the bit depth as the peak on the
/// dark-subtracted scale: PSNR = 10·log10((2^bits − 1)² / MSE). The flame region is every pixel
/// where the original or the reconstruction reaches `regionFraction` of the original's peak.
/// NCC = Σ(a − ā)(b − b̄) / sqrt(Σ(a − ā)² Σ(b − b̄)²) over the whole frame.
struct FrameQuality {
  double psnrFlame = 0.0;
  double psnrFrame = 0.0;
  double ncc = 0.0;
  double flameFraction = 0.0;  ///< share of the frame's pixels in the flame region
};

/// PSNR is capped at this (an exact reproduction has MSE 0).
inline constexpr double kPsnrCap = 99.0;

FrameQuality measureQuality(const cv::Mat& original, const cv::Mat& reconstruction, int bitDepth,
                            double regionFraction = 0.05);

/// Mean and worst of a run of frames.
struct QualitySummary {
  std::size_t frames = 0;
  FrameQuality mean;
  FrameQuality worst;               ///< the smallest value of each figure
  std::size_t worstFlameFrame = 0;  ///< index of the frame with the worst flame-region PSNR
  void add(const FrameQuality& q, std::size_t index);
  void finish();
  nlohmann::json toJson() const;
  /// The table flamectl report prints.
  std::string table() const;
};

}  // namespace flame::model
