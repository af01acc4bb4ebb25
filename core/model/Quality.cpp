// Quality: PSNR (flame region, whole frame) and normalised cross-correlation of reconstructions.
#include "core/model/Quality.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace flame::model {

namespace {
double psnr(double sse, double count, double peak) {
  if (count <= 0) return kPsnrCap;
  const double mse = sse / count;
  if (mse <= 0) return kPsnrCap;
  return std::min(kPsnrCap, 10.0 * std::log10(peak * peak / mse));
}
}  // namespace

FrameQuality measureQuality(const cv::Mat& original, const cv::Mat& reconstruction, int bitDepth,
                            double regionFraction) {
  cv::Mat a, b;
  original.convertTo(a, CV_32F);
  reconstruction.convertTo(b, CV_32F);
  double minA = 0, maxA = 0;
  cv::minMaxLoc(a, &minA, &maxA);
  const float thr = static_cast<float>(regionFraction * std::max(maxA, 0.0));
  const double peak = std::ldexp(1.0, bitDepth) - 1.0;
  double sseAll = 0, sseFlame = 0, nFlame = 0;
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int y = 0; y < a.rows; ++y) {
    const float* pa = a.ptr<float>(y);
    const float* pb = b.ptr<float>(y);
    for (int x = 0; x < a.cols; ++x) {
      const double va = pa[x], vb = pb[x], d = va - vb;
      sseAll += d * d;
      if (pa[x] >= thr || pb[x] >= thr) {
        sseFlame += d * d;
        nFlame += 1;
      }
      sa += va;
      sb += vb;
      saa += va * va;
      sbb += vb * vb;
      sab += va * vb;
    }
  }
  const double n = static_cast<double>(a.total());
  FrameQuality q;
  q.psnrFrame = psnr(sseAll, n, peak);
  q.psnrFlame = psnr(sseFlame, nFlame, peak);
  const double cov = sab - sa * sb / n, va = saa - sa * sa / n, vb = sbb - sb * sb / n;
  q.ncc = (va > 0 && vb > 0) ? cov / std::sqrt(va * vb) : (va == vb ? 1.0 : 0.0);
  q.flameFraction = nFlame / n;
  return q;
}

void QualitySummary::add(const FrameQuality& q, std::size_t index) {
  if (frames == 0) {
    worst = q;
    worstFlameFrame = index;
  } else {
    if (q.psnrFlame < worst.psnrFlame) worstFlameFrame = index;
    worst.psnrFlame = std::min(worst.psnrFlame, q.psnrFlame);
    worst.psnrFrame = std::min(worst.psnrFrame, q.psnrFrame);
    worst.ncc = std::min(worst.ncc, q.ncc);
    worst.flameFraction = std::min(worst.flameFraction, q.flameFraction);
  }
  ++frames;
  mean.psnrFlame += q.psnrFlame;
  mean.psnrFrame += q.psnrFrame;
  mean.ncc += q.ncc;
  mean.flameFraction += q.flameFraction;
}

void QualitySummary::finish() {
  if (frames == 0) return;
  const double n = static_cast<double>(frames);
  mean.psnrFlame /= n;
  mean.psnrFrame /= n;
  mean.ncc /= n;
  mean.flameFraction /= n;
}

nlohmann::json QualitySummary::toJson() const {
  auto one = [](const FrameQuality& q) {
    return nlohmann::json{{"psnr_flame_db", q.psnrFlame},
                          {"psnr_frame_db", q.psnrFrame},
                          {"ncc", q.ncc},
                          {"flame_fraction", q.flameFraction}};
  };
  return {{"frames", frames}, {"mean", one(mean)}, {"worst", one(worst)}, {"worst_flame_frame", worstFlameFrame}};
}

std::string QualitySummary::table() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%-22s %10s %10s\n"
                "%-22s %10.2f %10.2f\n"
                "%-22s %10.2f %10.2f\n"
                "%-22s %10.4f %10.4f\n"
                "frames: %zu, worst flame-region frame: %zu\n",
                "", "mean", "worst", "PSNR flame region (dB)", mean.psnrFlame, worst.psnrFlame, "PSNR whole frame (dB)",
                mean.psnrFrame, worst.psnrFrame, "NCC", mean.ncc, worst.ncc, frames, worstFlameFrame);
  return buf;
}

}  // namespace flame::model
