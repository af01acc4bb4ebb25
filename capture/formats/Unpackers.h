// Unpackers: the per-layout kernels that turn raw camera bytes into 16-bit pixel values.
#pragma once

#include <cstddef>
#include <cstdint>

namespace flame::capture::unpack {

// Each kernel unpacks `count` pixels from `src` into `dst`; `src` must hold
// PixelFormat::packedBytes(count) bytes (see PixelFormat.h). Layouts: docs/pixel-formats.md.
void bytes8(const uint8_t* src, uint16_t* dst, std::size_t count);
void words10(const uint8_t* src, uint16_t* dst, std::size_t count);  ///< LE word, low 10 bits kept
void words12(const uint8_t* src, uint16_t* dst, std::size_t count);  ///< LE word, low 12 bits kept
void words16(const uint8_t* src, uint16_t* dst, std::size_t count);  ///< LE word
void mono12Packed(const uint8_t* src, uint16_t* dst, std::size_t count);
void mono12p(const uint8_t* src, uint16_t* dst, std::size_t count);
void mipi10(const uint8_t* src, uint16_t* dst, std::size_t count);
void mipi12(const uint8_t* src, uint16_t* dst, std::size_t count);

// One pixel pair at a time, straight from the layout tables: the reference the fast kernels are
// checked against (tests, bench/unpack_bench.cpp).
void mono12PackedReference(const uint8_t* src, uint16_t* dst, std::size_t count);
void mono12pReference(const uint8_t* src, uint16_t* dst, std::size_t count);
void mipi12Reference(const uint8_t* src, uint16_t* dst, std::size_t count);

}  // namespace flame::capture::unpack
