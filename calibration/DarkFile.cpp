// The .fldark file: libtiff in and out of memory, and the validation of every page against the header.
#include "calibration/DarkFile.h"

#include <tiffio.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "capture/FileIo.h"
#include "capture/OutputPolicy.h"
#include "capture/TiffFile.h"

namespace flame::calibration {

namespace {

constexpr const char* kPageNames[] = {"level", "noise", "hotmask", "bias"};
// Bytes a loader will look at: 4 float32 pages of 65535² would be 64 GiB; no camera we support
// comes near 256 MP, so anything larger is refused before libtiff allocates.
constexpr uint64_t kMaxPixels = uint64_t{256} << 20;
constexpr uint64_t kMaxFileBytes = uint64_t{6} << 30;

}  // namespace

Status saveDark(const std::string& path, const MasterDark& dark, bool overwrite) {
  FLAME_TRY(dark.validate(path));
  std::error_code ec;
  if (!overwrite && std::filesystem::exists(path, ec))
    return fail(path + ": already exists (choose another name or allow overwriting)");
  FLAME_TRY(capture::checkReplaceable(path, capture::OutputKind::Dark));  // replaces only a dark (a TIFF file)
  std::string tmp = path + ".tmp";
  {
    auto tif = capture::TiffFile::open(tmp, "w", path, kMaxPixels * 4);
    if (!tif) return std::move(tif).takeError();
    const std::string description = dark.header.toJson().dump();
    const cv::Mat* pages[] = {&dark.level, &dark.noise, &dark.hotMask, &dark.bias};
    const int count = dark.header.pageCount();
    Status s;
    for (int i = 0; i < count && s; ++i)
      s = tif->writePage(*pages[i], {true, kPageNames[i], i == 0 ? &description : nullptr, i, count});
    const Status closed = tif->close();  // before the file is committed or removed
    if (s) s = closed;
    if (!s) {
      std::filesystem::remove(tmp, ec);
      return s;
    }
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
  auto file = capture::TiffFile::openBytes(bytes, name, kMaxPixels * 4);
  if (!file) return std::move(file).takeError();
  TIFF* tif = static_cast<TIFF*>(file->handle());

  char* descriptionTag = nullptr;
  if (!TIFFGetField(tif, TIFFTAG_IMAGEDESCRIPTION, &descriptionTag) || !descriptionTag)
    return fail(name + ": the first page has no ImageDescription, so no .fldark header");
  nlohmann::json j = nlohmann::json::parse(descriptionTag, nullptr, false);
  if (j.is_discarded()) return fail(name + ": the header in the first page's ImageDescription is not valid JSON");
  auto header = DarkHeader::fromJson(j, name);
  if (!header) return std::move(header).takeError();
  MasterDark dark;
  dark.header = *header;
  const DarkHeader& h = dark.header;
  if (static_cast<uint64_t>(h.width) * static_cast<uint64_t>(h.height) > kMaxPixels)
    return fail(name + ": " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                " is larger than any supported sensor");

  const int pages = static_cast<int>(std::min<tdir_t>(TIFFNumberOfDirectories(tif), 1000));
  if (pages < h.pageCount())
    return fail(name + ": has " + std::to_string(pages) + " pages but the header says NPAGES " +
                std::to_string(h.pageCount()) + " (truncated, or pages missing)");
  if (pages > h.pageCount())
    return fail(name + ": has " + std::to_string(pages) + " pages but the header says NPAGES " +
                std::to_string(h.pageCount()));

  cv::Mat* targets[] = {&dark.level, &dark.noise, &dark.hotMask, &dark.bias};
  for (int i = 0; i < pages; ++i) {
    if (!TIFFSetDirectory(tif, static_cast<tdir_t>(i)))
      return fail(file->error("cannot read page " + std::to_string(i)));
    auto m = file->readPage(h.width, h.height, i != 2 ? CV_32FC1 : CV_8UC1,
                            "page " + std::to_string(i) + " (" + kPageNames[i] + ")", "the header says");
    if (!m) return std::move(m).takeError();
    *targets[i] = std::move(*m);
  }
  FLAME_TRY(dark.validate(name));
  return dark;
}

}  // namespace flame::calibration
