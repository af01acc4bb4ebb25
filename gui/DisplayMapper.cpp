// DisplayMapper: lookup-table mapping of 16-bit frames to RGB32 with percentile auto-stretch.
#include "gui/DisplayMapper.h"

#include <algorithm>
#include <cmath>

#include "core/synthesis/DisplayMapping.h"

namespace flame::gui {

DisplayFrame mapForDisplay(const capture::Frame& frame, const DisplayRange& range) {
  DisplayFrame out;
  const cv::Mat& img = frame.image;
  out.bitDepth = frame.info.bitDepth;
  out.frameId = frame.info.frameId;
  if (img.empty() || img.type() != CV_16UC1) return out;
  const int maxValue = frame.maxValue();
  const int levels = maxValue + 1;

  std::vector<uint64_t> counts;
  synthesis::addToHistogram(img, maxValue, counts);
  out.saturated = counts[static_cast<std::size_t>(maxValue)];
  out.histogram.assign(DisplayFrame::kHistogramBins, 0);
  for (int v = 0; v < levels; ++v)
    out.histogram[static_cast<std::size_t>(v) * DisplayFrame::kHistogramBins / static_cast<std::size_t>(levels)] +=
        static_cast<uint32_t>(counts[static_cast<std::size_t>(v)]);

  if (range.autoStretch) {
    // The same stretch as an export's --display auto (core/synthesis/DisplayMapping).
    const synthesis::StretchRange s = synthesis::stretchRange(counts);
    out.low = s.low;
    out.high = s.high;
  } else {
    out.low = std::clamp(range.low, 0, maxValue);
    out.high = std::clamp(range.high, 0, maxValue);
  }
  if (out.high <= out.low) out.high = std::min(maxValue, out.low + 1);
  if (out.high <= out.low) out.low = out.high - 1;

  std::vector<QRgb> lut(static_cast<std::size_t>(levels));
  const double scale = 255.0 / static_cast<double>(out.high - out.low);
  for (int v = 0; v < levels; ++v) {
    const int g = std::clamp(static_cast<int>(std::lround((v - out.low) * scale)), 0, 255);
    lut[static_cast<std::size_t>(v)] = qRgb(g, g, g);
  }
  if (range.markSaturated) lut[static_cast<std::size_t>(maxValue)] = qRgb(255, 0, 0);

  out.image = QImage(img.cols, img.rows, QImage::Format_RGB32);
  for (int y = 0; y < img.rows; ++y) {
    const uint16_t* src = img.ptr<uint16_t>(y);
    auto* dst = reinterpret_cast<QRgb*>(out.image.scanLine(y));
    for (int x = 0; x < img.cols; ++x) dst[x] = lut[std::min<int>(src[x], maxValue)];
  }
  return out;
}

QImage floatToImage(const cv::Mat& map, double low, double high, bool diverging) {
  if (map.empty()) return {};
  cv::Mat f;
  map.convertTo(f, CV_32F);
  if (low == high) {
    double mn = 0, mx = 0;
    cv::minMaxLoc(f, &mn, &mx);
    if (diverging) {
      const double m = std::max(std::abs(mn), std::abs(mx));
      low = -m;
      high = m;
    } else {
      low = mn;
      high = mx;
    }
  }
  if (high <= low) high = low + 1.0;
  QImage out(f.cols, f.rows, QImage::Format_RGB32);
  for (int y = 0; y < f.rows; ++y) {
    const float* src = f.ptr<float>(y);
    auto* dst = reinterpret_cast<QRgb*>(out.scanLine(y));
    for (int x = 0; x < f.cols; ++x) {
      const double t = std::clamp((src[x] - low) / (high - low), 0.0, 1.0);
      if (diverging) {
        const double s = 2.0 * t - 1.0;  // −1 … 1
        const int a = static_cast<int>(std::lround(255.0 * (1.0 - std::abs(s))));
        dst[x] = s < 0 ? qRgb(a, a, 255) : qRgb(255, a, a);
      } else {
        const int g = static_cast<int>(std::lround(255.0 * t));
        dst[x] = qRgb(g, g, g);
      }
    }
  }
  return out;
}

}  // namespace flame::gui
