// LibcameraFormats: name-based mapping of libcamera formats onto the unpacker table, and gain in dB.
#include "capture/libcamera/LibcameraFormats.h"

#include <cmath>

namespace flame::capture {

namespace {

bool startsWith(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

// Splits "SRGGB12_CSI2P" into ("SRGGB", 12, "_CSI2P"); false when the name has no depth digits.
bool split(std::string_view name, std::string_view& stem, int& depth, std::string_view& suffix) {
  std::size_t i = 0;
  while (i < name.size() && !(name[i] >= '0' && name[i] <= '9')) ++i;
  std::size_t j = i;
  while (j < name.size() && name[j] >= '0' && name[j] <= '9') ++j;
  if (i == j || j - i > 2) return false;
  stem = name.substr(0, i);
  depth = std::stoi(std::string(name.substr(i, j - i)));
  suffix = name.substr(j);
  return true;
}

}  // namespace

bool isBayerFormat(std::string_view name) {
  for (std::string_view p : {"SRGGB", "SGRBG", "SGBRG", "SBGGR"})
    if (startsWith(name, p)) return true;
  return false;
}

const PixelFormat* libcameraLayout(std::string_view name) {
  std::string_view stem, suffix;
  int depth = 0;
  if (!split(name, stem, depth, suffix)) return nullptr;
  if (stem != "R" && !(stem.size() == 5 && isBayerFormat(stem))) return nullptr;
  if (suffix.empty()) {
    switch (depth) {
      case 8:
        return findPixelFormat("GREY");
      case 10:
        return findPixelFormat("Y10");
      case 12:
        return findPixelFormat("Y12");
      case 16:
        return findPixelFormat("Y16");
      default:
        return nullptr;
    }
  }
  if (suffix == "_CSI2P") {
    if (depth == 10) return findPixelFormat("Y10P");
    if (depth == 12) return findPixelFormat("Y12P");
  }
  return nullptr;
}

std::string preferredLibcameraFormat(const std::vector<std::string>& offered) {
  auto score = [](const std::string& name) {
    const PixelFormat* f = libcameraLayout(name);
    if (!f) return -1;
    const int depthRank = f->bitDepth == 12 ? 4 : f->bitDepth == 16 ? 3 : f->bitDepth == 10 ? 2 : 1;
    const bool packed = f->packing == PixelPacking::Mipi10 || f->packing == PixelPacking::Mipi12;
    return depthRank * 4 + (isBayerFormat(name) ? 0 : 2) + (packed ? 0 : 1);
  };
  std::string best;
  int bestScore = -1;
  for (const std::string& name : offered) {
    const int s = score(name);
    if (s > bestScore) {
      best = name;
      bestScore = s;
    }
  }
  return best;
}

double linearGainToDb(double linear) { return linear > 0.0 ? 20.0 * std::log10(linear) : 0.0; }
double dbToLinearGain(double db) { return std::pow(10.0, db / 20.0); }

}  // namespace flame::capture
