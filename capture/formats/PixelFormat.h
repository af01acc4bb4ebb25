// PixelFormat: the table of raw camera pixel layouts (GenICam PFNC, V4L2) and their unpackers into 16-bit frames.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include <opencv2/core.hpp>

#include "capture/Result.h"

namespace flame::capture {

/// GenICam PFNC codes (Pixel Format Naming Convention 2.x, table of "Mono" formats). Mono12p is
/// defined here because Aravis 0.8.26 has no ARV_PIXEL_FORMAT_MONO_12_P.
namespace pfnc {
inline constexpr uint32_t Mono8 = 0x01080001;
inline constexpr uint32_t Mono10 = 0x01100003;
inline constexpr uint32_t Mono12 = 0x01100005;
inline constexpr uint32_t Mono12Packed = 0x010C0006;  ///< GigE Vision 1.x legacy layout
inline constexpr uint32_t Mono16 = 0x01100007;
inline constexpr uint32_t Mono12p = 0x010C0047;
}  // namespace pfnc

/// V4L2 fourcc codes, spelled out so that this header needs no kernel header. Y12P is missing from
/// Debian 12's linux/videodev2.h; the value is the kernel's v4l2_fourcc('Y', '1', '2', 'P').
namespace fourcc {
constexpr uint32_t make(char a, char b, char c, char d) {
  return static_cast<uint32_t>(static_cast<uint8_t>(a)) | static_cast<uint32_t>(static_cast<uint8_t>(b)) << 8 |
         static_cast<uint32_t>(static_cast<uint8_t>(c)) << 16 | static_cast<uint32_t>(static_cast<uint8_t>(d)) << 24;
}
inline constexpr uint32_t GREY = make('G', 'R', 'E', 'Y');
inline constexpr uint32_t Y10 = make('Y', '1', '0', ' ');
inline constexpr uint32_t Y12 = make('Y', '1', '2', ' ');
inline constexpr uint32_t Y16 = make('Y', '1', '6', ' ');
inline constexpr uint32_t Y10P = make('Y', '1', '0', 'P');
inline constexpr uint32_t Y12P = make('Y', '1', '2', 'P');
}  // namespace fourcc

/// "Y12P" from a fourcc code (non-printable bytes shown as '?'); for messages.
std::string fourccToString(uint32_t code);

/// How the pixels of one row (or of the whole image, for `Bitstream`) are laid out in bytes.
enum class PixelPacking : uint8_t {
  Byte,          ///< one byte per pixel
  Word16,        ///< one little-endian 16-bit word per pixel, value in the low bitDepth bits
  Mono12Packed,  ///< GigE Vision: 2 pixels in 3 bytes, high bits first, low nibbles share the middle byte
  Mono12p,       ///< PFNC: 12-bit values packed LSB first into a continuous bit stream
  Mipi10,        ///< MIPI CSI-2 RAW10: 4 pixels in 5 bytes, the 5th holding the 2 low bits of each
  Mipi12,        ///< MIPI CSI-2 RAW12: 2 pixels in 3 bytes, the 3rd holding the 4 low bits of each
};

/// Unpacks `count` pixels from `src` into `dst`. `src` holds at least packedBytes(count) bytes.
using UnpackFn = void (*)(const uint8_t* src, uint16_t* dst, std::size_t count);

/// One entry of the table. Codes are 0 where the format has none in that naming scheme.
struct PixelFormat {
  std::string_view name;  ///< as in docs/pixel-formats.md and SourceInfo::pixelFormat
  uint32_t pfnc = 0;
  uint32_t fourcc = 0;
  int bitDepth = 0;  ///< significant bits of each unpacked value
  PixelPacking packing = PixelPacking::Byte;
  UnpackFn unpack = nullptr;

  /// Bytes holding `pixels` consecutive pixels starting on a byte (group) boundary.
  std::size_t packedBytes(std::size_t pixels) const;
  /// Pixels that can be fully unpacked from `bytes` bytes starting on a group boundary.
  std::size_t pixelsIn(std::size_t bytes) const;
  /// The shortest row: packedBytes(width). V4L2's bytesperline is this or more.
  std::size_t minRowBytes(int width) const { return packedBytes(static_cast<std::size_t>(width)); }
  /// Bytes of a whole w×h image with no padding. GenICam packed formats run on across rows
  /// (PFNC: no padding between lines), so for them this is packedBytes(w·h); the others pad each
  /// row to its own group boundary.
  std::size_t frameBytes(int width, int height) const;
  /// True when rows are a continuous bit stream (PFNC/GigE packed) rather than byte-aligned rows.
  bool continuousRows() const { return packing == PixelPacking::Mono12p || packing == PixelPacking::Mono12Packed; }
};

/// Every format, in the order of docs/pixel-formats.md.
std::span<const PixelFormat> pixelFormats();
/// Look-ups; nullptr when the table has no such format. Names compare case-sensitively ("Mono12p").
const PixelFormat* findPixelFormat(std::string_view name);
const PixelFormat* findPixelFormatByPfnc(uint32_t code);
const PixelFormat* findPixelFormatByFourcc(uint32_t code);

/// What unpackFrame managed to do.
struct UnpackResult {
  int rows = 0;           ///< rows unpacked from the buffer; the rest were zeroed
  bool complete = false;  ///< every row was present
};

/// Unpacks one raw image into `out` (made CV_16UC1 height×width if it is not already). `stride` is
/// the distance between row starts in bytes (V4L2 bytesperline); 0 means "no padding" as defined by
/// frameBytes(). A buffer too short for the image fills the rows it holds, zeroes the rest and
/// reports complete = false; nothing past data + size is read. Errors (bad geometry, a stride
/// shorter than a row) name the format.
Result<UnpackResult> unpackFrame(const PixelFormat& format, const uint8_t* data, std::size_t size, int width,
                                 int height, std::size_t stride, cv::Mat& out);

}  // namespace flame::capture
