// The .fldark file: libtiff in and out of memory, and the validation of every page against the header.
#include "calibration/DarkFile.h"

#include <tiffio.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "capture/FileIo.h"

namespace flame::calibration {

namespace {

constexpr const char* kPageNames[] = {"level", "noise", "hotmask", "bias"};
// Bytes a loader will look at: 4 float32 pages of 65535² would be 64 GiB; no camera we support
// comes near 256 MP, so anything larger is refused before libtiff allocates.
constexpr uint64_t kMaxPixels = uint64_t{256} << 20;
constexpr uint64_t kMaxFileBytes = uint64_t{6} << 30;

// libtiff reports through callbacks; keep the first message so the error says what libtiff saw,
// instead of letting it print to stderr.
struct TiffMessages {
  std::string first;
};

int onTiffError(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* m = static_cast<TiffMessages*>(user);
  if (m->first.empty()) {
    char buf[512];
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    m->first = std::string(module ? module : "libtiff") + ": " + buf;
  }
  return 1;
}

int onTiffWarning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

struct OptionsDeleter {
  void operator()(TIFFOpenOptions* o) const { TIFFOpenOptionsFree(o); }
};
struct TiffDeleter {
  void operator()(TIFF* t) const { TIFFClose(t); }
};
using TiffPtr = std::unique_ptr<TIFF, TiffDeleter>;

std::unique_ptr<TIFFOpenOptions, OptionsDeleter> makeOptions(TiffMessages& messages) {
  std::unique_ptr<TIFFOpenOptions, OptionsDeleter> o(TIFFOpenOptionsAlloc());
  TIFFOpenOptionsSetErrorHandlerExtR(o.get(), onTiffError, &messages);
  TIFFOpenOptionsSetWarningHandlerExtR(o.get(), onTiffWarning, &messages);
  TIFFOpenOptionsSetMaxSingleMemAlloc(o.get(), static_cast<tmsize_t>(kMaxPixels * 4));
  return o;
}

// A read-only view of bytes for TIFFClientOpen.
struct MemoryFile {
  std::string_view bytes;
  uint64_t pos = 0;
};

tmsize_t memRead(thandle_t h, void* buf, tmsize_t size) {
  auto* f = static_cast<MemoryFile*>(h);
  if (size <= 0 || f->pos >= f->bytes.size()) return 0;
  uint64_t n = std::min<uint64_t>(static_cast<uint64_t>(size), f->bytes.size() - f->pos);
  std::memcpy(buf, f->bytes.data() + f->pos, n);
  f->pos += n;
  return static_cast<tmsize_t>(n);
}
tmsize_t memWrite(thandle_t, void*, tmsize_t) { return 0; }
toff_t memSeek(thandle_t h, toff_t off, int whence) {
  auto* f = static_cast<MemoryFile*>(h);
  uint64_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? f->pos : f->bytes.size();
  if (off > UINT64_MAX - base) return static_cast<toff_t>(-1);
  f->pos = base + off;
  return f->pos;
}
int memClose(thandle_t) { return 0; }
toff_t memSize(thandle_t h) { return static_cast<MemoryFile*>(h)->bytes.size(); }
int memMap(thandle_t, void**, toff_t*) { return 0; }
void memUnmap(thandle_t, void*, toff_t) {}

std::string tiffError(const std::string& name, const TiffMessages& m, const std::string& what) {
  return name + ": " + what + (m.first.empty() ? "" : " (" + m.first + ")");
}

Status writePage(TIFF* tif, const cv::Mat& m, int index, int pages, const std::string* description,
                 const std::string& name, const TiffMessages& messages) {
  const bool isFloat = m.type() == CV_32FC1;
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<uint32_t>(m.cols));
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<uint32_t>(m.rows));
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, isFloat ? 32 : 8);
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, isFloat ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
  TIFFSetField(tif, TIFFTAG_PREDICTOR, isFloat ? PREDICTOR_FLOATINGPOINT : PREDICTOR_HORIZONTAL);
  TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tif, 0));
  TIFFSetField(tif, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
  TIFFSetField(tif, TIFFTAG_PAGENUMBER, static_cast<uint16_t>(index), static_cast<uint16_t>(pages));
  TIFFSetField(tif, TIFFTAG_PAGENAME, kPageNames[index]);
  TIFFSetField(tif, TIFFTAG_SOFTWARE, "Flame Studio");
  if (description) TIFFSetField(tif, TIFFTAG_IMAGEDESCRIPTION, description->c_str());
  cv::Mat row;
  for (int y = 0; y < m.rows; ++y) {
    row = m.row(y).clone();  // libtiff may modify the buffer (predictor) while encoding
    if (TIFFWriteScanline(tif, row.data, static_cast<uint32_t>(y), 0) < 0)
      return fail(tiffError(name, messages, "cannot write page " + std::to_string(index)));
  }
  if (!TIFFWriteDirectory(tif)) return fail(tiffError(name, messages, "cannot write page " + std::to_string(index)));
  return {};
}

// Reads the current directory as a page of the expected type and size.
Result<cv::Mat> readPage(TIFF* tif, int index, bool isFloat, const DarkHeader& h, const std::string& name,
                         const TiffMessages& messages) {
  std::string page = "page " + std::to_string(index) + " (" + kPageNames[index] + ")";
  uint32_t w = 0, hgt = 0;
  uint16_t spp = 1, bps = 1, format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
  TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &hgt);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &format);
  TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &planar);
  if (w != static_cast<uint32_t>(h.width) || hgt != static_cast<uint32_t>(h.height))
    return fail(name + ": " + page + " is " + std::to_string(w) + "x" + std::to_string(hgt) + " but the header says " +
                std::to_string(h.width) + "x" + std::to_string(h.height));
  if (spp != 1) return fail(name + ": " + page + " has " + std::to_string(spp) + " samples per pixel, expected 1");
  if (isFloat && (bps != 32 || format != SAMPLEFORMAT_IEEEFP))
    return fail(name + ": " + page + " is not 32-bit float");
  if (!isFloat && (bps != 8 || format != SAMPLEFORMAT_UINT)) return fail(name + ": " + page + " is not 8-bit unsigned");
  if (TIFFIsTiled(tif)) return fail(name + ": " + page + " is tiled; .fldark pages are stored in strips");
  if (TIFFScanlineSize64(tif) != static_cast<uint64_t>(w) * (bps / 8))
    return fail(name + ": " + page + " has an unexpected row size");
  cv::Mat m(h.height, h.width, isFloat ? CV_32FC1 : CV_8UC1);
  for (int y = 0; y < h.height; ++y) {
    if (TIFFReadScanline(tif, m.ptr(y), static_cast<uint32_t>(y), 0) < 0)
      return fail(tiffError(name, messages, page + " is truncated or corrupt at row " + std::to_string(y)));
  }
  return m;
}

}  // namespace

Status saveDark(const std::string& path, const MasterDark& dark, bool overwrite) {
  FLAME_TRY(dark.validate(path));
  std::error_code ec;
  if (!overwrite && std::filesystem::exists(path, ec))
    return fail(path + ": already exists (choose another name or allow overwriting)");
  std::string tmp = path + ".tmp";
  TiffMessages messages;
  auto options = makeOptions(messages);
  {
    TiffPtr tif(TIFFOpenExt(tmp.c_str(), "w", options.get()));
    if (!tif) return fail(tiffError(path, messages, "cannot create " + tmp));
    std::string description = dark.header.toJson().dump();
    const cv::Mat* pages[] = {&dark.level, &dark.noise, &dark.hotMask, &dark.bias};
    int count = dark.header.pageCount();
    for (int i = 0; i < count; ++i) {
      Status s = writePage(tif.get(), *pages[i], i, count, i == 0 ? &description : nullptr, path, messages);
      if (!s) {
        tif.reset();
        std::filesystem::remove(tmp, ec);
        return s;
      }
    }
  }
  if (!messages.first.empty()) {
    std::filesystem::remove(tmp, ec);
    return fail(tiffError(path, messages, "cannot write"));
  }
  if (Status s = capture::commitDurably(tmp, path); !s) {
    std::filesystem::remove(tmp, ec);
    return s;
  }
  return {};
}

Result<MasterDark> loadDark(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) return fail(path + ": is a folder, not a .fldark file");
  uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return fail(path + ": cannot read: " + ec.message());
  if (size > kMaxFileBytes) return fail(path + ": " + std::to_string(size) + " bytes is too large for a .fldark file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path + ": cannot open for reading");
  std::string bytes(size, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<uint64_t>(in.gcount()) != size) return fail(path + ": short read");
  return loadDarkBytes(bytes, path);
}

Result<MasterDark> loadDarkBytes(std::string_view bytes, const std::string& name) {
  if (bytes.empty()) return fail(name + ": empty file, not a .fldark calibration");
  if (bytes.size() < 8 || !(bytes.substr(0, 2) == "II" || bytes.substr(0, 2) == "MM"))
    return fail(name + ": not a TIFF file, so not a .fldark calibration");
  MemoryFile file{bytes, 0};
  TiffMessages messages;
  auto options = makeOptions(messages);
  TiffPtr tif(TIFFClientOpenExt(name.c_str(), "rm", &file, memRead, memWrite, memSeek, memClose, memSize, memMap,
                                memUnmap, options.get()));
  if (!tif) return fail(tiffError(name, messages, "cannot read the TIFF structure"));

  char* descriptionTag = nullptr;
  if (!TIFFGetField(tif.get(), TIFFTAG_IMAGEDESCRIPTION, &descriptionTag) || !descriptionTag)
    return fail(name + ": the first page has no ImageDescription, so no .fldark header");
  nlohmann::json j = nlohmann::json::parse(descriptionTag, nullptr, false);
  if (j.is_discarded()) return fail(name + ": the header in the first page's ImageDescription is not valid JSON");
  auto header = DarkHeader::fromJson(j, name);
  if (!header) return std::move(header).takeError();
  MasterDark dark;
  dark.header = *header;
  const DarkHeader& h = dark.header;
  if (static_cast<uint64_t>(h.width) * static_cast<uint64_t>(h.height) > kMaxPixels)
    return fail(name + ": " + std::to_string(h.width) + "x" + std::to_string(h.height) + " is larger than any supported sensor");

  const int pages = static_cast<int>(std::min<tdir_t>(TIFFNumberOfDirectories(tif.get()), 1000));
  if (pages < h.pageCount())
    return fail(name + ": has " + std::to_string(pages) + " pages but the header says NPAGES " +
                std::to_string(h.pageCount()) + " (truncated, or pages missing)");
  if (pages > h.pageCount())
    return fail(name + ": has " + std::to_string(pages) + " pages but the header says NPAGES " +
                std::to_string(h.pageCount()));

  cv::Mat* targets[] = {&dark.level, &dark.noise, &dark.hotMask, &dark.bias};
  for (int i = 0; i < pages; ++i) {
    if (!TIFFSetDirectory(tif.get(), static_cast<tdir_t>(i)))
      return fail(tiffError(name, messages, "cannot read page " + std::to_string(i)));
    auto m = readPage(tif.get(), i, i != 2, h, name, messages);
    if (!m) return std::move(m).takeError();
    *targets[i] = std::move(*m);
  }
  FLAME_TRY(dark.validate(name));
  return dark;
}

}  // namespace flame::calibration
