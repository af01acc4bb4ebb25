// ShapeWarp: forward (normalising) and inverse (rendering) warps between a frame and the canonical grid.
#include "core/model/ShapeWarp.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "core/model/CubicSpline.h"

namespace flame::model {

namespace {
constexpr int kLutPerRow = 4;
}

ShapeWarp::ShapeWarp(const ModelOptions& options, const SequencePose& pose, const FlameShape& shape, int scale)
    : o_(options), pose_(pose), height_(shape.height), scale_(scale) {
  const CubicSpline path(ShapeEstimator::sampleHeights(static_cast<int>(shape.path.size()), o_.sliceSpan), shape.path);
  const CubicSpline width(ShapeEstimator::sampleHeights(static_cast<int>(shape.width.size()), o_.sliceSpan),
                          shape.width);
  const double wmin = ShapeEstimator::minWidth(shape.height, scale);
  const int H = o_.gridHeight;
  const double dt = (o_.tMax - o_.tMin) / (H - 1);
  rowPath_.resize(H);
  rowWidth_.resize(H);
  for (int r = 0; r < H; ++r) {
    const double t = o_.tMax - r * dt;
    rowPath_[r] = path(t);
    rowWidth_[r] = std::max(wmin, width(t));
  }
  const int n = (H - 1) * kLutPerRow + 1;
  lutPath_.resize(n);
  lutInvWidth_.resize(n);
  for (int k = 0; k < n; ++k) {
    const double t = o_.tMax - (static_cast<double>(k) / kLutPerRow) * dt;
    lutPath_[k] = static_cast<float>(path(t));
    lutInvWidth_[k] = static_cast<float>(1.0 / std::max(wmin, width(t)));
  }
}

void ShapeWarp::normalise(const cv::Mat& work, cv::Mat& canonical) const {
  const int H = o_.gridHeight, W = o_.gridWidth;
  cv::Mat mapX(H, W, CV_32F), mapY(H, W, CV_32F);
  const cv::Point2d a = pose_.axis, n = pose_.normal();
  const double dt = (o_.tMax - o_.tMin) / (H - 1), du = 2.0 * o_.uMax / (W - 1);
  const double off = 0.5 * (scale_ - 1), inv = 1.0 / scale_;
  for (int r = 0; r < H; ++r) {
    const double s = (o_.tMax - r * dt) * height_;
    float* mx = mapX.ptr<float>(r);
    float* my = mapY.ptr<float>(r);
    for (int c = 0; c < W; ++c) {
      const double l = rowPath_[r] + (-o_.uMax + c * du) * rowWidth_[r];
      const double px = pose_.base.x + s * a.x + l * n.x, py = pose_.base.y + s * a.y + l * n.y;
      mx[c] = static_cast<float>((px - off) * inv);
      my[c] = static_cast<float>((py - off) * inv);
    }
  }
  canonical.create(H, W, CV_32F);
  cv::remap(work, canonical, mapX, mapY, cv::INTER_CUBIC, cv::BORDER_CONSTANT, cv::Scalar(0));
}

template <typename T>
void ShapeWarp::renderRows(const cv::Mat& padded, double intensity, cv::Mat& out, double maxValue, cv::Rect box) const {
  const int H = o_.gridHeight, W = o_.gridWidth;
  const cv::Point2d a = pose_.axis, n = pose_.normal();
  // Canonical row and (before the path/width correction) lateral position are affine in the pixel
  // position, so a scanline needs only additions; path and width come from the per-row tables.
  const double rowPerS = -(H - 1) / ((o_.tMax - o_.tMin) * height_);
  const double row0 = o_.tMax * (H - 1) / (o_.tMax - o_.tMin);
  const float colScale = static_cast<float>((W - 1) / (2.0 * o_.uMax));
  const float colOff = static_cast<float>(o_.uMax * colScale);
  const float rowMax = static_cast<float>(H - 1), colMax = static_cast<float>(W - 1);
  const float gain = static_cast<float>(intensity), vmax = static_cast<float>(maxValue);
  const float* lp = lutPath_.data();
  const float* lw = lutInvWidth_.data();
  const float* C = padded.ptr<float>(0);
  const std::size_t stride = padded.step1();
  for (int y = box.y; y < box.y + box.height; ++y) {
    T* dst = out.ptr<T>(y);
    const double dy = y - pose_.base.y;
    const double dx0 = box.x - pose_.base.x;
    const float r0 = static_cast<float>(row0 + rowPerS * (dx0 * a.x + dy * a.y));
    const float dr = static_cast<float>(rowPerS * a.x);
    const float l0 = static_cast<float>(dx0 * n.x + dy * n.y);
    const float dl = static_cast<float>(n.x);
    for (int i = 0; i < box.width; ++i) {
      const float rf = r0 + dr * i;
      float v = 0.0f;
      if (rf >= 0.0f && rf <= rowMax) {
        const int k = static_cast<int>(rf * kLutPerRow + 0.5f);
        const float cf = (l0 + dl * i - lp[k]) * lw[k] * colScale + colOff;
        if (cf >= 0.0f && cf <= colMax) {
          const int ri = static_cast<int>(rf), ci = static_cast<int>(cf);
          const float fr = rf - ri, fc = cf - ci;
          const float* p = C + ri * stride + ci;
          const float top = p[0] + fc * (p[1] - p[0]);
          const float bot = p[stride] + fc * (p[stride + 1] - p[stride]);
          v = (top + fr * (bot - top)) * gain;
        }
      }
      if constexpr (std::is_same_v<T, float>) {
        dst[box.x + i] = v;
      } else {
        v = std::clamp(v, 0.0f, vmax);
        dst[box.x + i] = static_cast<T>(v + 0.5f);
      }
    }
  }
}

void ShapeWarp::render(const cv::Mat& canonical, double intensity, cv::Mat& out, double maxValue) const {
  const int H = o_.gridHeight, W = o_.gridWidth;
  // One zero row and column past the grid let the bilinear lookup read p[1] and p[stride] unguarded.
  cv::Mat padded = cv::Mat::zeros(H + 1, W + 1, CV_32F);
  canonical.copyTo(padded(cv::Rect(0, 0, W, H)));
  // The grid's footprint in the frame: the bounding box of its left and right boundary curves.
  const cv::Point2d a = pose_.axis, n = pose_.normal();
  const double dt = (o_.tMax - o_.tMin) / (H - 1);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int r = 0; r < H; ++r) {
    const double s = (o_.tMax - r * dt) * height_;
    for (double u : {-o_.uMax, o_.uMax}) {
      const double l = rowPath_[r] + u * rowWidth_[r];
      const double px = pose_.base.x + s * a.x + l * n.x, py = pose_.base.y + s * a.y + l * n.y;
      x0 = std::min(x0, px);
      x1 = std::max(x1, px);
      y0 = std::min(y0, py);
      y1 = std::max(y1, py);
    }
  }
  // Out-of-range parameters (a hand-edited params.csv) must not turn into undefined int casts.
  out.setTo(cv::Scalar(0));
  if (!std::isfinite(x0) || !std::isfinite(x1) || !std::isfinite(y0) || !std::isfinite(y1) || !std::isfinite(height_))
    return;
  x0 = std::clamp(x0, -2.0, out.cols + 2.0);
  x1 = std::clamp(x1, -2.0, out.cols + 2.0);
  y0 = std::clamp(y0, -2.0, out.rows + 2.0);
  y1 = std::clamp(y1, -2.0, out.rows + 2.0);
  cv::Rect box(static_cast<int>(std::floor(std::max(x0 - 1, -1.0))),
               static_cast<int>(std::floor(std::max(y0 - 1, -1.0))), 0, 0);
  box.width = static_cast<int>(std::ceil(std::min(x1 + 1, static_cast<double>(out.cols)))) - box.x + 1;
  box.height = static_cast<int>(std::ceil(std::min(y1 + 1, static_cast<double>(out.rows)))) - box.y + 1;
  box &= cv::Rect(0, 0, out.cols, out.rows);
  // Outside the footprint the model has no flame (cleared above).
  if (box.width <= 0 || box.height <= 0) return;
  if (out.type() == CV_32F)
    renderRows<float>(padded, intensity, out, maxValue, box);
  else
    renderRows<uint16_t>(padded, intensity, out, maxValue, box);
}

}  // namespace flame::model
