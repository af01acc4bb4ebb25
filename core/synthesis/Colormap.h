// Colormap: the intensity-to-RGB transfer function — a black-body flame ramp, gray, or a LUT file.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "core/model/ColourTransfer.h"

namespace flame::synthesis {

/// A 4096-entry table from normalised intensity [0, 1] to 8-bit RGB. The LUT file format
/// (docs/synthesis.md): text, one control point per line `POSITION R G B` with POSITION in [0, 1]
/// strictly increasing and R, G, B in [0, 255]; at least two points, the first at 0 and the last
/// at 1; `#` starts a comment; values between points are interpolated linearly.
class Colormap {
 public:
  static constexpr int kSize = 4096;
  /// A LUT file is refused above this size (and when it is not a regular file).
  static constexpr std::size_t kMaxFileBytes = std::size_t{1} << 20;

  /// "flame" (black-body-like, the default), "gray", "ice" (a blue gas flame).
  static Result<Colormap> named(const std::string& name);
  /// A name from named(), else a LUT file path.
  static Result<Colormap> fromSpec(const std::string& nameOrPath);
  static Result<Colormap> load(const std::string& path);
  /// Parses LUT text; `origin` names the file in errors ("FILE:LINE: …").
  static Result<Colormap> parse(const std::string& text, const std::string& origin);
  static std::vector<std::string> names();
  /// The table of a learned transfer (entry i at normalised intensity i / (kSize − 1)), named "learned".
  static Colormap fromTransfer(const model::ColourTransfer& transfer);

  /// Maps a CV_32FC1 or CV_16UC1 image to CV_8UC3 (RGB order): value / fullScale → [0, 1].
  void apply(const cv::Mat& intensity, double fullScale, cv::Mat& rgb) const { apply(intensity, 0.0, fullScale, rgb); }
  /// The same through a display range: `low` → the table's first entry, `high` and above → its last.
  void apply(const cv::Mat& intensity, double low, double high, cv::Mat& rgb) const;
  /// The same mapping straight to the planar YUV 4:2:0 that H.264 stores (I420: the Y plane, then
  /// U, then V, each plane's rows packed), in ffmpeg's default for RGB: BT.601, limited range. An
  /// odd width or height gets a black column on the right or a black row at the bottom, as
  /// VideoEncoder pads RGB. `yuv` becomes CV_8UC1 of paddedHeight × 3 / 2 rows by paddedWidth: what
  /// ffmpeg reads as -pix_fmt yuv420p, so it converts nothing (docs/performance.md: half of its CPU).
  void applyYuv420(const cv::Mat& intensity, double low, double high, cv::Mat& yuv) const;
  const std::array<cv::Vec3b, kSize>& table() const { return table_; }
  const std::string& name() const { return name_; }

 private:
  struct Point {
    double pos;
    double r, g, b;
  };
  static Colormap fromPoints(const std::vector<Point>& points, std::string name);
  /// Fills y_, u_, v_ from table_ (every constructor ends with it).
  void buildYuv();
  std::array<cv::Vec3b, kSize> table_{};
  std::array<uint8_t, kSize> y_{}, u_{}, v_{};
  std::string name_;
};

}  // namespace flame::synthesis
