// FrameAnalyzer: downsample, threshold against noise and peak, label 8-connected components, measure them.
#include "core/curation/FrameAnalyzer.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

namespace flame::curation {

namespace {

// Blocks outside a mask get this value so that no threshold is ever passed and no peak found there.
constexpr float kOutside = -1e30f;
// Sigma clipping keeps values within this many noise levels of the median.
constexpr double kClipSigmas = 3.0;
// MAD → Gaussian σ.
constexpr double kMadToSigma = 1.4826;

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// Block mean of a float image over f×f blocks (f = 1 or 2), for the blocks of `rect`.
void blockMean(const cv::Mat& src, int f, const cv::Rect& rect, cv::Mat& out) {
  out.create(rect.size(), CV_32FC1);
  for (int by = 0; by < rect.height; ++by) {
    float* o = out.ptr<float>(by);
    if (f == 1) {
      const float* r = src.ptr<float>(rect.y + by) + rect.x;
      std::copy(r, r + rect.width, o);
      continue;
    }
    const float* r0 = src.ptr<float>(2 * (rect.y + by)) + 2 * rect.x;
    const float* r1 = src.ptr<float>(2 * (rect.y + by) + 1) + 2 * rect.x;
    for (int bx = 0; bx < rect.width; ++bx) o[bx] = 0.25f * (r0[2 * bx] + r0[2 * bx + 1] + r1[2 * bx] + r1[2 * bx + 1]);
  }
}

Result<cv::Mat> floatMap(const cv::Mat& m, int w, int h, const char* what) {
  if (m.cols != w || m.rows != h)
    return fail(std::string("dark calibration: the ") + what + " map is " + sizeText(m.cols, m.rows) +
                " but the frames are " + sizeText(w, h));
  if (m.channels() != 1) return fail(std::string("dark calibration: the ") + what + " map must have one channel");
  cv::Mat f;
  m.convertTo(f, CV_32F);
  return f;
}

}  // namespace

Result<FrameAnalyzer> FrameAnalyzer::create(const CurationOptions& options, const AnalysisRegion& region,
                                            const cv::Mat& noise, const cv::Mat& darkLevel) {
  FLAME_TRY(options.check());
  if (region.empty()) return fail("curation: the analysis region is empty");
  if (!darkLevel.empty() && noise.empty()) return fail("dark calibration: a dark level needs its per-pixel noise map");
  FrameAnalyzer a;
  a.options_ = options;
  a.region_ = region;
  a.f_ = options.downsample;
  const int f = a.f_;
  const int w = region.width(), h = region.height();

  // A block is analysed only when every pixel in it is: a mask's edge never lets outside light in.
  cv::Mat blocks(h / f, w / f, CV_8UC1);
  for (int by = 0; by < blocks.rows; ++by) {
    uint8_t* b = blocks.ptr<uint8_t>(by);
    for (int bx = 0; bx < blocks.cols; ++bx) {
      uint8_t v = 255;
      for (int dy = 0; dy < f; ++dy)
        for (int dx = 0; dx < f; ++dx) v = std::min(v, region.mask().at<uint8_t>(by * f + dy, bx * f + dx));
      b[bx] = v;
    }
  }
  a.rect_ = cv::boundingRect(blocks);
  if (a.rect_.empty())
    return fail("curation: the region (" + region.description() + ") is too small to analyse at downsample " +
                std::to_string(f));
  a.blockMask_ = blocks(a.rect_).clone();
  if (cv::countNonZero(a.blockMask_) != a.rect_.area()) cv::bitwise_not(a.blockMask_, a.outside_);

  // The region's edge: analysed blocks with a 4-neighbour outside the region (or off the frame).
  cv::Mat padded, eroded;
  cv::copyMakeBorder(a.blockMask_, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::erode(padded, eroded, cv::getStructuringElement(cv::MORPH_CROSS, {3, 3}), {-1, -1}, 1, cv::BORDER_CONSTANT,
            cv::Scalar(0));
  for (int y = 0; y < a.rect_.height; ++y)
    for (int x = 0; x < a.rect_.width; ++x)
      if (a.blockMask_.at<uint8_t>(y, x) && !eroded.at<uint8_t>(y + 1, x + 1)) {
        // With the base allowed on the bottom edge, blocks whose lower neighbour is outside are no edge.
        if (options.baseAtBottom && !padded.at<uint8_t>(y + 2, x + 1)) continue;
        a.ring_.push_back(y * a.rect_.width + x);
      }

  if (!noise.empty()) {
    auto sigma = floatMap(noise, w, h, "noise");
    if (!sigma) return std::move(sigma).takeError();
    cv::Mat variance;
    cv::max(*sigma, options.minNoise, variance);
    cv::multiply(variance, variance, variance);
    cv::Mat meanVariance;
    blockMean(variance, f, a.rect_, meanVariance);
    // σ of a mean of f² independent pixels: sqrt(Σσ²)/f² = sqrt(mean σ²)/f.
    cv::Mat blockNoise;
    cv::sqrt(meanVariance, blockNoise);
    blockNoise *= 1.0 / f;
    std::vector<float> values;
    for (int y = 0; y < blockNoise.rows; ++y)
      for (int x = 0; x < blockNoise.cols; ++x)
        if (a.blockMask_.at<uint8_t>(y, x)) values.push_back(blockNoise.at<float>(y, x));
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    a.medianNoise_ = values[values.size() / 2];
    a.kNoise_ = blockNoise * options.noiseK;
  }
  if (!darkLevel.empty()) {
    auto level = floatMap(darkLevel, w, h, "dark level");
    if (!level) return std::move(level).takeError();
    blockMean(*level, f, a.rect_, a.dark_);
  }
  a.minComponentBlocks_ = (options.minComponentArea + f * f - 1) / (f * f);
  a.minFlameBlocks_ = (options.minFlameArea + f * f - 1) / (f * f);
  return a;
}

Result<FrameAnalysis> FrameAnalyzer::analyze(const capture::Frame& frame) {
  if (frame.image.type() != CV_16UC1 || frame.width() != region_.width() || frame.height() != region_.height())
    return fail("frame " + std::to_string(frame.info.frameId) + ": expected a " +
                sizeText(region_.width(), region_.height()) + " 16-bit image, got " +
                sizeText(frame.width(), frame.height()) + (frame.image.type() == CV_16UC1 ? "" : " of another type"));
  if (!capture::isSupportedBitDepth(frame.info.bitDepth))
    return fail("frame " + std::to_string(frame.info.frameId) + ": unsupported bit depth " +
                std::to_string(frame.info.bitDepth));
  binRaw(frame.image, frame.info.bitDepth, !dark_.empty());
  double background = 0.0, noise = medianNoise_;
  if (kNoise_.empty()) estimateFromHistogram(frame.info.bitDepth, background, noise);
  return segment(background, noise);
}

Result<FrameAnalysis> FrameAnalyzer::analyzeSignal(const cv::Mat& signal, const cv::Mat& raw, int bitDepth) {
  if (signal.type() != CV_32FC1 || signal.cols != region_.width() || signal.rows != region_.height())
    return fail("curation: expected a " + sizeText(region_.width(), region_.height()) + " float signal image, got " +
                sizeText(signal.cols, signal.rows));
  if (!raw.empty() && (raw.type() != CV_16UC1 || raw.size() != signal.size()))
    return fail("curation: the raw frame does not match the signal image");
  if (!capture::isSupportedBitDepth(bitDepth))
    return fail("curation: unsupported bit depth " + std::to_string(bitDepth));
  binSignal(signal, raw, bitDepth);
  double background = 0.0, noise = medianNoise_;
  if (kNoise_.empty()) estimateFromSamples(background, noise);
  return segment(background, noise);
}

void FrameAnalyzer::binRaw(const cv::Mat& raw, int bitDepth, bool subtractDark) {
  signal_.create(rect_.size(), CV_32FC1);
  saturated_.create(rect_.size(), CV_8UC1);
  const unsigned top = (1u << bitDepth) - 1u;
  for (int by = 0; by < rect_.height; ++by) {
    float* s = signal_.ptr<float>(by);
    uint8_t* c = saturated_.ptr<uint8_t>(by);
    if (f_ == 1) {
      const uint16_t* r = raw.ptr<uint16_t>(rect_.y + by) + rect_.x;
      for (int bx = 0; bx < rect_.width; ++bx) {
        s[bx] = static_cast<float>(r[bx]);
        c[bx] = r[bx] >= top;
      }
    } else {
      const uint16_t* r0 = raw.ptr<uint16_t>(2 * (rect_.y + by)) + 2 * rect_.x;
      const uint16_t* r1 = raw.ptr<uint16_t>(2 * (rect_.y + by) + 1) + 2 * rect_.x;
      for (int bx = 0; bx < rect_.width; ++bx) {
        const unsigned a = r0[2 * bx], b = r0[2 * bx + 1], d = r1[2 * bx], e = r1[2 * bx + 1];
        s[bx] = 0.25f * static_cast<float>(a + b + d + e);
        c[bx] = static_cast<uint8_t>((a >= top) + (b >= top) + (d >= top) + (e >= top));
      }
    }
    if (subtractDark) {
      const float* k = dark_.ptr<float>(by);
      for (int bx = 0; bx < rect_.width; ++bx) s[bx] -= k[bx];
    }
  }
  if (!outside_.empty()) signal_.setTo(kOutside, outside_);
}

void FrameAnalyzer::binSignal(const cv::Mat& signal, const cv::Mat& raw, int bitDepth) {
  blockMean(signal, f_, rect_, signal_);
  saturated_.create(rect_.size(), CV_8UC1);
  if (raw.empty()) {
    saturated_.setTo(0);
  } else {
    const uint16_t top = static_cast<uint16_t>((1u << bitDepth) - 1u);
    for (int by = 0; by < rect_.height; ++by) {
      uint8_t* c = saturated_.ptr<uint8_t>(by);
      for (int bx = 0; bx < rect_.width; ++bx) {
        int n = 0;
        for (int dy = 0; dy < f_; ++dy) {
          const uint16_t* r = raw.ptr<uint16_t>(f_ * (rect_.y + by) + dy) + f_ * (rect_.x + bx);
          for (int dx = 0; dx < f_; ++dx) n += r[dx] >= top;
        }
        c[bx] = static_cast<uint8_t>(n);
      }
    }
  }
  if (!outside_.empty()) signal_.setTo(kOutside, outside_);
}

// Background and noise of a raw frame without a dark: the sigma-clipped median and MAD of block
// sums (integers) sampled on every second block row and column, from a histogram so that it stays
// cheap on the live path. The flame is bright and compact, so clipping removes it within a few rounds.
void FrameAnalyzer::estimateFromHistogram(int bitDepth, double& background, double& noise) {
  const int blockPixels = f_ * f_;
  const uint64_t maxSum = static_cast<uint64_t>(blockPixels) * ((1u << bitDepth) - 1u);
  int shift = 0;
  while ((maxSum >> shift) >= 65536) ++shift;
  const int bins = static_cast<int>(maxSum >> shift) + 1;
  histogram_.assign(bins + 1, 0);
  for (int by = 0; by < rect_.height; by += 2) {
    const float* s = signal_.ptr<float>(by);
    for (int bx = 0; bx < rect_.width; bx += 2)
      if (s[bx] >= 0.0f) ++histogram_[static_cast<uint32_t>(s[bx] * blockPixels + 0.5f) >> shift];
  }
  // Prefix sums in place: P[i] = count of bins < i.
  uint32_t run = 0;
  for (int i = 0; i < bins + 1; ++i) {
    const uint32_t c = histogram_[i];
    histogram_[i] = run;
    run += c;
  }
  auto count = [&](int lo, int hi) {  // inclusive bins, clamped
    lo = std::max(lo, 0);
    hi = std::min(hi, bins - 1);
    return hi < lo ? 0u : histogram_[hi + 1] - histogram_[lo];
  };
  int lo = 0, hi = bins - 1;
  double median = 0.0, sigma = 1.0;
  for (int round = 0; round < 10; ++round) {
    const uint32_t n = count(lo, hi);
    if (n == 0) break;
    const double half = 0.5 * n;
    int a = lo, b = hi;  // smallest m with count(lo, m) ≥ half
    while (a < b) {
      const int m = (a + b) / 2;
      if (count(lo, m) >= half)
        b = m;
      else
        a = m + 1;
    }
    const int m = a;
    int d0 = 0, d1 = std::max(m - lo, hi - m);  // smallest d with count(m−d, m+d) ≥ half
    while (d0 < d1) {
      const int d = (d0 + d1) / 2;
      if (count(std::max(lo, m - d), std::min(hi, m + d)) >= half)
        d1 = d;
      else
        d0 = d + 1;
    }
    const int d = d0;
    // Values are integers: interpolate inside the last ring of bins for a sub-bin MAD.
    const double inner = d == 0 ? 0.0 : count(std::max(lo, m - d + 1), std::min(hi, m + d - 1));
    const double outer = count(std::max(lo, m - d), std::min(hi, m + d));
    const double mad = std::max(0.0, d - 0.5 + (outer > inner ? (half - inner) / (outer - inner) : 0.5));
    median = m;
    sigma = std::max(kMadToSigma * mad, 1.0);
    const int newLo = std::max(lo, static_cast<int>(std::floor(m - kClipSigmas * sigma)));
    const int newHi = std::min(hi, static_cast<int>(std::ceil(m + kClipSigmas * sigma)));
    if (newLo == lo && newHi == hi) break;
    lo = newLo;
    hi = newHi;
  }
  const double unit = static_cast<double>(1u << shift) / blockPixels;  // one bin in DN of a block mean
  background = (median + (shift ? 0.5 : 0.0)) * unit;
  noise = std::max(sigma * unit, options_.minNoise / f_);
}

// Background and noise of a dark-subtracted image without a noise map: sigma-clipped median and
// MAD of every second block in each direction.
void FrameAnalyzer::estimateFromSamples(double& background, double& noise) {
  samples_.clear();
  for (int by = 0; by < rect_.height; by += 2) {
    const float* s = signal_.ptr<float>(by);
    for (int bx = 0; bx < rect_.width; bx += 2)
      if (s[bx] > kOutside) samples_.push_back(s[bx]);
  }
  double median = 0.0, sigma = options_.minNoise / f_;
  std::vector<float> work, deviations;
  double lo = -HUGE_VAL, hi = HUGE_VAL;
  for (int round = 0; round < 6; ++round) {
    work.clear();
    for (float v : samples_)
      if (v >= lo && v <= hi) work.push_back(v);
    if (work.empty()) break;
    std::nth_element(work.begin(), work.begin() + work.size() / 2, work.end());
    median = work[work.size() / 2];
    deviations.resize(work.size());
    for (std::size_t i = 0; i < work.size(); ++i) deviations[i] = std::fabs(work[i] - static_cast<float>(median));
    std::nth_element(deviations.begin(), deviations.begin() + deviations.size() / 2, deviations.end());
    sigma = std::max(kMadToSigma * deviations[deviations.size() / 2], options_.minNoise / f_);
    const double newLo = median - kClipSigmas * sigma, newHi = median + kClipSigmas * sigma;
    if (newLo == lo && newHi == hi) break;
    lo = newLo;
    hi = newHi;
  }
  background = median;
  noise = sigma;
}

FrameAnalysis FrameAnalyzer::segment(double background, double noise) {
  FrameAnalysis out;
  out.background = background;
  out.noise = noise;
  const float bg = static_cast<float>(background);

  // The peak ignores single-block outliers (hot pixels, sparks): the larger of each horizontal
  // pair's smaller value. A flame is wide enough for its peak to survive this.
  float pairPeak = kOutside;
  for (int by = 0; by < rect_.height; ++by) {
    const float* s = signal_.ptr<float>(by);
    for (int bx = 0; bx + 1 < rect_.width; ++bx) pairPeak = std::max(pairPeak, std::min(s[bx], s[bx + 1]));
  }
  out.peak = std::max(0.0, static_cast<double>(pairPeak) - background);
  const double relative = options_.peakFraction * out.peak;

  if (kNoise_.empty()) {
    out.threshold = std::max(options_.noiseK * noise, relative);
    cv::compare(signal_, background + out.threshold, binary_, cv::CMP_GT);
  } else {
    out.threshold = std::max(options_.noiseK * medianNoise_, relative);
    cv::max(kNoise_, relative, thresholds_);
    if (background != 0.0) thresholds_ += background;
    cv::compare(signal_, thresholds_, binary_, cv::CMP_GT);
  }

  out.splitSaddle = flood(bg, options_.noiseK * noise);
  const int n = static_cast<int>(sets_.size());
  const int blockPixels = f_ * f_;
  double total = 0.0;
  int largest = 0;
  for (const Basin& b : sets_) {
    if (b.area < minComponentBlocks_) continue;
    ++out.components;
    total += b.light;
    largest = std::max(largest, b.area);
    out.area += b.area * blockPixels;
    out.saturatedPixels += b.clipped;
  }
  out.light = total * blockPixels;
  out.saturatedFraction = out.area > 0 ? static_cast<double>(out.saturatedPixels) / out.area : 0.0;
  out.flamePresent = largest >= minFlameBlocks_;
  if (!out.flamePresent) return out;

  // Smoke streaks: components far dimmer than the brightest and drawn out (docs/curation.md).
  double brightest = 0.0;
  for (const Basin& b : sets_)
    if (b.area >= minComponentBlocks_) brightest = std::max(brightest, b.peak);
  std::vector<uint8_t> plume(n, 0), smoke(n, 0);
  for (int i = 0; i < n; ++i) {
    const Basin& b = sets_[i];
    if (b.area < minComponentBlocks_) continue;
    if (b.peak < options_.smokePeakFraction * brightest && b.elongation() >= options_.smokeElongation) {
      smoke[i] = 1;
      ++out.smokeStreaks;
    }
  }
  for (int i = 0; i < n; ++i) {
    const Basin& b = sets_[i];
    if (b.area < minComponentBlocks_ || smoke[i]) continue;
    if (b.light < options_.plumeLightFraction * total) continue;
    plume[i] = 1;
    ++out.plumes;
    const cv::Rect box((rect_.x + b.x0) * f_, (rect_.y + b.y0) * f_, (b.x1 - b.x0 + 1) * f_, (b.y1 - b.y0 + 1) * f_);
    out.boundingBox = out.boundingBox.empty() ? box : (out.boundingBox | box);
  }
  const int* labels = labels_.ptr<int>(0);
  for (int offset : ring_)
    if (labels[offset] >= 0 && plume[labels[offset]]) {
      out.touchesEdge = true;
      break;
    }
  return out;
}

double FrameAnalyzer::Basin::elongation() const {
  if (area < 2) return 1.0;
  const double n = area, mx = sx / n, my = sy / n;
  // Each block spans one unit: its own variance 1/12 keeps a one-block-wide line finite.
  const double cxx = sxx / n - mx * mx + 1.0 / 12, cyy = syy / n - my * my + 1.0 / 12, cxy = sxy / n - mx * my;
  const double half = 0.5 * (cxx + cyy), root = std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
  const double major = half + root, minor = std::max(half - root, 1e-9);
  return std::sqrt(major / minor);
}

// Watershed by flooding (0-dimensional persistence): the flame's blocks are visited from the
// brightest down; a block joins the basin of its brightest visited neighbour, and two basins that
// meet merge unless the level where they meet (the saddle) lies below saddleFraction of the
// smaller basin's peak (and that peak stands clear of the saddle by more than the noise): then
// they are separate plumes, however bright the bridge is against one global threshold.
double FrameAnalyzer::flood(float bg, double minDepth) {
  double split = 0.0;
  const int w = rect_.width, h = rect_.height;
  labels_.create(rect_.size(), CV_32SC1);
  labels_.setTo(-1);
  order_.clear();
  for (int by = 0; by < h; ++by) {
    const uint8_t* b = binary_.ptr<uint8_t>(by);
    for (int bx = 0; bx < w; ++bx)
      if (b[bx]) order_.push_back(by * w + bx);
  }
  const float* s = signal_.ptr<float>(0);
  std::stable_sort(order_.begin(), order_.end(), [s](int a, int b) { return s[a] > s[b]; });
  parent_.clear();
  sets_.clear();
  auto find = [this](int i) {
    while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];
    return i;
  };
  int* label = labels_.ptr<int>(0);
  const uint8_t* clipped = saturated_.ptr<uint8_t>(0);
  const double fraction = options_.saddleFraction;
  int roots[8];
  for (int idx : order_) {
    const int y = idx / w, x = idx % w;
    int nr = 0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx == 0 && dy == 0) || y + dy < 0 || y + dy >= h || x + dx < 0 || x + dx >= w) continue;
        const int l = label[idx + dy * w + dx];
        if (l < 0) continue;
        const int r = find(l);
        if (std::find(roots, roots + nr, r) == roots + nr) roots[nr++] = r;
      }
    const double level = static_cast<double>(s[idx]) - bg;
    int main;
    if (nr == 0) {
      main = static_cast<int>(sets_.size());
      parent_.push_back(main);
      sets_.push_back({level, 0.0, 0, 0, x, y, x, y});
    } else {
      main = roots[0];
      for (int k = 1; k < nr; ++k)
        if (sets_[roots[k]].peak > sets_[main].peak) main = roots[k];
      for (int k = 0; k < nr; ++k) {
        const int r = roots[k];
        if (r == main) continue;
        const double smaller = std::min(sets_[main].peak, sets_[r].peak);
        const bool separate = level < fraction * smaller && smaller - level > minDepth;
        if (separate) {
          split = std::max(split, level / smaller);
          continue;
        }
        parent_[r] = main;
        Basin& m = sets_[main];
        const Basin& o = sets_[r];
        m.light += o.light;
        m.area += o.area;
        m.clipped += o.clipped;
        m.x0 = std::min(m.x0, o.x0);
        m.y0 = std::min(m.y0, o.y0);
        m.x1 = std::max(m.x1, o.x1);
        m.y1 = std::max(m.y1, o.y1);
        m.sx += o.sx;
        m.sy += o.sy;
        m.sxx += o.sxx;
        m.syy += o.syy;
        m.sxy += o.sxy;
      }
    }
    label[idx] = main;
    Basin& m = sets_[main];
    m.light += level;
    m.area += 1;
    m.clipped += clipped[idx];
    m.x0 = std::min(m.x0, x);
    m.y0 = std::min(m.y0, y);
    m.x1 = std::max(m.x1, x);
    m.y1 = std::max(m.y1, y);
    m.sx += x;
    m.sy += y;
    m.sxx += static_cast<double>(x) * x;
    m.syy += static_cast<double>(y) * y;
    m.sxy += static_cast<double>(x) * y;
  }
  // Every block names its final basin; the basins that merged away are emptied.
  for (int idx : order_) label[idx] = find(label[idx]);
  for (int i = 0; i < static_cast<int>(sets_.size()); ++i)
    if (parent_[i] != i) sets_[i].area = 0;
  return split;
}

}  // namespace flame::curation
