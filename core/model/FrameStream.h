// FrameStream: the frames a fit reads, by index, from a recording or from memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Frame.h"
#include "capture/Result.h"

namespace flame::model {

/// Frames for fitting and reporting. The model reads the stream twice (shape pass, then PCA) and
/// never holds more than a few frames, so a 1000-frame recording fits in little memory.
/// Not thread-safe: the model serialises read() calls.
class FrameStream {
 public:
  virtual ~FrameStream() = default;
  virtual std::size_t size() const = 0;
  virtual int width() const = 0;
  virtual int height() const = 0;
  virtual int bitDepth() const = 0;
  /// Names the source in error messages (usually the recording's path).
  virtual std::string name() const = 0;
  /// Reads frame `index` into `out`: image CV_16UC1 (or CV_32FC1 from memory) and its metadata.
  /// The stream writes into out.image or replaces it, never into a buffer another caller holds.
  virtual Status read(std::size_t index, capture::Frame& out) = 0;
};

/// The error of frame `index` (recording id `id`) of `stream`: "NAME: frame I (id N): what" — the
/// form every pass over a stream reports a bad frame in.
inline Error frameError(const FrameStream& stream, std::size_t index, uint64_t id, const std::string& what) {
  return fail(stream.name() + ": frame " + std::to_string(index) + " (id " + std::to_string(id) + "): " + what);
}

/// Frames already in memory (tests, benchmarks, the GUI's current selection). Not owning
/// beyond the cv::Mat reference counts.
class MatFrameStream : public FrameStream {
 public:
  MatFrameStream(std::vector<cv::Mat> images, int bitDepth, std::string name = "memory",
                 std::vector<uint64_t> frameIds = {});
  std::size_t size() const override { return images_.size(); }
  int width() const override { return images_.empty() ? 0 : images_[0].cols; }
  int height() const override { return images_.empty() ? 0 : images_[0].rows; }
  int bitDepth() const override { return bitDepth_; }
  std::string name() const override { return name_; }
  /// Shares the stored image (no copy): the model only reads it.
  Status read(std::size_t index, capture::Frame& out) override;

 private:
  std::vector<cv::Mat> images_;
  std::vector<uint64_t> ids_;
  int bitDepth_;
  std::string name_;
};

}  // namespace flame::model
