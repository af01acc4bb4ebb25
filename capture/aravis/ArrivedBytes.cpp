// ArrivedBytes: the pre-fill pattern, the search for bytes that never arrived, and their mapping to rows.
#include "capture/aravis/ArrivedBytes.h"

#include <algorithm>
#include <cstring>

namespace flame::capture {

const std::vector<uint8_t>& ArrivedBytes::pattern(std::size_t size) {
  if (pattern_.size() != size) {
    pattern_.resize(size);
    uint64_t x = 0x9E3779B97F4A7C15ull;  // xorshift64*: cheap, and no real image looks like it
    for (std::size_t i = 0; i < size; ++i) {
      x ^= x >> 12;
      x ^= x << 25;
      x ^= x >> 27;
      pattern_[i] = static_cast<uint8_t>((x * 0x2545F4914F6CDD1Dull) >> 56);
    }
  }
  return pattern_;
}

std::vector<std::pair<std::size_t, std::size_t>> ArrivedBytes::missing(const uint8_t* data, std::size_t size) {
  const std::vector<uint8_t>& p = pattern(size);
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  if (data == nullptr) {
    if (size > 0) runs.emplace_back(0, size);
    return runs;
  }
  const std::size_t blocks = size / kBlock;
  std::size_t b = 0;
  while (b < blocks) {
    if (std::memcmp(data + b * kBlock, p.data() + b * kBlock, kBlock) != 0) {
      ++b;
      continue;
    }
    std::size_t first = b;
    while (b < blocks && std::memcmp(data + b * kBlock, p.data() + b * kBlock, kBlock) == 0) ++b;
    std::size_t begin = first * kBlock, end = b * kBlock;
    // Widen into the partial blocks on either side (and the tail past the last whole block).
    while (begin > 0 && data[begin - 1] == p[begin - 1]) --begin;
    while (end < size && data[end] == p[end]) ++end;
    if (!runs.empty() && begin <= runs.back().second)
      runs.back().second = std::max(runs.back().second, end);
    else
      runs.emplace_back(begin, end);
    b = std::max(b, (end + kBlock - 1) / kBlock);
  }
  // A tail shorter than a block that never arrived (the last packet of a frame).
  const std::size_t tail = blocks * kBlock;
  if (tail < size && (runs.empty() || runs.back().second < size)) {
    std::size_t begin = size;
    while (begin > tail && data[begin - 1] == p[begin - 1]) --begin;
    if (begin < size && size - begin == size - tail) runs.emplace_back(begin, size);
  }
  return runs;
}

uint32_t ArrivedBytes::applyMissing(const std::vector<std::pair<std::size_t, std::size_t>>& ranges,
                                    const PixelFormat& format, cv::Mat& image, FrameInfo& info) {
  info.missingLines = 0;
  info.missingRows = MissingRows{};
  if (ranges.empty() || image.empty() || !image.isContinuous()) return 0;
  const std::size_t width = static_cast<std::size_t>(image.cols);
  const std::size_t pixels = width * static_cast<std::size_t>(image.rows);
  std::size_t bits = 16;
  switch (format.packing) {
    case PixelPacking::Byte:
      bits = 8;
      break;
    case PixelPacking::Mono12Packed:
    case PixelPacking::Mono12p:
    case PixelPacking::Mipi12:
      bits = 12;
      break;
    case PixelPacking::Mipi10:
      bits = 10;
      break;
    case PixelPacking::Word16:
      bits = 16;
      break;
  }
  auto* px = image.ptr<uint16_t>(0);
  int lastRow = -1;
  for (const auto& [begin, end] : ranges) {
    // Every pixel with at least one bit in [begin, end).
    std::size_t p0 = begin * 8 / bits;
    std::size_t p1 = std::min(pixels, (end * 8 + bits - 1) / bits);
    if (p0 >= p1) continue;
    std::fill(px + p0, px + p1, uint16_t{0});
    for (std::size_t y = p0 / width; y <= (p1 - 1) / width; ++y) {
      if (static_cast<int>(y) <= lastRow) continue;
      info.missingRows.add(static_cast<int>(y));
      ++info.missingLines;
      lastRow = static_cast<int>(y);
    }
  }
  return info.missingLines;
}

}  // namespace flame::capture
