// ColourTransfer: the learned intensity-to-RGB curve — its fit from pixel pairs (binned medians), lookup and JSON form.
#include "core/model/ColourTransfer.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

namespace flame::model {

namespace {

int median(const std::array<uint64_t, 256>& h, uint64_t total) {
  const uint64_t half = (total + 1) / 2;
  uint64_t seen = 0;
  for (int v = 0; v < 256; ++v) {
    seen += h[static_cast<std::size_t>(v)];
    if (seen >= half) return v;
  }
  return 255;
}

/// Σ h[x] (x − v)² over the histogram.
double squaredDeviation(const std::array<uint64_t, 256>& h, double v) {
  double s = 0;
  for (int x = 0; x < 256; ++x) s += static_cast<double>(h[static_cast<std::size_t>(x)]) * (x - v) * (x - v);
  return s;
}

}  // namespace

cv::Vec3d ColourTransfer::rgbAt(double t) const {
  if (points_.empty()) return {0, 0, 0};
  t = std::clamp(t, 0.0, 1.0);
  if (t <= points_.front().t) return {points_.front().r, points_.front().g, points_.front().b};
  for (std::size_t i = 1; i < points_.size(); ++i) {
    const Point& a = points_[i - 1];
    const Point& b = points_[i];
    if (t <= b.t) {
      const double f = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
      return {a.r + (b.r - a.r) * f, a.g + (b.g - a.g) * f, a.b + (b.b - a.b) * f};
    }
  }
  return {points_.back().r, points_.back().g, points_.back().b};
}

std::string ColourTransfer::check() const {
  if (points_.size() < 2) return "points: needs at least two control points";
  if (points_.size() > kMaxPoints) return "points: more than " + std::to_string(kMaxPoints) + " control points";
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const Point& p = points_[i];
    const std::string where = "points[" + std::to_string(i) + "]";
    if (!std::isfinite(p.t) || p.t < 0 || p.t > 1) return where + ": intensity must lie in [0, 1]";
    for (double c : {p.r, p.g, p.b})
      if (!std::isfinite(c) || c < 0 || c > 255) return where + ": R, G and B must lie in [0, 255]";
    if (i > 0 && p.t <= points_[i - 1].t) return where + ": intensities must increase";
  }
  if (points_.front().t != 0.0 || points_.back().t != 1.0)
    return "points: the first control point must be at intensity 0 and the last at 1";
  return {};
}

nlohmann::json ColourTransfer::toJson() const {
  nlohmann::json pts = nlohmann::json::array();
  for (const Point& p : points_) pts.push_back({p.t, p.r, p.g, p.b});
  return {{"points", pts},
          {"source", source},
          {"frames", frames},
          {"flame_pixels", flamePixels},
          {"clipped_pixels", clippedPixels},
          {"background_pixels", backgroundPixels},
          {"rms_error_rgb", rmsErrorRgb}};
}

Result<ColourTransfer> ColourTransfer::fromJson(const nlohmann::json& j, const std::string& file) {
  const std::string at = file + ": colour";
  if (!j.is_object()) return fail(at + ": not an object");
  if (!j.contains("points") || !j["points"].is_array()) return fail(at + ".points: missing or not an array");
  const auto& pts = j["points"];
  if (pts.size() > kMaxPoints) return fail(at + ".points: more than " + std::to_string(kMaxPoints) + " control points");
  ColourTransfer t;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i];
    if (!p.is_array() || p.size() != 4)
      return fail(at + ".points[" + std::to_string(i) + "]: expected [intensity, R, G, B]");
    for (const auto& x : p)
      if (!x.is_number() || !std::isfinite(x.get<double>()))
        return fail(at + ".points[" + std::to_string(i) + "]: expected four finite numbers");
    t.points_.push_back({p[0].get<double>(), p[1].get<double>(), p[2].get<double>(), p[3].get<double>()});
  }
  if (std::string bad = t.check(); !bad.empty()) return fail(at + "." + bad);
  if (j.contains("source")) {
    if (!j["source"].is_string()) return fail(at + ".source: not a string");
    t.source = j["source"].get<std::string>();
  }
  for (auto [key, field] :
       {std::pair{"frames", &t.frames}, std::pair{"flame_pixels", &t.flamePixels},
        std::pair{"clipped_pixels", &t.clippedPixels}, std::pair{"background_pixels", &t.backgroundPixels}}) {
    if (!j.contains(key)) continue;
    if (!j[key].is_number_unsigned()) return fail(at + "." + key + ": not a whole number");
    *field = j[key].get<uint64_t>();
  }
  if (j.contains("rms_error_rgb")) {
    if (!j["rms_error_rgb"].is_number() || !(j["rms_error_rgb"].get<double>() >= 0))
      return fail(at + ".rms_error_rgb: not a non-negative number");
    t.rmsErrorRgb = j["rms_error_rgb"].get<double>();
  }
  return t;
}

ColourTransferFit::ColourTransferFit(int bitDepth)
    : full_(std::ldexp(1.0, bitDepth) - 1.0),
      hist_(static_cast<std::size_t>(kBins)),
      count_(static_cast<std::size_t>(kBins), 0),
      sumT_(static_cast<std::size_t>(kBins), 0.0) {
  for (auto& h : hist_)
    for (auto& c : h) c.fill(0);
}

int ColourTransferFit::bin(double t) const {
  const int k = static_cast<int>(std::sqrt(std::clamp(t, 0.0, 1.0)) * kBins);
  return std::min(k, kBins - 1);
}

void ColourTransferFit::add(const cv::Mat& intensity, const cv::Mat& raw, const cv::Mat& bgr, const cv::Mat& mask) {
  CV_Assert(intensity.type() == CV_32FC1 && raw.type() == CV_16UC1 && bgr.type() == CV_8UC3);
  CV_Assert(intensity.size() == raw.size() && intensity.size() == bgr.size());
  CV_Assert(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == intensity.size()));
  ++frames_;
  const double clip = full_;
  const double flameT = ColourTransfer::kFlameFraction;
  for (int y = 0; y < intensity.rows; ++y) {
    const float* in = intensity.ptr<float>(y);
    const uint16_t* r = raw.ptr<uint16_t>(y);
    const cv::Vec3b* c = bgr.ptr<cv::Vec3b>(y);
    const uint8_t* m = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    for (int x = 0; x < intensity.cols; ++x) {
      if (m && !m[x]) continue;
      const float v = in[x];
      if (!(v == v)) continue;
      if (r[x] >= clip) {
        for (int ch = 0; ch < 3; ++ch) ++clipped_[static_cast<std::size_t>(ch)][c[x][2 - ch]];
        ++clippedCount_;
        continue;
      }
      // Where the fit subtracted much (a lit scene behind the flame, or the background estimate
      // where the flame never leaves), the pixel's colour is that of the sum, not of the flame's
      // intensity: left out.
      if (static_cast<double>(r[x]) - v > kMaxBackground * full_) {
        ++background_;
        continue;
      }
      const double t = std::clamp(static_cast<double>(v) / full_, 0.0, 1.0);
      const auto k = static_cast<std::size_t>(bin(t));
      for (int ch = 0; ch < 3; ++ch) ++hist_[k][static_cast<std::size_t>(ch)][c[x][2 - ch]];
      ++count_[k];
      sumT_[k] += t;
      if (t >= flameT) ++flame_;
    }
  }
}

Result<ColourTransfer> ColourTransferFit::finish(const std::string& source) const {
  std::vector<ColourTransfer::Point> pts;
  std::vector<std::size_t> bins;  // the bin of each point (kBins: the clipped pixels)
  for (std::size_t k = 0; k < static_cast<std::size_t>(kBins); ++k) {
    if (count_[k] < kMinPixels) continue;
    ColourTransfer::Point p;
    p.t = sumT_[k] / static_cast<double>(count_[k]);
    p.r = median(hist_[k][0], count_[k]);
    p.g = median(hist_[k][1], count_[k]);
    p.b = median(hist_[k][2], count_[k]);
    if (!pts.empty() && p.t <= pts.back().t) continue;
    pts.push_back(p);
    bins.push_back(k);
  }
  const bool clippedPoint = clippedCount_ >= kMinPixels;
  if (clippedPoint) {
    while (!pts.empty() && pts.back().t >= 1.0) {
      pts.pop_back();
      bins.pop_back();
    }
    pts.push_back({1.0, static_cast<double>(median(clipped_[0], clippedCount_)),
                   static_cast<double>(median(clipped_[1], clippedCount_)),
                   static_cast<double>(median(clipped_[2], clippedCount_))});
    bins.push_back(static_cast<std::size_t>(kBins));
  }
  const uint64_t flame = flame_ + clippedCount_;
  if (flame < 10 * kMinPixels || pts.empty())
    return fail(source + ": no colour was learned: only " + std::to_string(flame) +
                " flame pixels (above 2 % of full scale) in " + std::to_string(frames_) + " frames");
  // Grey: every point of the flame's range without chroma.
  double chroma = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].t < ColourTransfer::kFlameFraction) continue;
    chroma = std::max(chroma, std::max({pts[i].r, pts[i].g, pts[i].b}) - std::min({pts[i].r, pts[i].g, pts[i].b}));
  }
  if (chroma <= 3.0)
    return fail(source + ": no colour was learned: its flame pixels are grey (R = G = B within 3 levels)");

  // The error of the curve on the flame pixels, from the histograms (each channel's squared
  // deviations add up to the squared Euclidean distance).
  double sq = 0;
  uint64_t n = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const bool isClipped = bins[i] == static_cast<std::size_t>(kBins);
    if (!isClipped && pts[i].t < ColourTransfer::kFlameFraction) continue;
    const auto& h = isClipped ? clipped_ : hist_[bins[i]];
    sq += squaredDeviation(h[0], pts[i].r) + squaredDeviation(h[1], pts[i].g) + squaredDeviation(h[2], pts[i].b);
    n += isClipped ? clippedCount_ : count_[bins[i]];
  }
  if (pts.front().t > 0) pts.insert(pts.begin(), {0.0, pts.front().r, pts.front().g, pts.front().b});
  if (pts.back().t < 1) pts.push_back({1.0, pts.back().r, pts.back().g, pts.back().b});
  ColourTransfer t(std::move(pts));
  t.source = source;
  t.frames = frames_;
  t.flamePixels = flame;
  t.clippedPixels = clippedCount_;
  t.rmsErrorRgb = n > 0 ? std::sqrt(sq / static_cast<double>(n)) : 0.0;
  t.backgroundPixels = background_;
  return t;
}

}  // namespace flame::model
