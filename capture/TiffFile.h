// TiffFile: one libtiff handle whose messages are kept (never printed), and the single-channel strip pages that the
// dark file and the model folder store.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "capture/Result.h"

namespace flame::capture {

/// A TIFF opened for reading (from a file or from bytes in memory) or writing. libtiff's errors
/// go to this handle, not to stderr: the first one is kept and added to the messages that name
/// the file. Not thread-safe; movable.
class TiffFile {
 public:
  /// `mode` is libtiff's ("r", "rm", "w", ...); `name` names the file in messages (usually `path`).
  /// `maxAlloc` bounds any single allocation libtiff makes for this file.
  static Result<TiffFile> open(const std::string& path, const char* mode, const std::string& name,
                               std::size_t maxAlloc = std::size_t{512} << 20);
  /// Reads from `bytes`, which must outlive the TiffFile.
  static Result<TiffFile> openBytes(std::string_view bytes, const std::string& name, std::size_t maxAlloc);

  TiffFile(TiffFile&&) noexcept;
  TiffFile& operator=(TiffFile&&) noexcept;
  ~TiffFile();

  /// The TIFF* (opaque here so that users need not include tiffio.h).
  void* handle() const;
  /// The first message libtiff reported since the last clearMessage(), or "".
  const std::string& message() const;
  void clearMessage();
  /// "NAME: what (libtiff's message)" — the message part only when libtiff said something.
  std::string error(const std::string& what) const;

  /// The current page as a single-channel image of `type` (CV_32FC1: 32-bit IEEE float, or
  /// CV_8UC1: 8-bit unsigned) and the given size, stored in strips. Every mismatch is an error
  /// "NAME: PAGE ..." where `page` names the page and `expected` says where the size comes from
  /// (e.g. "the header says").
  Result<cv::Mat> readPage(int width, int height, int type, const std::string& page, const std::string& expected);
  /// Moves to the next page; false after the last one.
  bool nextPage();

  struct PageTags {
    bool deflate = false;                      ///< Deflate with the matching predictor, else uncompressed
    const char* pageName = nullptr;            ///< PAGENAME, when set
    const std::string* description = nullptr;  ///< IMAGEDESCRIPTION, when set
    int index = 0, pages = 1;                  ///< PAGENUMBER
  };
  /// Appends `image` (CV_32FC1 or CV_8UC1) as a page.
  Status writePage(const cv::Mat& image, const PageTags& tags);
  /// Closes the file (writing flushes here); the message says whether libtiff complained.
  Status close();

  /// The handle and its messages (defined in TiffFile.cpp; libtiff's callbacks reach it).
  struct State;

 private:
  explicit TiffFile(std::unique_ptr<State> state);
  std::unique_ptr<State> s_;
};

}  // namespace flame::capture
