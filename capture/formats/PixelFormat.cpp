// PixelFormat: the format table, its look-ups, and unpackFrame's stride and short-buffer handling.
#include "capture/formats/PixelFormat.h"

#include <algorithm>
#include <array>
#include <string>

#include "capture/Limits.h"
#include "capture/formats/Unpackers.h"

namespace flame::capture {

namespace {

using P = PixelPacking;

constexpr std::array<PixelFormat, 12> kFormats = {{
    {"Mono8", pfnc::Mono8, 0, 8, P::Byte, unpack::bytes8},
    {"Mono10", pfnc::Mono10, 0, 10, P::Word16, unpack::words10},
    {"Mono12", pfnc::Mono12, 0, 12, P::Word16, unpack::words12},
    {"Mono12Packed", pfnc::Mono12Packed, 0, 12, P::Mono12Packed, unpack::mono12Packed},
    {"Mono12p", pfnc::Mono12p, 0, 12, P::Mono12p, unpack::mono12p},
    {"Mono16", pfnc::Mono16, 0, 16, P::Word16, unpack::words16},
    {"GREY", 0, fourcc::GREY, 8, P::Byte, unpack::bytes8},
    {"Y10", 0, fourcc::Y10, 10, P::Word16, unpack::words10},
    {"Y12", 0, fourcc::Y12, 12, P::Word16, unpack::words12},
    {"Y16", 0, fourcc::Y16, 16, P::Word16, unpack::words16},
    {"Y10P", 0, fourcc::Y10P, 10, P::Mipi10, unpack::mipi10},
    {"Y12P", 0, fourcc::Y12P, 12, P::Mipi12, unpack::mipi12},
}};

std::string describe(const PixelFormat& f, int width, int height) {
  return "pixel format " + std::string(f.name) + " " + std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

std::string fourccToString(uint32_t code) {
  std::string s(4, '?');
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>(code >> (8 * i) & 0xFF);
    if (c >= 0x20 && c < 0x7F) s[static_cast<std::size_t>(i)] = c;
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::size_t PixelFormat::packedBytes(std::size_t pixels) const {
  switch (packing) {
    case P::Byte:
      return pixels;
    case P::Word16:
      return pixels * 2;
    case P::Mono12Packed:
    case P::Mono12p:
      return (pixels * 3 + 1) / 2;
    case P::Mipi10:
      return (pixels + 3) / 4 * 5;
    case P::Mipi12:
      return (pixels + 1) / 2 * 3;
  }
  return 0;
}

std::size_t PixelFormat::pixelsIn(std::size_t bytes) const {
  switch (packing) {
    case P::Byte:
      return bytes;
    case P::Word16:
      return bytes / 2;
    case P::Mono12Packed:
    case P::Mono12p:
      return bytes * 2 / 3;
    case P::Mipi10:
      return bytes / 5 * 4;
    case P::Mipi12:
      return bytes / 3 * 2;
  }
  return 0;
}

std::size_t PixelFormat::frameBytes(int width, int height) const {
  if (width <= 0 || height <= 0) return 0;
  if (continuousRows()) return packedBytes(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  return minRowBytes(width) * static_cast<std::size_t>(height);
}

std::span<const PixelFormat> pixelFormats() { return kFormats; }

const PixelFormat* findPixelFormat(std::string_view name) {
  for (const PixelFormat& f : kFormats)
    if (f.name == name) return &f;
  return nullptr;
}

const PixelFormat* findPixelFormatByPfnc(uint32_t code) {
  if (code == 0) return nullptr;
  for (const PixelFormat& f : kFormats)
    if (f.pfnc == code) return &f;
  return nullptr;
}

const PixelFormat* findPixelFormatByFourcc(uint32_t code) {
  if (code == 0) return nullptr;
  for (const PixelFormat& f : kFormats)
    if (f.fourcc == code) return &f;
  return nullptr;
}

Result<UnpackResult> unpackFrame(const PixelFormat& format, const uint8_t* data, std::size_t size, int width,
                                 int height, std::size_t stride, cv::Mat& out) {
  if (width <= 0 || height <= 0 || width > 65535 || height > 65535)
    return fail(describe(format, width, height) + ": the image size must be between 1 and 65535");
  if (!framePixelsOk(width, height))
    return fail(describe(format, width, height) + ": the image size " + framePixelsError(width, height));
  const std::size_t w = static_cast<std::size_t>(width);
  const std::size_t h = static_cast<std::size_t>(height);
  const std::size_t rowBytes = format.minRowBytes(width);
  if (stride != 0 && stride < rowBytes)
    return fail(describe(format, width, height) + ": row stride " + std::to_string(stride) +
                " is shorter than a row (" + std::to_string(rowBytes) + " bytes)");
  if (data == nullptr) size = 0;
  if (out.rows != height || out.cols != width || out.type() != CV_16UC1) out.create(height, width, CV_16UC1);

  UnpackResult result;
  // A GenICam packed image with no stride is one bit stream across rows: unpack it in one run
  // when the rows are adjacent in memory, which also keeps odd widths right.
  if (stride == 0 && format.continuousRows() && out.isContinuous()) {
    const std::size_t rows = std::min(h, format.pixelsIn(size) / w);
    format.unpack(data, out.ptr<uint16_t>(0), rows * w);
    result.rows = static_cast<int>(rows);
  } else if (stride == 0 && format.continuousRows()) {
    cv::Mat dense(height, width, CV_16UC1);
    auto r = unpackFrame(format, data, size, width, height, 0, dense);
    if (!r) return r;
    dense.copyTo(out);
    return r;
  } else {
    const std::size_t step = stride == 0 ? rowBytes : stride;
    std::size_t rows = 0;
    if (size >= rowBytes) rows = std::min(h, (size - rowBytes) / step + 1);
    for (std::size_t y = 0; y < rows; ++y) format.unpack(data + y * step, out.ptr<uint16_t>(static_cast<int>(y)), w);
    result.rows = static_cast<int>(rows);
  }
  if (result.rows < height) out.rowRange(result.rows, height).setTo(0);
  result.complete = result.rows == height;
  return result;
}

}  // namespace flame::capture
