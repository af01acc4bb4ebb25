// DisplayMapper: turns a 16-bit camera frame into an 8-bit display image through a display range, with its histogram.
#pragma once

#include <cstdint>
#include <vector>

#include <QImage>
#include <opencv2/core.hpp>

#include "capture/Frame.h"

namespace flame::gui {

/// How raw values map to grey levels. With autoStretch the range is taken from the frame itself
/// (low and high percentiles); otherwise [low, high] in the frame's digital numbers.
struct DisplayRange {
  bool autoStretch = true;
  int low = 0;
  int high = 4095;
  bool markSaturated = true;  ///< paint pixels at full scale red
};

/// A frame ready to paint, produced off the GUI thread.
struct DisplayFrame {
  QImage image;                     ///< Format_RGB32, the frame's size
  std::vector<uint32_t> histogram;  ///< kHistogramBins bins over [0, 2^bitDepth − 1]
  int bitDepth = 12;
  int low = 0;  ///< the range applied (the stretch result when autoStretch)
  int high = 0;
  uint64_t saturated = 0;  ///< pixels at full scale
  uint64_t frameId = 0;
  cv::Mat raw;  ///< the frame's own numbers (CV_16UC1, a copy owned here) for the pixel readout; set by PreviewWorker
  static constexpr int kHistogramBins = 256;
};

/// Maps a frame for display; cost is one lookup per pixel (a few ms for a megapixel).
DisplayFrame mapForDisplay(const capture::Frame& frame, const DisplayRange& range);

/// Grey image of a float (or 16-bit) map between `low` and `high` (low == high: its min and max),
/// for dark levels, model renders and eigenflames. Negative-going maps keep their sign with
/// `diverging` (blue below zero, red above).
QImage floatToImage(const cv::Mat& map, double low = 0.0, double high = 0.0, bool diverging = false);

}  // namespace flame::gui
