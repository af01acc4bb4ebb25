// BackgroundModel: a per-pixel static background estimated from the recording itself, standing in for a dark.
#pragma once

#include <cstddef>
#include <string>

#include <opencv2/core.hpp>

#include "capture/FrameSequence.h"
#include "capture/Result.h"

namespace flame::curation {

/// Real clips come without dark frames, and often with a lit, static scene behind the flame (a
/// glass jar, a wall, a reflection). This estimates that scene per pixel from the recording's own
/// frames: the temporal median where a pixel never changes beyond its noise, and where the flame
/// passes, its low temporal percentile (the flame leaves it now and then) or, where the flame never
/// leaves, the static background around it filled in (docs/curation.md, "Background without a
/// dark"). It goes wherever a dark's level and noise maps go: curation, fitting, the edge tests.
struct BackgroundModel {
  /// Frames it looks at, spread evenly over the recording (fewer when the recording is shorter).
  static constexpr int kMaxFrames = 32;
  /// Fewer frames than this cannot tell a flickering flame from the scene: callers then fall back
  /// to what they do without (curation: a level per frame; fitting: the frames as recorded).
  static constexpr std::size_t kMinFrames = 16;
  /// The low temporal percentile taken where the flame passes.
  static constexpr double kLowPercentile = 0.1;

  cv::Mat level;             ///< CV_32F, frame-sized: DN of the static scene (bias and fixed pattern included)
  cv::Mat noise;             ///< CV_32F, frame-sized: temporal noise σ in DN
  int frames = 0;            ///< frames it was estimated from
  double flameShare = 0.0;   ///< share of the pixels the flame passes over (not static)
  double filledShare = 0.0;  ///< share filled in from around, where the flame never left
  double noiseLevel = 0.0;   ///< the typical σ of a static pixel in DN

  /// Estimates the background of `sequence` from at most kMaxFrames frames. Fails naming the
  /// sequence when a frame cannot be read or the sequence is empty.
  static Result<BackgroundModel> estimate(capture::FrameSequence& sequence, int maxFrames = kMaxFrames);

  /// One line for the output: "background estimated from N frames (temporal median; the flame
  /// passes over P % of the pixels, F % filled in)".
  std::string description() const;
};

}  // namespace flame::curation
