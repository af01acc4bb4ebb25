// Selection: the curation result on disk (SEL.json) — per-frame verdicts, clean runs, the chosen run.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "core/curation/AnalysisRegion.h"
#include "core/curation/CurationOptions.h"
#include "core/curation/RunSelector.h"
#include "core/curation/Verdict.h"

namespace flame::capture {
class RecordingReader;
}

namespace flame::curation {

/// Enough of a recording to tell it from another one.
struct RecordingIdentity {
  std::string path;
  uint64_t frames = 0;
  int width = 0;
  int height = 0;
  std::string startTime;
  uint64_t firstFrameId = 0;
  uint64_t lastFrameId = 0;

  static RecordingIdentity of(const capture::RecordingReader& reader);
};

/// One page's line in the selection file.
struct FrameEntry {
  std::size_t index = 0;
  uint64_t frameId = 0;
  std::vector<Reason> reasons;  ///< empty: accepted
  int plumes = 0;
  int smokeStreaks = 0;
  bool flamePresent = false;
  int area = 0;
  double light = 0.0;
  int saturatedPixels = 0;
  double saturatedFraction = 0.0;
  cv::Rect boundingBox;
  bool touchesEdge = false;

  bool accepted() const { return reasons.empty(); }
};

/// Clipping over the whole recording (docs/curation.md, "Saturation"). Consumer cameras and 8-bit
/// video clip the core of nearly every frame: then clipping is the recording's, and only frames
/// clipped well beyond its usual share are rejected as saturated.
struct SaturationReport {
  /// Frames holding a flame, and of them those with at least one clipped flame pixel.
  std::size_t flameFrames = 0;
  std::size_t clippedFrames = 0;
  /// Clipped share of all flame pixels of the recording, and of the median flame frame.
  double pixelFraction = 0.0;
  double medianFraction = 0.0;
  /// The clipped share above which a frame was rejected as saturated.
  double limit = 0.0;
  /// More than half the flame frames are clipped beyond max_saturated_fraction: the limit is
  /// kThroughoutFactor × the median frame's share instead.
  bool throughout = false;
  static constexpr double kThroughoutFactor = 1.5;

  /// Share of the flame frames with clipped pixels.
  double frameFraction() const {
    return flameFrames ? static_cast<double>(clippedFrames) / static_cast<double>(flameFrames) : 0.0;
  }
  /// One line: "clipping: 97.5% of the flame frames, 26.1% of the flame pixels (median frame
  /// 26.8%); clipped throughout, so frames are rejected as saturated above 40.2%".
  std::string summary() const;
  /// Measures `frames` and lifts the saturated reason from frames within the limit when the
  /// recording is clipped throughout.
  static SaturationReport apply(std::vector<FrameEntry>& frames, const CurationOptions& options);
};

/// The selection file (docs/curation.md). `fit --selection` loads it, checks it against the
/// recording with checkMatches() and fits the `selected` frames inside region().
struct Selection {
  static constexpr int kFormatVersion = 1;
  /// A selection file is refused above this size (about 330 bytes a frame: 3 million frames).
  static constexpr std::size_t kMaxFileBytes = std::size_t{1} << 30;

  RecordingIdentity recording;
  CurationOptions settings;
  std::string roi;   ///< "x,y,w,h" when --roi restricted the analysis, else ""
  std::string mask;  ///< mask image path when --mask did, else ""
  std::string dark;  ///< dark calibration used, or ""
  /// Without a dark: how the background was estimated (BackgroundModel::description), or "" when
  /// it was estimated from each frame alone.
  std::string background;
  SaturationReport saturation;
  std::vector<FrameEntry> frames;
  std::vector<FrameRun> runs;
  FrameRun selected;
  /// False when no clean run was long enough: the file still holds every verdict ("selected": null),
  /// and fitting from it is refused.
  bool hasSelected = true;
  bool userSelected = false;  ///< --first/--last chose the run, not the score
  std::string source;         ///< the file it was loaded from (for messages), "" when built in memory

  /// Accepted and rejected counts; rejectedBy(r): frames carrying reason r.
  std::size_t acceptedCount() const;
  std::size_t rejectedBy(Reason r) const;

  std::string toString() const;
  /// Writes PATH.tmp, then renames it to `path`. An existing `path` is replaced only when it is a
  /// JSON file, and never when it is (or lies inside, or holds) the recording, the dark or the mask.
  Status save(const std::string& path) const;
  /// Parses and validates (frames numbered in order, runs clean and inside the recording, the
  /// selected run inside one of them). Never throws or crashes on any input; errors name `name`.
  static Result<Selection> fromString(const std::string& text, const std::string& name);
  /// Reads `path` through capture::readBoundedFile (a regular file of at most kMaxFileBytes).
  static Result<Selection> load(const std::string& path);

  /// Fails when the selection was made for another recording (frame count, size, start time or
  /// frame ids differ). The message names both.
  Status checkMatches(const capture::RecordingReader& reader) const;
  Status checkMatches(const RecordingIdentity& identity, const std::vector<uint64_t>& frameIds) const;

  /// The analysed region rebuilt for `width`×`height` frames (reads the mask file).
  Result<AnalysisRegion> region() const;
};

}  // namespace flame::curation
