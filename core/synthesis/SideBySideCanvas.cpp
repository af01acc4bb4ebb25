// SideBySideCanvas: the title strip's layout (font scale fitted to the panel) and the drawing of one frame.
#include "core/synthesis/SideBySideCanvas.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace flame::synthesis {

SideBySideCanvas::SideBySideCanvas(int panelWidth, int panelHeight) : w_(panelWidth), h_(panelHeight) {
  int baseline = 0;
  const cv::Size unit = cv::getTextSize(kTitles[1], cv::FONT_HERSHEY_SIMPLEX, 1.0, 1, &baseline);
  scale_ = std::clamp(static_cast<double>(w_ - 8) / unit.width, 0.25, 0.6);
  const cv::Size sz = cv::getTextSize("Ag", cv::FONT_HERSHEY_SIMPLEX, scale_, 1, &baseline);
  ascent_ = sz.height;
  line_ = sz.height + baseline + 4;
  strip_ = 2 * line_ + 4;
  const int W = 3 * w_, H = strip_ + h_;
  canvas_ = cv::Mat(H + H % 2, W + W % 2, CV_8UC3, cv::Scalar::all(0));
}

std::string SideBySideCanvas::subtitle(int i, uint64_t frame, double psnrDb) {
  char buf[64];
  if (i == 1) {
    if (std::isfinite(psnrDb))
      std::snprintf(buf, sizeof buf, "PSNR %.1f dB", psnrDb);
    else
      std::snprintf(buf, sizeof buf, "PSNR exact");
  } else {
    std::snprintf(buf, sizeof buf, "frame %llu", static_cast<unsigned long long>(frame));
  }
  return buf;
}

void SideBySideCanvas::text(const std::string& s, int x, int baseline) {
  cv::putText(canvas_, s, {x, baseline}, cv::FONT_HERSHEY_SIMPLEX, scale_, cv::Scalar::all(255), 1, cv::LINE_AA);
}

const cv::Mat& SideBySideCanvas::compose(const cv::Mat& input, const cv::Mat& reconstruction,
                                         const cv::Mat& synthesized, uint64_t frame, double psnrDb) {
  canvas_.setTo(cv::Scalar::all(0));
  const cv::Mat* panels[3] = {&input, &reconstruction, &synthesized};
  for (int i = 0; i < 3; ++i) {
    panels[i]->copyTo(canvas_(panel(i)));
    text(kTitles[static_cast<std::size_t>(i)], i * w_ + 4, 2 + ascent_);
    text(subtitle(i, frame, psnrDb), i * w_ + 4, 2 + line_ + ascent_);
  }
  return canvas_;
}

}  // namespace flame::synthesis
