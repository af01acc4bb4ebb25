// Colormap: built-in ramps, the LUT file parser, and the table lookup.
#include "core/synthesis/Colormap.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "capture/FileIo.h"

namespace flame::synthesis {

namespace {

// Black-body colour at temperature T (Kelvin), after Tanner Helland's fit of the CIE 1964 data;
// channels in [0, 255].
cv::Vec3d blackbody(double t) {
  t /= 100.0;
  double r, g, b;
  r = t <= 66 ? 255 : 329.698727446 * std::pow(t - 60, -0.1332047592);
  g = t <= 66 ? 99.4708025861 * std::log(t) - 161.1195681661 : 288.1221695283 * std::pow(t - 60, -0.0755148492);
  b = t >= 66 ? 255 : (t <= 19 ? 0 : 138.5177312231 * std::log(t - 10) - 305.0447927307);
  auto c = [](double v) { return std::clamp(v, 0.0, 255.0); };
  return {c(r), c(g), c(b)};
}

}  // namespace

Colormap Colormap::fromPoints(const std::vector<Point>& points, std::string name) {
  Colormap m;
  m.name_ = std::move(name);
  size_t seg = 0;
  for (int i = 0; i < kSize; ++i) {
    const double v = static_cast<double>(i) / (kSize - 1);
    while (seg + 2 < points.size() && v > points[seg + 1].pos) ++seg;
    const Point& a = points[seg];
    const Point& b = points[seg + 1];
    const double f = b.pos > a.pos ? std::clamp((v - a.pos) / (b.pos - a.pos), 0.0, 1.0) : 0.0;
    auto mix = [&](double x, double y) { return static_cast<uchar>(std::lround(x + (y - x) * f)); };
    m.table_[static_cast<size_t>(i)] = cv::Vec3b(mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b));
  }
  m.buildYuv();
  return m;
}

Colormap Colormap::fromTransfer(const model::ColourTransfer& transfer) {
  Colormap m;
  m.name_ = "learned";
  for (int i = 0; i < kSize; ++i) {
    const cv::Vec3d c = transfer.rgbAt(static_cast<double>(i) / (kSize - 1));
    auto u8 = [](double v) { return static_cast<uchar>(std::lround(std::clamp(v, 0.0, 255.0))); };
    m.table_[static_cast<size_t>(i)] = cv::Vec3b(u8(c[0]), u8(c[1]), u8(c[2]));
  }
  m.buildYuv();
  return m;
}

std::vector<std::string> Colormap::names() { return {"flame", "gray", "ice"}; }

Result<Colormap> Colormap::named(const std::string& name) {
  if (name == "gray") return fromPoints({{0, 0, 0, 0}, {1, 255, 255, 255}}, name);
  if (name == "ice")
    return fromPoints({{0, 0, 0, 0}, {0.4, 10, 30, 160}, {0.8, 90, 160, 255}, {1, 230, 245, 255}}, name);
  if (name == "flame") {
    // Glowing soot: colour of a black body from 800 K to 3000 K, brightness rising with intensity.
    std::vector<Point> pts;
    for (int i = 0; i <= 32; ++i) {
      const double v = i / 32.0;
      const cv::Vec3d c = blackbody(800.0 + 2200.0 * v);
      const double bright = std::pow(v, 0.7);
      const double peak = std::max({c[0], c[1], c[2], 1.0});
      pts.push_back({v, 255 * bright * c[0] / peak, 255 * bright * c[1] / peak, 255 * bright * c[2] / peak});
    }
    return fromPoints(pts, name);
  }
  std::string known;
  for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
  return fail("--colormap: unknown colour map '" + name + "' (" + known + ", or a LUT file)");
}

Result<Colormap> Colormap::fromSpec(const std::string& spec) {
  for (const auto& n : names())
    if (spec == n) return named(spec);
  // Neither a name nor an existing path: say which names exist. (Not opened to probe it: opening
  // a FIFO would wait for a writer.)
  std::error_code ec;
  if (!std::filesystem::exists(spec, ec)) return named(spec);
  return load(spec);
}

Result<Colormap> Colormap::load(const std::string& path) {
  auto text = capture::readBoundedFile(path, kMaxFileBytes);
  if (!text) return std::move(text).takeError();
  return parse(*text, path);
}

Result<Colormap> Colormap::parse(const std::string& text, const std::string& origin) {
  std::vector<Point> points;
  std::istringstream lines(text);
  std::string line;
  int lineNo = 0;
  while (std::getline(lines, line)) {
    ++lineNo;
    if (auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::string first;
    if (!(fields >> first)) continue;
    const std::string where = origin + ":" + std::to_string(lineNo);
    Point p{};
    std::istringstream all(line);
    std::string extra;
    if (!(all >> p.pos >> p.r >> p.g >> p.b) || (all >> extra))
      return fail(where + ": expected 'POSITION R G B' (four numbers)");
    if (!std::isfinite(p.pos) || p.pos < 0 || p.pos > 1) return fail(where + ": position must lie in [0, 1]");
    for (double c : {p.r, p.g, p.b})
      if (!std::isfinite(c) || c < 0 || c > 255) return fail(where + ": R, G and B must lie in [0, 255]");
    if (!points.empty() && p.pos <= points.back().pos) return fail(where + ": positions must increase");
    points.push_back(p);
    if (points.size() > 4096) return fail(where + ": more than 4096 control points");
  }
  if (points.size() < 2) return fail(origin + ": a colour map needs at least two control points");
  if (points.front().pos != 0.0 || points.back().pos != 1.0)
    return fail(origin + ": the first control point must be at 0 and the last at 1");
  return fromPoints(points, origin);
}

void Colormap::buildYuv() {
  // BT.601 in limited range (Y 16..235, U and V 16..240), what ffmpeg's swscale makes of untagged RGB.
  for (std::size_t i = 0; i < kSize; ++i) {
    const double r = table_[i][0], g = table_[i][1], b = table_[i][2];
    auto u8 = [](double v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0))); };
    y_[i] = u8(16 + 219.0 / 255 * (0.299 * r + 0.587 * g + 0.114 * b));
    u_[i] = u8(128 + 224.0 / 255 * (-0.168736 * r - 0.331264 * g + 0.5 * b));
    v_[i] = u8(128 + 224.0 / 255 * (0.5 * r - 0.418688 * g - 0.081312 * b));
  }
}

namespace {

/// The table index of every pixel of one row, as Colormap::apply() computes it.
template <typename T>
void rowIndices(const T* in, int cols, float off, float k, int* out) {
  for (int x = 0; x < cols; ++x) {
    const float v = (static_cast<float>(in[x]) - off) * k;
    out[x] = v <= 0.f || !(v == v) ? 0 : (v >= Colormap::kSize - 1 ? Colormap::kSize - 1 : static_cast<int>(v));
  }
}

}  // namespace

void Colormap::applyYuv420(const cv::Mat& intensity, double low, double high, cv::Mat& yuv) const {
  CV_Assert(intensity.type() == CV_32FC1 || intensity.type() == CV_16UC1);
  const int w = intensity.cols, h = intensity.rows;
  const int pw = w + w % 2, ph = h + h % 2;
  yuv.create(ph * 3 / 2, pw, CV_8UC1);
  CV_Assert(yuv.isContinuous());
  uint8_t* yPlane = yuv.ptr<uint8_t>();
  uint8_t* uPlane = yPlane + static_cast<std::size_t>(pw) * ph;
  uint8_t* vPlane = uPlane + static_cast<std::size_t>(pw / 2) * (ph / 2);
  const float k = high > low ? static_cast<float>((kSize - 1) / (high - low)) : 0.f;
  const float off = static_cast<float>(low);
  // Two rows of table indices; a padding pixel is -1 (black: Y 16, U and V 128).
  std::vector<int> index(static_cast<std::size_t>(2 * pw), -1);
  constexpr uint8_t kBlackY = 16, kBlackC = 128;
  for (int y0 = 0; y0 < ph; y0 += 2) {
    for (int r = 0; r < 2; ++r) {
      int* row = index.data() + r * pw;
      const int y = y0 + r;
      if (y >= h) {
        std::fill(row, row + pw, -1);
        continue;
      }
      if (intensity.type() == CV_32FC1)
        rowIndices(intensity.ptr<float>(y), w, off, k, row);
      else
        rowIndices(intensity.ptr<uint16_t>(y), w, off, k, row);
      for (int x = 0; x < w; ++x) yPlane[static_cast<std::size_t>(y) * pw + x] = y_[static_cast<std::size_t>(row[x])];
      if (w < pw) yPlane[static_cast<std::size_t>(y) * pw + w] = kBlackY;
    }
    if (y0 + 1 >= h) std::fill_n(yPlane + static_cast<std::size_t>(y0 + 1) * pw, pw, kBlackY);
    // Each chroma sample is the mean of its 2x2 pixels' (rounded).
    const int* a = index.data();
    const int* b = index.data() + pw;
    uint8_t* u = uPlane + static_cast<std::size_t>(y0 / 2) * (pw / 2);
    uint8_t* v = vPlane + static_cast<std::size_t>(y0 / 2) * (pw / 2);
    for (int x = 0; x < pw; x += 2) {
      int su = 0, sv = 0;
      for (int i : {a[x], a[x + 1], b[x], b[x + 1]}) {
        su += i < 0 ? kBlackC : u_[static_cast<std::size_t>(i)];
        sv += i < 0 ? kBlackC : v_[static_cast<std::size_t>(i)];
      }
      u[x / 2] = static_cast<uint8_t>((su + 2) >> 2);
      v[x / 2] = static_cast<uint8_t>((sv + 2) >> 2);
    }
  }
}

void Colormap::apply(const cv::Mat& intensity, double low, double high, cv::Mat& rgb) const {
  CV_Assert(intensity.type() == CV_32FC1 || intensity.type() == CV_16UC1);
  rgb.create(intensity.size(), CV_8UC3);
  const float k = high > low ? static_cast<float>((kSize - 1) / (high - low)) : 0.f;
  const float off = static_cast<float>(low);
  for (int y = 0; y < intensity.rows; ++y) {
    cv::Vec3b* out = rgb.ptr<cv::Vec3b>(y);
    if (intensity.type() == CV_32FC1) {
      const float* in = intensity.ptr<float>(y);
      for (int x = 0; x < intensity.cols; ++x) {
        float v = (in[x] - off) * k;
        int i = v <= 0.f || !(v == v) ? 0 : (v >= kSize - 1 ? kSize - 1 : static_cast<int>(v));
        out[x] = table_[static_cast<size_t>(i)];
      }
    } else {
      const uint16_t* in = intensity.ptr<uint16_t>(y);
      for (int x = 0; x < intensity.cols; ++x) {
        float v = (static_cast<float>(in[x]) - off) * k;
        int i = v <= 0.f ? 0 : (v >= kSize - 1 ? kSize - 1 : static_cast<int>(v));
        out[x] = table_[static_cast<size_t>(i)];
      }
    }
  }
}

}  // namespace flame::synthesis
