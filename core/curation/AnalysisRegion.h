// AnalysisRegion: the part of the frame curation (and later fitting) looks at — whole frame, ROI or mask.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "capture/Roi.h"

namespace flame::curation {

/// Where the flame is to be looked for: the whole frame, a rectangle (`--roi`) or a mask image
/// (`--mask`, nonzero = analysed) that leaves out a candle body, a wick holder or a reflection.
/// "The region's edge" is the border of this region: a flame touching it is cut off.
class AnalysisRegion {
 public:
  AnalysisRegion() = default;
  static AnalysisRegion whole(int width, int height);
  /// Fails when the rectangle does not lie inside a width×height frame (message names `what`).
  static Result<AnalysisRegion> fromRoi(const capture::Roi& roi, int width, int height,
                                        const std::string& what = "--roi");
  /// `mask`: any single- or multi-channel image of the frame's size; a pixel is analysed when any
  /// channel is nonzero. `what` names the mask (file) in errors.
  static Result<AnalysisRegion> fromMask(const cv::Mat& mask, int width, int height, const std::string& what);
  /// Reads a mask image (PNG, TIFF, …) and calls fromMask.
  static Result<AnalysisRegion> loadMask(const std::string& path, int width, int height);

  int width() const { return mask_.cols; }
  int height() const { return mask_.rows; }
  bool empty() const { return mask_.empty(); }
  /// CV_8UC1, frame-sized, 255 where analysed.
  const cv::Mat& mask() const { return mask_; }
  /// The bounding rectangle of the analysed pixels.
  cv::Rect bounds() const { return bounds_; }
  /// True when the region is exactly its bounding rectangle.
  bool rectangular() const { return rectangular_; }
  int pixelCount() const { return pixels_; }
  /// "whole frame", "roi 10,20,300,400" or "mask PATH", for the selection file and messages.
  const std::string& description() const { return description_; }
  /// The ROI (whole frame or --roi) or an empty Roi for a mask.
  capture::Roi roi() const;

 private:
  cv::Mat mask_;
  cv::Rect bounds_;
  bool rectangular_ = true;
  int pixels_ = 0;
  std::string description_;
};

}  // namespace flame::curation
