// MasterDark: the combined dark (or bias) — level, temporal noise and hot-pixel maps with their header.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "calibration/DarkHeader.h"
#include "capture/Result.h"

namespace flame::calibration {

/// Mask value of a hot pixel in `hotMask` (others are 0).
inline constexpr uint8_t kHotPixel = 255;

/// A master calibration frame. All maps are header.height × header.width.
struct MasterDark {
  DarkHeader header;
  cv::Mat level;    ///< CV_32FC1, DN: expected raw value of an unlit pixel (bias + dark current)
  cv::Mat noise;    ///< CV_32FC1, DN: temporal standard deviation of that pixel over the frames
  cv::Mat hotMask;  ///< CV_8UC1: kHotPixel where the pixel is hot, else 0
  cv::Mat bias;     ///< CV_32FC1 bias level when header.hasBias, else empty

  /// Checks that maps and header agree (sizes, types, finite values in range, NHOTPIX); `name`
  /// prefixes the message. The loader calls it; so does the builder before it hands a dark out.
  Status validate(const std::string& name) const;
};

/// The figures flamectl dark prints: medians over the non-hot pixels.
struct DarkSummary {
  double level = 0.0;        ///< median dark level, DN (bias + dark current)
  double levelSpread = 0.0;  ///< 1.4826·MAD of the level over the sensor (fixed-pattern noise), DN
  double noise = 0.0;        ///< median temporal noise, DN
  bool hasBias = false;
  double biasLevel = 0.0;        ///< median bias, DN (hasBias only)
  double darkCurrent = 0.0;      ///< median (level − bias), DN in this exposure (hasBias only)
  double darkCurrentPerS = 0.0;  ///< darkCurrent per second of exposure beyond the bias's (hasBias only)
  int hotPixels = 0;
  double hotFraction = 0.0;
};
DarkSummary summarize(const MasterDark& dark);

}  // namespace flame::calibration
