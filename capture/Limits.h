// Limits: the bounds every reader checks a size or rate read from a file or an option against, before allocating.
#pragma once

#include <cstdint>
#include <string>

namespace flame::capture {

/// The most pixels a frame may have: 64 Mi (8192 × 8192, 128 MiB at 16 bits). Every frame size read
/// from a file or an option is checked against it before a buffer is allocated, so that a damaged
/// header (65535 × 65535 in model.json asked OpenCV for 17 GB) is an error naming its source.
inline constexpr std::uint64_t kMaxFramePixels = std::uint64_t{1} << 26;

inline bool framePixelsOk(std::int64_t width, std::int64_t height) {
  return width > 0 && height > 0 &&
         static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) <= kMaxFramePixels;
}

/// "W x H is N pixels, more than the 67108864 (8192x8192) a frame may have", for a size that is not ok.
inline std::string framePixelsError(std::int64_t width, std::int64_t height) {
  return std::to_string(width) + "x" + std::to_string(height) + " is " +
         std::to_string(static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height)) +
         " pixels, more than the " + std::to_string(kMaxFramePixels) + " (8192x8192) a frame may have";
}

/// The highest frame rate a recording (or a model's source) may state, in frames per second.
inline constexpr double kMaxFps = 1e6;

}  // namespace flame::capture
