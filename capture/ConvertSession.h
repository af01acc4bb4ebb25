// ConvertSession: turn a video, TIFF stack or image folder into a .flrec recording — the loop flamectl convert runs.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "capture/Result.h"

namespace flame::capture {

struct ConvertSettings {
  std::string input;  ///< video, multi-page TIFF or folder of 16-bit PNG/TIFF images
  std::string out;    ///< NAME.flrec
  int bitDepth = 12;  ///< the depth 8-bit data is scaled into (8, 10, 12)
  double fps = 0;     ///< 0: the input's rate, else 40
  bool deflate = false;
  bool overwrite = false;

  /// Messages name the field ("bit_depth: ...", "fps: ...").
  Status check() const;
};

struct ConvertSummary {
  uint64_t frames = 0;
  int width = 0, height = 0, bitDepth = 0;
  double fps = 0;
};

/// Converts frame by frame under NAME.flrec.partial and renames it into place when whole: a
/// failed or cancelled conversion leaves nothing that could pass for a finished recording. NAME.flrec
/// must not be, hold or lie inside the input, and overwrite replaces only a recording.
/// `progress(done, total)` runs on the calling thread.
Result<ConvertSummary> convert(const ConvertSettings& settings,
                               const std::function<void(uint64_t done, uint64_t total)>& progress = {},
                               const std::atomic<bool>* cancel = nullptr);

}  // namespace flame::capture
