// MasterDark consistency checks and the summary figures.
#include "calibration/MasterDark.h"

#include <cmath>

#include "calibration/RobustStats.h"

namespace flame::calibration {

namespace {

std::string sizeText(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

Status checkFloatMap(const cv::Mat& m, const char* what, const DarkHeader& h, double lo, double hi,
                     const std::string& name) {
  if (m.empty()) return fail(name + ": the " + what + " map is missing");
  if (m.type() != CV_32FC1) return fail(name + ": the " + what + " map is not 32-bit float");
  if (m.cols != h.width || m.rows != h.height)
    return fail(name + ": the " + what + " map is " + sizeText(m) + " but the header says " + std::to_string(h.width) +
                "x" + std::to_string(h.height));
  for (int y = 0; y < m.rows; ++y) {
    const float* row = m.ptr<float>(y);
    for (int x = 0; x < m.cols; ++x) {
      float v = row[x];
      if (!std::isfinite(v) || v < lo || v > hi)
        return fail(name + ": the " + what + " map holds " + std::to_string(v) + " at (" + std::to_string(x) + "," +
                    std::to_string(y) + "), outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "] DN");
    }
  }
  return {};
}

}  // namespace

Status MasterDark::validate(const std::string& name) const {
  const DarkHeader& h = header;
  double full = h.fullScale();
  FLAME_TRY(checkFloatMap(level, "level", h, 0.0, full, name));
  FLAME_TRY(checkFloatMap(noise, "noise", h, 0.0, full, name));
  if (h.hasBias)
    FLAME_TRY(checkFloatMap(bias, "bias", h, 0.0, full, name));
  else if (!bias.empty())
    return fail(name + ": a bias map is present but the header says NPAGES 3");
  if (hotMask.empty()) return fail(name + ": the hot-pixel mask is missing");
  if (hotMask.type() != CV_8UC1) return fail(name + ": the hot-pixel mask is not 8-bit");
  if (hotMask.cols != h.width || hotMask.rows != h.height)
    return fail(name + ": the hot-pixel mask is " + sizeText(hotMask) + " but the header says " +
                std::to_string(h.width) + "x" + std::to_string(h.height));
  int64_t hot = 0;
  for (int y = 0; y < hotMask.rows; ++y) {
    const uint8_t* row = hotMask.ptr<uint8_t>(y);
    for (int x = 0; x < hotMask.cols; ++x) {
      if (row[x] == kHotPixel)
        ++hot;
      else if (row[x] != 0)
        return fail(name + ": the hot-pixel mask holds " + std::to_string(row[x]) + " at (" + std::to_string(x) + "," +
                    std::to_string(y) + "); only 0 and 255 are allowed");
    }
  }
  if (hot != h.hotPixelCount)
    return fail(name + ": the hot-pixel mask marks " + std::to_string(hot) + " pixels but NHOTPIX says " +
                std::to_string(h.hotPixelCount));
  return {};
}

DarkSummary summarize(const MasterDark& dark) {
  DarkSummary s;
  RobustSpread level = robustSpread(dark.level, dark.hotMask);
  s.level = level.median;
  s.levelSpread = level.sigma;
  s.noise = robustSpread(dark.noise, dark.hotMask).median;
  s.hotPixels = dark.header.hotPixelCount;
  s.hotFraction = dark.level.total() ? static_cast<double>(s.hotPixels) / static_cast<double>(dark.level.total()) : 0.0;
  if (dark.header.hasBias && !dark.bias.empty()) {
    s.hasBias = true;
    s.biasLevel = robustSpread(dark.bias, dark.hotMask).median;
    cv::Mat current = dark.level - dark.bias;
    s.darkCurrent = robustSpread(current, dark.hotMask).median;
    double dt = (dark.header.exposureUs - dark.header.biasExposureUs) * 1e-6;
    s.darkCurrentPerS = dt > 0.0 ? s.darkCurrent / dt : 0.0;
  }
  return s;
}

}  // namespace flame::calibration
