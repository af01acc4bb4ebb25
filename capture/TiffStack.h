// TiffStack: a multi-page (Big)TIFF of grayscale pages, indexed once and read page by page.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "capture/TiffFile.h"

namespace flame::capture {

/// Reads grayscale (or RGB, converted to luminance) 8- or 16-bit pages with libtiff. open() walks
/// the page chain and validates every page (same size, supported layout, data inside the file), so
/// that read() cannot fail on structure later. Errors name the file and page.
class TiffStack {
 public:
  struct Options {
    /// Stop indexing at the first unreadable page instead of failing (for interrupted recordings).
    bool tolerateTruncation = false;
    std::size_t maxPages = SIZE_MAX;  ///< index at most this many pages
  };
  static Result<std::unique_ptr<TiffStack>> open(const std::string& path, const Options& options);
  static Result<std::unique_ptr<TiffStack>> open(const std::string& path) { return open(path, Options{}); }
  ~TiffStack();

  std::size_t pages() const { return offsets_.size(); }
  int width() const { return width_; }
  int height() const { return height_; }
  int bitsPerSample() const { return bits_; }
  /// True when indexing stopped early at a damaged page (only with tolerateTruncation).
  bool truncated() const { return truncated_; }
  const std::string& path() const { return path_; }

  /// Page `index` as CV_8UC1 or CV_16UC1 (per bitsPerSample()); `out` is reused when it fits.
  Status read(std::size_t index, cv::Mat& out);

 private:
  TiffStack() = default;
  std::string path_;
  std::unique_ptr<TiffFile> file_;
  std::vector<uint64_t> offsets_;
  int width_ = 0, height_ = 0, bits_ = 0, samples_ = 1;
  bool truncated_ = false;
  std::vector<uint8_t> buffer_;
};

}  // namespace flame::capture
