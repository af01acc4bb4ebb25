// FrameSequence: frames stored on disk — a recording, a TIFF stack, an image folder or a video — read in order or by index.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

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

  /// Opens any supported input: NAME.flrec/, a (Big)TIFF stack, a folder of 16-bit PNG/TIFF
  /// images (sorted by name), or a video OpenCV can decode.
  static Result<std::unique_ptr<FrameSequence>> open(const std::string& path, const SequenceOptions& options = {});
};

}  // namespace flame::capture
