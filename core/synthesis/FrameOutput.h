// FrameOutput: where rendered flames go — an MP4, a .flrec recording, or a folder of RGB PNGs — chosen by the path.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/FramePool.h"
#include "capture/OutputPolicy.h"
#include "capture/RecordingWriter.h"
#include "core/synthesis/Colormap.h"
#include "core/synthesis/DisplayMapping.h"
#include "core/synthesis/VideoEncoder.h"

namespace flame::synthesis {

struct OutputOptions {
  int width = 0;
  int height = 0;
  int bitDepth = 12;
  double fps = 40.0;
  bool overwrite = false;  ///< replace an existing output of the same kind (a video, a recording, a PNG folder)
  std::string preset = "ultrafast";  ///< x264 preset for MP4 (the fastest: docs/performance.md)
  std::string source = "synthesis";  ///< recorded as the backend of a .flrec
  /// The resolved range write() maps through (MP4, PNG), recorded in the export's metadata: the MP4's
  /// "comment" tag and a PNG folder's display.json hold {"display": DisplayMapping::toJson()}. A
  /// .flrec keeps the raw values and records nothing. Default: absolute.
  DisplayMapping display{DisplayMapping::Mode::Absolute, 0, 0};
  /// The colour map's name ("learned", "flame", a LUT file's path), recorded beside the display
  /// range as "colour" when not empty.
  std::string colour;
  /// MP4: the frames come colour-mapped already, through writeRgb() (ffmpeg converts them to YUV).
  /// Otherwise write() maps them straight to YUV 4:2:0 (Colormap::applyYuv420) and ffmpeg converts
  /// nothing, and writeRgb() is refused.
  bool rgbFrames = false;
};

/// `OUT.mp4` (H.264 of the colour-mapped frames), `OUT.flrec` (16-bit grayscale, the raw values,
/// replays like a camera) or any other path: a folder of RGB PNGs `frame_000000.png` … and display.json. Every kind is
/// written under a temporary name and renamed into place by close(); abort() (or destruction without close) removes it,
/// so nothing half-written passes for a whole output. MP4 frames and recording pages are written on
/// a thread of their own (VideoEncoder's, RecordingWriter's) while the caller makes the next ones;
/// write() waits when a few are queued, and returns the writer's error once it has one.
class FrameOutput {
 public:
  enum class Kind { Mp4, Recording, PngFolder };
  static Kind kindOf(const std::string& path);
  /// What the output policy calls the kind written at `path` (a video, a recording, a folder of
  /// exported frames): an existing thing there is replaced only when it is one.
  static capture::OutputKind outputKindOf(const std::string& path);

  ~FrameOutput();
  Status open(const std::string& path, const OutputOptions& options, const Colormap& colormap);
  /// A CV_16UC1 frame on [0, 2^bitDepth − 1]; colour-mapped for MP4 and PNG.
  Status write(const cv::Mat& frame16);
  /// An already colour-mapped CV_8UC3 RGB frame (side-by-side panels); not for recordings, and for
  /// an MP4 only when opened with rgbFrames.
  Status writeRgb(const cv::Mat& rgb);
  Status close();
  void abort();
  uint64_t written() const { return written_; }
  Kind kind() const { return kind_; }

 private:
  Kind kind_ = Kind::Mp4;
  std::string path_, tmp_;
  OutputOptions options_;
  const Colormap* colormap_ = nullptr;
  VideoEncoder video_;
  std::unique_ptr<capture::RecordingWriter> recording_;
  /// A recording's frames on their way to its writer thread, which writes while the next is rendered.
  std::unique_ptr<capture::FramePool> pool_;
  cv::Mat rgb_, bgr_, yuv_;
  uint64_t written_ = 0;
  bool open_ = false;
};

}  // namespace flame::synthesis
