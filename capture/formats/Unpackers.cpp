// Unpackers: scalar kernels written so that the compiler keeps them in registers (8-byte loads for the 12-bit layouts).
#include "capture/formats/Unpackers.h"

#include <bit>
#include <cstring>

namespace flame::capture::unpack {

namespace {

inline uint64_t load64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, sizeof v);
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap64(v);
  return v;
}

inline uint16_t word(const uint8_t* p) { return static_cast<uint16_t>(p[0] | p[1] << 8); }

template <uint16_t Mask>
void words(const uint8_t* src, uint16_t* dst, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) dst[i] = static_cast<uint16_t>(word(src + 2 * i) & Mask);
}

// The 12-bit kernels take 4 pixels (6 bytes) per step from one 8-byte load, as long as 8 bytes
// remain; the last few pixels go through the reference code so that no byte past the end is read.
template <typename Four, typename Reference>
void packed12(const uint8_t* src, uint16_t* dst, std::size_t count, Four four, Reference reference) {
  const std::size_t bytes = (count * 3 + 1) / 2;
  std::size_t p = 0;
  std::size_t b = 0;
  for (; p + 4 <= count && b + 8 <= bytes; p += 4, b += 6) four(load64(src + b), dst + p);
  reference(src + b, dst + p, count - p);
}

}  // namespace

void bytes8(const uint8_t* src, uint16_t* dst, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) dst[i] = src[i];
}

void words10(const uint8_t* src, uint16_t* dst, std::size_t count) { words<0x03FF>(src, dst, count); }
void words12(const uint8_t* src, uint16_t* dst, std::size_t count) { words<0x0FFF>(src, dst, count); }

void words16(const uint8_t* src, uint16_t* dst, std::size_t count) {
  if constexpr (std::endian::native == std::endian::little)
    std::memcpy(dst, src, count * 2);
  else
    words<0xFFFF>(src, dst, count);
}

// GigE Vision Mono12Packed: B0 = P0[11:4], B1 = P1[3:0]<<4 | P0[3:0], B2 = P1[11:4].
void mono12PackedReference(const uint8_t* src, uint16_t* dst, std::size_t count) {
  for (std::size_t p = 0; p < count; p += 2, src += 3) {
    dst[p] = static_cast<uint16_t>(src[0] << 4 | (src[1] & 0x0F));
    if (p + 1 < count) dst[p + 1] = static_cast<uint16_t>(src[2] << 4 | src[1] >> 4);
  }
}

// PFNC Mono12p: a little-endian bit stream, P0 in bits 0-11, P1 in bits 12-23.
void mono12pReference(const uint8_t* src, uint16_t* dst, std::size_t count) {
  for (std::size_t p = 0; p < count; p += 2, src += 3) {
    dst[p] = static_cast<uint16_t>(src[0] | (src[1] & 0x0F) << 8);
    if (p + 1 < count) dst[p + 1] = static_cast<uint16_t>(src[1] >> 4 | src[2] << 4);
  }
}

// MIPI RAW12: B0 = P0[11:4], B1 = P1[11:4], B2 = P1[3:0]<<4 | P0[3:0].
void mipi12Reference(const uint8_t* src, uint16_t* dst, std::size_t count) {
  for (std::size_t p = 0; p < count; p += 2, src += 3) {
    dst[p] = static_cast<uint16_t>(src[0] << 4 | (src[2] & 0x0F));
    if (p + 1 < count) dst[p + 1] = static_cast<uint16_t>(src[1] << 4 | src[2] >> 4);
  }
}

void mono12Packed(const uint8_t* src, uint16_t* dst, std::size_t count) {
  packed12(
      src, dst, count,
      [](uint64_t v, uint16_t* d) {
        // In the LE word the second pixel of each pair is already contiguous (bits 12-23).
        d[0] = static_cast<uint16_t>((v << 4 & 0xFF0) | (v >> 8 & 0x0F));
        d[1] = static_cast<uint16_t>(v >> 12 & 0xFFF);
        d[2] = static_cast<uint16_t>((v >> 20 & 0xFF0) | (v >> 32 & 0x0F));
        d[3] = static_cast<uint16_t>(v >> 36 & 0xFFF);
      },
      mono12PackedReference);
}

void mono12p(const uint8_t* src, uint16_t* dst, std::size_t count) {
  packed12(
      src, dst, count,
      [](uint64_t v, uint16_t* d) {
        d[0] = static_cast<uint16_t>(v & 0xFFF);
        d[1] = static_cast<uint16_t>(v >> 12 & 0xFFF);
        d[2] = static_cast<uint16_t>(v >> 24 & 0xFFF);
        d[3] = static_cast<uint16_t>(v >> 36 & 0xFFF);
      },
      mono12pReference);
}

void mipi12(const uint8_t* src, uint16_t* dst, std::size_t count) {
  // RAW12 pads to whole pairs, so the byte count of a pair-rounded run decides the tail.
  const std::size_t pairs = (count + 1) / 2;
  const std::size_t bytes = pairs * 3;
  std::size_t p = 0;
  std::size_t b = 0;
  for (; p + 4 <= count && b + 8 <= bytes; p += 4, b += 6) {
    const uint64_t v = load64(src + b);
    dst[p] = static_cast<uint16_t>((v << 4 & 0xFF0) | (v >> 16 & 0x0F));
    dst[p + 1] = static_cast<uint16_t>((v >> 4 & 0xFF0) | (v >> 20 & 0x0F));
    dst[p + 2] = static_cast<uint16_t>((v >> 20 & 0xFF0) | (v >> 40 & 0x0F));
    dst[p + 3] = static_cast<uint16_t>((v >> 28 & 0xFF0) | (v >> 44 & 0x0F));
  }
  mipi12Reference(src + b, dst + p, count - p);
}

// MIPI RAW10: B0-B3 = P0-P3[9:2], B4 = P3[1:0]<<6 | P2[1:0]<<4 | P1[1:0]<<2 | P0[1:0].
void mipi10(const uint8_t* src, uint16_t* dst, std::size_t count) {
  for (std::size_t p = 0; p < count; p += 4, src += 5) {
    const uint8_t low = src[4];
    for (std::size_t k = 0; k < 4 && p + k < count; ++k)
      dst[p + k] = static_cast<uint16_t>(src[k] << 2 | (low >> (2 * k) & 0x03));
  }
}

}  // namespace flame::capture::unpack
