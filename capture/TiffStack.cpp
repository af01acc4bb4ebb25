// TiffStack: libtiff-based page index and reader; libtiff's messages go to the handle (TiffFile), never to stderr.
#include "capture/TiffStack.h"

#include <sys/stat.h>
#include <tiffio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "capture/Limits.h"

namespace flame::capture {

namespace {

// The first message libtiff reported for this handle since the last call, then cleared.
std::string takeError(TiffFile& file) {
  std::string e = file.message().empty() ? "unreadable TIFF data" : file.message();
  file.clearMessage();
  return e;
}

enum class Whole { Read, NotContiguous, Short, Failed };

/// Reads the current page in one pread straight into `dst` when it is stored uncompressed with its
/// strips one after another, as RecordingWriter writes them. libtiff would seek and read each strip
/// on its own: 250 of each for a 1000x1000 16-bit page. `err` gets errno on Failed.
Whole readWhole(TIFF* tif, int bits, uint8_t* dst, tmsize_t total, int& err) {
  uint16_t compression = COMPRESSION_NONE;
  TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &compression);
  uint64_t* offs = nullptr;
  uint64_t* counts = nullptr;
  const uint32_t strips = TIFFNumberOfStrips(tif);
  if (compression != COMPRESSION_NONE || strips == 0 || !TIFFGetField(tif, TIFFTAG_STRIPOFFSETS, &offs) ||
      !TIFFGetField(tif, TIFFTAG_STRIPBYTECOUNTS, &counts))
    return Whole::NotContiguous;
  uint64_t sum = 0;
  for (uint32_t s = 0; s < strips; ++s) {
    if (offs[s] != offs[0] + sum) return Whole::NotContiguous;
    sum += counts[s];
  }
  if (sum < static_cast<uint64_t>(total)) return Whole::NotContiguous;  // the strip path names what is short
  const int fd = TIFFFileno(tif);
  tmsize_t done = 0;
  while (done < total) {
    const ssize_t n = pread(fd, dst + done, static_cast<size_t>(total - done), static_cast<off_t>(offs[0]) + done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      err = errno;
      return Whole::Failed;
    }
    if (n == 0) return Whole::Short;
    done += n;
  }
  if (bits == 16 && TIFFIsByteSwapped(tif))
    TIFFSwabArrayOfShort(reinterpret_cast<uint16_t*>(dst), static_cast<tmsize_t>(total / 2));
  return Whole::Read;
}

}  // namespace

TiffStack::~TiffStack() = default;

Result<std::unique_ptr<TiffStack>> TiffStack::open(const std::string& path, const Options& options) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return fail(path + ": no such file");
  if (!S_ISREG(st.st_mode)) return fail(path + ": not a regular file");
  if (st.st_size == 0) return fail(path + ": empty file (0 bytes)");
  const uint64_t fileSize = static_cast<uint64_t>(st.st_size);

  std::unique_ptr<TiffStack> stack(new TiffStack());
  stack->path_ = path;
  // "rm": no mmap, so that a file being appended to stays safe to read.
  auto file = TiffFile::open(path, "rm", path, std::size_t{1} << 30);
  if (!file) return std::move(file).takeError();
  stack->file_ = std::make_unique<TiffFile>(std::move(*file));
  TIFF* tif = static_cast<TIFF*>(stack->file_->handle());

  auto pageError = [&](size_t page, const std::string& what) {
    return fail(path + ": page " + std::to_string(page) + ": " + what);
  };
  size_t page = 0;
  while (page < options.maxPages) {
    uint32_t w = 0, h = 0;
    uint16_t bps = 0, spp = 1, fmt = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
    TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h);
    TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &bps);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &fmt);
    TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &planar);
    std::string bad;
    if (w == 0 || h == 0 || w > 65535 || h > 65535)
      bad = "image size " + std::to_string(w) + "x" + std::to_string(h) + " out of range";
    else if (!framePixelsOk(w, h))
      bad = "image size " + framePixelsError(w, h);
    else if (fmt == SAMPLEFORMAT_IEEEFP)
      bad = std::to_string(bps) +
            "-bit floating-point samples are not unsigned integers (frames are 8- or 16-bit camera data)";
    else if (fmt != SAMPLEFORMAT_UINT)
      bad = "samples are not unsigned integers";
    else if (bps != 8 && bps != 16)
      bad = "unsupported bits per sample " + std::to_string(bps) + " (8 or 16)";
    else if (spp != 1 && spp != 3 && spp != 4)
      bad = "unsupported samples per pixel " + std::to_string(spp);
    else if (spp > 1 && planar != PLANARCONFIG_CONTIG)
      bad = "planar colour layout is not supported";
    else if (TIFFIsTiled(tif))
      bad = "tiled TIFF is not supported";
    else if (page > 0 && (static_cast<int>(w) != stack->width_ || static_cast<int>(h) != stack->height_ ||
                          bps != stack->bits_ || spp != stack->samples_))
      bad = "size or layout differs from page 0";
    if (bad.empty()) {
      // Every strip must lie inside the file.
      uint64_t* offs = nullptr;
      uint64_t* counts = nullptr;
      uint32_t strips = TIFFNumberOfStrips(tif);
      if (!TIFFGetField(tif, TIFFTAG_STRIPOFFSETS, &offs) || !TIFFGetField(tif, TIFFTAG_STRIPBYTECOUNTS, &counts) ||
          strips == 0) {
        bad = "no image data";
      } else {
        for (uint32_t s = 0; s < strips && bad.empty(); ++s)
          if (offs[s] > fileSize || counts[s] > fileSize - offs[s])
            bad = "image data extends past the end of the file (truncated)";
      }
    }
    if (!bad.empty()) {
      if (options.tolerateTruncation && page > 0) {
        stack->truncated_ = true;
        break;
      }
      return pageError(page, bad);
    }
    if (page == 0) {
      stack->width_ = static_cast<int>(w);
      stack->height_ = static_cast<int>(h);
      stack->bits_ = bps;
      stack->samples_ = spp;
    }
    stack->offsets_.push_back(TIFFCurrentDirOffset(tif));
    ++page;
    if (page >= options.maxPages) break;
    stack->file_->clearMessage();
    if (!TIFFReadDirectory(tif)) {
      if (!stack->file_->message().empty()) {
        std::string e = takeError(*stack->file_);
        if (options.tolerateTruncation) {
          stack->truncated_ = true;
          break;
        }
        return pageError(page, "damaged page chain (" + e + ")");
      }
      break;  // the last page
    }
  }
  return stack;
}

Status TiffStack::read(std::size_t index, cv::Mat& out) {
  if (index >= offsets_.size())
    return fail(path_ + ": page " + std::to_string(index) + " does not exist (" + std::to_string(offsets_.size()) +
                " pages)");
  TIFF* tif = static_cast<TIFF*>(file_->handle());
  file_->clearMessage();
  if (!TIFFSetSubDirectory(tif, offsets_[index]))
    return fail(path_ + ": page " + std::to_string(index) + ": " + takeError(*file_));
  const int type = bits_ == 8 ? CV_8UC(samples_) : CV_16UC(samples_);
  cv::Mat* target = &out;
  cv::Mat colour;
  if (samples_ > 1) target = &colour;
  if (target->rows != height_ || target->cols != width_ || target->type() != type || !target->isContinuous())
    target->create(height_, width_, type);
  const tmsize_t total = static_cast<tmsize_t>(target->total() * target->elemSize());
  uint8_t* dst = target->ptr<uint8_t>();
  int err = 0;
  switch (readWhole(tif, bits_, dst, total, err)) {
    case Whole::Read:
      if (samples_ > 1) cv::cvtColor(colour, out, samples_ == 3 ? cv::COLOR_RGB2GRAY : cv::COLOR_RGBA2GRAY);
      return {};
    case Whole::Short:
      return fail(path_ + ": page " + std::to_string(index) + ": image data is shorter than the image (truncated)");
    case Whole::Failed:
      return fail(path_ + ": page " + std::to_string(index) + ": read error: " + std::strerror(err));
    case Whole::NotContiguous:
      break;  // compressed, or strips scattered: libtiff decodes it strip by strip
  }
  tmsize_t done = 0;
  const uint32_t strips = TIFFNumberOfStrips(tif);
  for (uint32_t s = 0; s < strips && done < total; ++s) {
    tmsize_t n = TIFFReadEncodedStrip(tif, s, dst + done, total - done);
    if (n < 0)
      return fail(path_ + ": page " + std::to_string(index) + ": cannot decode image data (" + takeError(*file_) + ")");
    done += n;
  }
  if (done < total)
    return fail(path_ + ": page " + std::to_string(index) + ": image data is shorter than the image (truncated)");
  if (samples_ > 1) cv::cvtColor(colour, out, samples_ == 3 ? cv::COLOR_RGB2GRAY : cv::COLOR_RGBA2GRAY);
  return {};
}

}  // namespace flame::capture
