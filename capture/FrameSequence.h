// FrameSequence: frames stored on disk — a recording, a TIFF stack, an image folder or a video — read in order or by
// index.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "capture/Frame.h"
#include "capture/Result.h"

namespace flame::capture {

struct SequenceOptions {
  int bitDepth = 12;  ///< depth into which 8-bit data is scaled; 16-bit data that fits it is kept as is
};

/// Frames on disk. Not thread-safe: one reader per thread. Every error names the file.
class FrameSequence {
 public:
  virtual ~FrameSequence() = default;

  /// Frames in the sequence (for a video: as counted when opened).
  virtual std::size_t size() const = 0;
  virtual int width() const = 0;
  virtual int height() const = 0;
  virtual int bitDepth() const = 0;
  /// Nominal frames per second; 0 when the file says nothing.
  virtual double fps() const = 0;
  virtual std::string path() const = 0;

  /// Reads frame `index` into `out` (out.image is reused when it has the right size and type).
  virtual Status read(std::size_t index, Frame& out) = 0;
  /// Whether the frames are colour (a colour video or a folder of colour images): read() gives
  /// their luminance, readColour() the colour itself.
  virtual bool hasColour() const { return false; }
  /// Frame `index` as decoded, 8-bit BGR (OpenCV's order): what read() turned to luminance. An
  /// error naming the file for a sequence without colour.
  virtual Status readColour(std::size_t index, cv::Mat& bgr);

  /// Opens any supported input: NAME.flrec/, a (Big)TIFF stack, a folder of 16-bit PNG/TIFF
  /// images (in natural order of their names: naturalOrder), or a video OpenCV can decode.
  static Result<std::unique_ptr<FrameSequence>> open(const std::string& path, const SequenceOptions& options = {});
};

/// The frame order of an image folder's file names: natural order, where a run of digits compares
/// as the number it spells (f2 before f10, frame_9 before frame_10) and the rest as text. Two names
/// that differ only in zeros leading a number (f01.png and f1.png) have no clear order: refused with
/// one line naming `folder` and both files.
Result<std::vector<std::string>> naturalOrder(std::vector<std::string> names, const std::string& folder);

}  // namespace flame::capture
