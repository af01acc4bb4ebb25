// TiffFile: per-handle libtiff message capture (TIFFOpenExt), memory-backed reading, and single-channel strip pages.
#include "capture/TiffFile.h"

#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace flame::capture {

struct TiffFile::State {
  TIFF* tif = nullptr;
  std::string name;
  std::string message;
  // Reading from memory: the bytes and the position.
  std::string_view bytes;
  uint64_t pos = 0;
};

namespace {

int onError(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* s = static_cast<TiffFile::State*>(user);
  if (s->message.empty()) {
    char buf[512];
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    s->message = std::string(module ? module : "libtiff") + ": " + buf;
  }
  return 1;
}

int onWarning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

struct OptionsDeleter {
  void operator()(TIFFOpenOptions* o) const { TIFFOpenOptionsFree(o); }
};

std::unique_ptr<TIFFOpenOptions, OptionsDeleter> optionsFor(TiffFile::State* s, std::size_t maxAlloc) {
  std::unique_ptr<TIFFOpenOptions, OptionsDeleter> o(TIFFOpenOptionsAlloc());
  TIFFOpenOptionsSetErrorHandlerExtR(o.get(), onError, s);
  TIFFOpenOptionsSetWarningHandlerExtR(o.get(), onWarning, s);
  TIFFOpenOptionsSetMaxSingleMemAlloc(o.get(), static_cast<tmsize_t>(maxAlloc));
  return o;
}

tmsize_t memRead(thandle_t h, void* buf, tmsize_t size) {
  auto* s = static_cast<TiffFile::State*>(h);
  if (size <= 0 || s->pos >= s->bytes.size()) return 0;
  const uint64_t n = std::min<uint64_t>(static_cast<uint64_t>(size), s->bytes.size() - s->pos);
  std::memcpy(buf, s->bytes.data() + s->pos, n);
  s->pos += n;
  return static_cast<tmsize_t>(n);
}
tmsize_t memWrite(thandle_t, void*, tmsize_t) { return 0; }
toff_t memSeek(thandle_t h, toff_t off, int whence) {
  auto* s = static_cast<TiffFile::State*>(h);
  const uint64_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? s->pos : s->bytes.size();
  if (off > UINT64_MAX - base) return static_cast<toff_t>(-1);
  s->pos = base + off;
  return s->pos;
}
int memClose(thandle_t) { return 0; }
toff_t memSize(thandle_t h) { return static_cast<TiffFile::State*>(h)->bytes.size(); }
int memMap(thandle_t, void**, toff_t*) { return 0; }
void memUnmap(thandle_t, void*, toff_t) {}

}  // namespace

TiffFile::TiffFile(std::unique_ptr<State> state) : s_(std::move(state)) {}
TiffFile::TiffFile(TiffFile&&) noexcept = default;
TiffFile& TiffFile::operator=(TiffFile&&) noexcept = default;
TiffFile::~TiffFile() {
  if (s_ && s_->tif) TIFFClose(s_->tif);
}

Result<TiffFile> TiffFile::open(const std::string& path, const char* mode, const std::string& name,
                                std::size_t maxAlloc) {
  auto s = std::make_unique<State>();
  s->name = name;
  auto options = optionsFor(s.get(), maxAlloc);
  s->tif = TIFFOpenExt(path.c_str(), mode, options.get());
  if (!s->tif)
    return fail(name + ": " + (mode[0] == 'r' ? "not a readable TIFF" : "cannot create " + path) +
                (s->message.empty() ? "" : " (" + s->message + ")"));
  return TiffFile(std::move(s));
}

Result<TiffFile> TiffFile::openBytes(std::string_view bytes, const std::string& name, std::size_t maxAlloc) {
  auto s = std::make_unique<State>();
  s->name = name;
  s->bytes = bytes;
  auto options = optionsFor(s.get(), maxAlloc);
  s->tif = TIFFClientOpenExt(name.c_str(), "rm", s.get(), memRead, memWrite, memSeek, memClose, memSize, memMap,
                             memUnmap, options.get());
  if (!s->tif) return fail(name + ": not a readable TIFF" + (s->message.empty() ? "" : " (" + s->message + ")"));
  return TiffFile(std::move(s));
}

void* TiffFile::handle() const { return s_->tif; }
const std::string& TiffFile::message() const { return s_->message; }
void TiffFile::clearMessage() { s_->message.clear(); }
std::string TiffFile::error(const std::string& what) const {
  return s_->name + ": " + what + (s_->message.empty() ? "" : " (" + s_->message + ")");
}

Result<cv::Mat> TiffFile::readPage(int width, int height, int type, const std::string& page,
                                   const std::string& expected) {
  TIFF* tif = s_->tif;
  const bool isFloat = type == CV_32FC1;
  uint32_t w = 0, h = 0;
  uint16_t spp = 1, bps = 1, format = SAMPLEFORMAT_UINT;
  TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &format);
  const std::string at = s_->name + ": " + page;
  if (w != static_cast<uint32_t>(width) || h != static_cast<uint32_t>(height))
    return fail(at + " is " + std::to_string(w) + "x" + std::to_string(h) + " but " + expected + " " +
                std::to_string(width) + "x" + std::to_string(height));
  if (spp != 1) return fail(at + " has " + std::to_string(spp) + " samples per pixel, expected 1");
  if (isFloat && (bps != 32 || format != SAMPLEFORMAT_IEEEFP)) return fail(at + " is not 32-bit float");
  if (!isFloat && (bps != 8 || format != SAMPLEFORMAT_UINT)) return fail(at + " is not 8-bit unsigned");
  if (TIFFIsTiled(tif)) return fail(at + " is tiled; pages are stored in strips");
  if (TIFFScanlineSize64(tif) != static_cast<uint64_t>(w) * (bps / 8)) return fail(at + " has an unexpected row size");
  cv::Mat m(height, width, type);
  for (int y = 0; y < height; ++y)
    if (TIFFReadScanline(tif, m.ptr(y), static_cast<uint32_t>(y), 0) < 0)
      return fail(error(page + " is truncated or corrupt at row " + std::to_string(y)));
  return m;
}

bool TiffFile::nextPage() { return TIFFReadDirectory(s_->tif) != 0; }

Status TiffFile::writePage(const cv::Mat& m, const PageTags& tags) {
  TIFF* tif = s_->tif;
  const bool isFloat = m.type() == CV_32FC1;
  if (!isFloat && m.type() != CV_8UC1)
    return fail(s_->name + ": page " + std::to_string(tags.index) + " is neither float32 nor 8-bit");
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<uint32_t>(m.cols));
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<uint32_t>(m.rows));
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, isFloat ? 32 : 8);
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, isFloat ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  if (tags.deflate) {
    TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
    TIFFSetField(tif, TIFFTAG_PREDICTOR, isFloat ? PREDICTOR_FLOATINGPOINT : PREDICTOR_HORIZONTAL);
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tif, 0));
  } else {
    TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, static_cast<uint32_t>(m.rows));
  }
  TIFFSetField(tif, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
  TIFFSetField(tif, TIFFTAG_PAGENUMBER, static_cast<uint16_t>(tags.index), static_cast<uint16_t>(tags.pages));
  if (tags.pageName) TIFFSetField(tif, TIFFTAG_PAGENAME, tags.pageName);
  TIFFSetField(tif, TIFFTAG_SOFTWARE, "Flame Studio");
  if (tags.description) TIFFSetField(tif, TIFFTAG_IMAGEDESCRIPTION, tags.description->c_str());
  cv::Mat row;
  for (int y = 0; y < m.rows; ++y) {
    row = m.row(y).clone();  // libtiff may modify the buffer (predictor) while encoding
    if (TIFFWriteScanline(tif, row.data, static_cast<uint32_t>(y), 0) < 0)
      return fail(error("cannot write page " + std::to_string(tags.index)));
  }
  if (!TIFFWriteDirectory(tif)) return fail(error("cannot write page " + std::to_string(tags.index)));
  return {};
}

Status TiffFile::close() {
  if (s_->tif) {
    TIFFClose(s_->tif);
    s_->tif = nullptr;
  }
  if (!s_->message.empty()) return fail(error("cannot write"));
  return {};
}

}  // namespace flame::capture
