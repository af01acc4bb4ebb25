// ArrivedBytes: tells, in a frame buffer pre-filled with a known pattern, which bytes the transport wrote and which
// rows lost pixels.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Frame.h"
#include "capture/formats/PixelFormat.h"

namespace flame::capture {

/// Aravis says only that a GigE Vision frame missed packets, not which: the bytes of a lost packet
/// keep whatever the buffer held before. Every buffer is therefore filled with a pseudo-random
/// pattern before it is queued; afterwards, a run of bytes still equal to the pattern never
/// arrived. Blocks of kBlock bytes are compared (a real block matching 16 pattern bytes has odds of
/// 2^-128), then each run is widened byte by byte into the partial blocks at its ends.
class ArrivedBytes {
 public:
  static constexpr std::size_t kBlock = 16;

  /// The pattern for buffers of `size` bytes (deterministic; regenerated when the size changes).
  const std::vector<uint8_t>& pattern(std::size_t size);
  /// Byte ranges [begin, end) of `data` (size bytes, pre-filled with pattern(size)) that still hold
  /// the pattern, in order.
  std::vector<std::pair<std::size_t, std::size_t>> missing(const uint8_t* data, std::size_t size);

  /// Zeroes in `image` (CV_16UC1, continuous, width × height of `format`, no row padding) the pixels
  /// any missing byte range touches and records their rows in `info` (missingLines, missingRows).
  /// Returns the number of missing rows.
  static uint32_t applyMissing(const std::vector<std::pair<std::size_t, std::size_t>>& ranges,
                               const PixelFormat& format, cv::Mat& image, FrameInfo& info);

 private:
  std::vector<uint8_t> pattern_;
};

}  // namespace flame::capture
