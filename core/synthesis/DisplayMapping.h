// DisplayMapping: which raw intensities an 8-bit export shows as black and as full scale — auto (the flame's robust
// peak, the studio's stretch), absolute, or a given range.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "capture/Result.h"

namespace flame::synthesis {

/// The studio's auto stretch, from a histogram of digital numbers (counts[v] pixels of value v):
/// low is the value below which 0.5 % of the pixels lie, high the one below which 99.9 % lie — the
/// flame's robust peak, above the few hot or saturated pixels. high > low always (when there is room).
struct StretchRange {
  int low = 0;
  int high = 0;
};
StretchRange stretchRange(const std::vector<uint64_t>& counts);

/// Adds the pixels of a CV_16UC1 or CV_32FC1 image (rounded, clamped to [0, maxValue]) to a
/// histogram of maxValue + 1 bins (resized to that when it is not).
void addToHistogram(const cv::Mat& image, int maxValue, std::vector<uint64_t>& counts);

/// How an export maps intensities to its 8-bit colour map: `--display auto|absolute|MIN,MAX`.
/// A .flrec output never maps: it keeps the raw 16-bit values for analysis.
struct DisplayMapping {
  enum class Mode { Auto, Absolute, Range };
  Mode mode = Mode::Auto;
  double low = 0;   ///< Range: as given; resolved: the digital number shown black
  double high = 0;  ///< Range: as given; resolved: the digital number shown at full scale

  /// "auto", "absolute" or "MIN,MAX" (digital numbers, 0 ≤ MIN < MAX ≤ 65535); errors name `option`.
  static Result<DisplayMapping> parse(const std::string& spec, const std::string& option = "--display");
  /// The spelling parse() reads back.
  std::string spec() const;
  /// The range applied to frames of `bitDepth` bits: Absolute → [0, 2^bitDepth − 1]; Range → as
  /// given; Auto → stretchRange() of the pixels of `samples` (the whole export uses one range, so
  /// it does not flicker). Auto without samples (or an all-black one) falls back to absolute.
  DisplayMapping resolved(const std::vector<cv::Mat>& samples, int bitDepth) const;
  /// {"mode", "low", "high", "full_scale"}: what an export's metadata records.
  nlohmann::json toJson(int bitDepth) const;
};

}  // namespace flame::synthesis
