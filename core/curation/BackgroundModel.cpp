// BackgroundModel: temporal percentiles per pixel, a static/flame split by the spread, and a fill where the flame
// stays.
#include "core/curation/BackgroundModel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace flame::curation {

namespace {

// For Gaussian noise the 10th and 90th percentiles lie 1.2816 σ either side of the median.
constexpr double kP10ToSigma = 1.2816;
// A pixel is static when its 10-90 % spread stays within this many times what noise alone gives
// (2 × 1.2816 σ), plus one DN for the quantisation of 8-bit video.
constexpr double kStaticSpread = 3.0;
// Where the flame passes, the low percentile is the background unless it stands this many σ above
// the static scene filled in from around: then the flame never left the pixel.
constexpr double kNeverLeftSigmas = 6.0;

float at(std::vector<uint16_t>& v, double q) {
  const std::size_t k = static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return static_cast<float>(v[k]);
}

// The static scene carried into the pixels the flame covers: for each, the nearest static pixel
// to its left, right, above and below, weighted by 1/distance² (the sides of a jar or a wall reach
// in along the row, a rim along the column). A pixel with no static pixel in its row or column
// takes the median of the static scene.
cv::Mat fillFromStatic(const cv::Mat& level, const cv::Mat& isStatic) {
  const int w = level.cols, h = level.rows;
  std::vector<float> values;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (isStatic.at<uint8_t>(y, x)) values.push_back(level.at<float>(y, x));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
  const float fallback = values[values.size() / 2];
  cv::Mat sum(h, w, CV_64F, cv::Scalar(0)), weight(h, w, CV_64F, cv::Scalar(0));
  auto scan = [&](int count, int length, auto pixel) {
    for (int line = 0; line < count; ++line)
      for (int dir : {1, -1}) {
        int last = -1;
        for (int k = dir > 0 ? 0 : length - 1; k >= 0 && k < length; k += dir) {
          auto [y, x] = pixel(line, k);
          if (isStatic.at<uint8_t>(y, x)) {
            last = k;
            continue;
          }
          if (last < 0) continue;
          auto [sy, sx] = pixel(line, last);
          const double d = std::abs(k - last), wt = 1.0 / (d * d);
          sum.at<double>(y, x) += wt * level.at<float>(sy, sx);
          weight.at<double>(y, x) += wt;
        }
      }
  };
  scan(h, w, [](int y, int x) { return std::pair<int, int>{y, x}; });
  scan(w, h, [](int x, int y) { return std::pair<int, int>{y, x}; });
  cv::Mat out(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double wt = weight.at<double>(y, x);
      out.at<float>(y, x) = wt > 0 ? static_cast<float>(sum.at<double>(y, x) / wt) : fallback;
    }
  return out;
}

// Pixels clipped nine times in ten do not change, whatever is there. Where they touch pixels the
// flame passes over, they are the flame's clipped core, which never leaves; elsewhere a static
// highlight (a specular reflection on the glass), part of the scene.
void staticUnlessFlameCore(cv::Mat& isStatic, const cv::Mat& alwaysClipped) {
  if (cv::countNonZero(alwaysClipped) == 0) return;
  cv::Mat moving = isStatic == 0, near;
  moving.setTo(0, alwaysClipped);
  cv::dilate(moving, near, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  cv::Mat parts;
  const int n = cv::connectedComponents(alwaysClipped, parts, 8, CV_32S);
  std::vector<uint8_t> core(static_cast<std::size_t>(n), 0);
  for (int y = 0; y < parts.rows; ++y)
    for (int x = 0; x < parts.cols; ++x)
      if (parts.at<int>(y, x) > 0 && near.at<uint8_t>(y, x)) core[static_cast<std::size_t>(parts.at<int>(y, x))] = 1;
  for (int y = 0; y < parts.rows; ++y)
    for (int x = 0; x < parts.cols; ++x)
      if (core[static_cast<std::size_t>(parts.at<int>(y, x))] && parts.at<int>(y, x) > 0)
        isStatic.at<uint8_t>(y, x) = 0;
}

}  // namespace

Result<BackgroundModel> BackgroundModel::estimate(capture::FrameSequence& sequence, int maxFrames) {
  const std::size_t total = sequence.size();
  if (total == 0) return fail(sequence.path() + ": no frames to estimate the background from");
  const int w = sequence.width(), h = sequence.height();
  const std::size_t n = std::min<std::size_t>(total, static_cast<std::size_t>(std::max(maxFrames, 1)));
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  // Frame-major: one frame's pixels after another, as they are read.
  std::vector<uint16_t> stack(pixels * n);
  capture::Frame frame;
  int top = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t index = n == 1 ? 0 : k * (total - 1) / (n - 1);
    FLAME_TRY(sequence.read(index, frame));
    if (frame.image.type() != CV_16UC1 || frame.image.cols != w || frame.image.rows != h)
      return fail(sequence.path() + ": frame " + std::to_string(index) + " does not match the sequence's geometry");
    top = (1 << frame.info.bitDepth) - 1;
    for (int y = 0; y < h; ++y) {
      const uint16_t* r = frame.image.ptr<uint16_t>(y);
      std::copy(r, r + w, stack.begin() + static_cast<std::ptrdiff_t>(k * pixels + static_cast<std::size_t>(y) * w));
    }
  }

  BackgroundModel m;
  m.frames = static_cast<int>(n);
  cv::Mat low(h, w, CV_32F), median(h, w, CV_32F), high(h, w, CV_32F), clipped(h, w, CV_8U);
  std::vector<uint16_t> v(n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * w + x;
      for (std::size_t k = 0; k < n; ++k) v[k] = stack[k * pixels + p];
      high.at<float>(y, x) = at(v, 1.0 - kLowPercentile);
      median.at<float>(y, x) = at(v, 0.5);
      low.at<float>(y, x) = at(v, kLowPercentile);
      clipped.at<uint8_t>(y, x) = low.at<float>(y, x) >= static_cast<float>(top) ? 255 : 0;
    }
  std::vector<uint16_t>().swap(stack);

  // The typical noise: the median over the frame of (median − p10)/1.2816; most pixels are static.
  cv::Mat sigma = (median - low) * (1.0 / kP10ToSigma);
  std::vector<float> all(sigma.begin<float>(), sigma.end<float>());
  std::nth_element(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(all.size() / 2), all.end());
  double typical = std::max(0.5, static_cast<double>(all[all.size() / 2]));
  // Where the flame covers much of the frame its light widens that median: once more over the
  // pixels found static with it.
  const cv::Mat spread = high - low;
  cv::Mat isStatic;
  for (int round = 0; round < 2; ++round) {
    isStatic = spread <= kStaticSpread * 2.0 * kP10ToSigma * typical + 1.0;
    staticUnlessFlameCore(isStatic, clipped);
    if (round == 1) break;
    all.clear();
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (isStatic.at<uint8_t>(y, x)) all.push_back(sigma.at<float>(y, x));
    if (all.empty()) break;
    std::nth_element(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(all.size() / 2), all.end());
    typical = std::max(0.5, static_cast<double>(all[all.size() / 2]));
  }
  m.noiseLevel = typical;
  const int staticPixels = cv::countNonZero(isStatic);
  m.flameShare = 1.0 - static_cast<double>(staticPixels) / static_cast<double>(pixels);

  m.level = median.clone();
  m.noise.create(h, w, CV_32F);
  cv::Mat fill;
  if (staticPixels > 0 && staticPixels < static_cast<int>(pixels)) fill = fillFromStatic(median, isStatic);
  int filled = 0;
  for (int y = 0; y < h; ++y) {
    const uint8_t* s = isStatic.ptr<uint8_t>(y);
    float* l = m.level.ptr<float>(y);
    float* e = m.noise.ptr<float>(y);
    const float* lo = low.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (s[x]) {
        e[x] = std::max(static_cast<float>(typical), sigma.at<float>(y, x));
        continue;
      }
      e[x] = static_cast<float>(typical);
      // The low percentile of noise alone lies 1.28 σ below the level.
      const float leftLevel = lo[x] + static_cast<float>(kP10ToSigma * typical);
      if (fill.empty()) {
        l[x] = leftLevel;
      } else if (leftLevel <= fill.at<float>(y, x) + static_cast<float>(kNeverLeftSigmas * typical)) {
        l[x] = leftLevel;
      } else {
        l[x] = fill.at<float>(y, x);
        ++filled;
      }
    }
  }
  m.filledShare = static_cast<double>(filled) / static_cast<double>(pixels);
  return m;
}

std::string BackgroundModel::description() const {
  char text[200];
  std::snprintf(text, sizeof text,
                "no dark: background estimated from %d frames (per-pixel temporal median; the flame passes over "
                "%.1f%% of the pixels, %.1f%% filled in from around; noise %.2f DN)",
                frames, 100.0 * flameShare, 100.0 * filledShare, noiseLevel);
  return text;
}

}  // namespace flame::curation
