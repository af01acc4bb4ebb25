// ColourTransfer: intensity to RGB learned from a colour input's flame pixels, stored with the model (model.json
// "colour").
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "capture/Result.h"

namespace flame::model {

/// The paper's colour transfer function: a curve from normalised intensity t = I / full scale (I on
/// the dark-subtracted scale the model renders, full scale 2^bits − 1) to 8-bit RGB, as control
/// points (t strictly increasing from 0 to 1) with linear interpolation between them. Learned by
/// ColourTransferFit from pixels of a colour input paired with the intensities the fit saw.
class ColourTransfer {
 public:
  struct Point {
    double t = 0;                ///< normalised intensity in [0, 1]
    double r = 0, g = 0, b = 0;  ///< [0, 255]
  };
  /// At most this many control points are stored (and read back).
  static constexpr std::size_t kMaxPoints = 4096;

  ColourTransfer() = default;
  /// Points as given; check() tells whether they form a transfer.
  explicit ColourTransfer(std::vector<Point> points) : points_(std::move(points)) {}

  const std::vector<Point>& points() const { return points_; }
  /// RGB at normalised intensity t (clamped to [0, 1]).
  cv::Vec3d rgbAt(double t) const;

  // What it was learned from (provenance and the figures fit prints).
  std::string source;          ///< the colour input's path
  uint64_t frames = 0;         ///< frames it was fitted on
  uint64_t flamePixels = 0;    ///< pixels in the bins above kFlameFraction of full scale, and clipped ones
  uint64_t clippedPixels = 0;  ///< of those, pixels whose raw intensity was at the clip level
  /// Pixels left out because the fit subtracted more than ColourTransferFit::kMaxBackground there.
  uint64_t backgroundPixels = 0;
  /// RMS Euclidean RGB distance (0 … 441) on those pixels between the input's colour and the curve's.
  double rmsErrorRgb = 0;
  /// "" when valid, else what is wrong ("points[3].t: ..."): t from 0 to 1 strictly increasing,
  /// channels in [0, 255], at least two points.
  std::string check() const;

  /// {"points": [[t, r, g, b], ...], "source", "frames", "flame_pixels", "clipped_pixels", "background_pixels",
  /// "rms_error_rgb"}
  nlohmann::json toJson() const;
  /// The inverse of toJson(); errors are one line naming `file` and the field ("FILE: colour.points[3]: ...").
  static Result<ColourTransfer> fromJson(const nlohmann::json& j, const std::string& file);

  /// Flame pixels are those above this fraction of full scale (as the realism report counts them).
  static constexpr double kFlameFraction = 0.02;

 private:
  std::vector<Point> points_;
};

/// Learns a ColourTransfer from frames: each call pairs the conditioned intensities the model sees
/// with the same pixels of the colour input. The curve is the per-channel median RGB of the pixels
/// in each of kBins intensity bins (finer at low intensity: bin edges at (k / kBins)², so the faint
/// edge of the flame, where colour changes fastest, gets as many points as the core), robust to
/// noise and to a few odd pixels. Pixels whose raw value reached the clip level (2^bits − 1) are
/// kept out of the bins — their true intensity is unknown — and give the colour at t = 1 instead.
/// Pixels where the conditioning subtracted more than kMaxBackground of full scale (raw − intensity:
/// a lit scene, or the background estimate inside a flame that never leaves) are left out: their
/// colour is that of flame and background together.
class ColourTransferFit {
 public:
  static constexpr int kBins = 48;
  /// A bin with fewer pixels than this is left out (its neighbours are interpolated).
  static constexpr uint64_t kMinPixels = 12;
  static constexpr double kMaxBackground = 0.03;

  explicit ColourTransferFit(int bitDepth);
  /// `intensity` CV_32FC1 (dark-subtracted), `raw` CV_16UC1 (the same pixels before the dark, for
  /// the clip level), `bgr` CV_8UC3 (OpenCV's channel order), `mask` CV_8UC1 or empty (nonzero =
  /// counted); all the same size.
  void add(const cv::Mat& intensity, const cv::Mat& raw, const cv::Mat& bgr, const cv::Mat& mask = {});
  /// The learned transfer. Fails, naming `source`, when no colour can be learned: too few flame
  /// pixels, or grey ones (R = G = B within 3 levels in every bin: "no colour was learned").
  Result<ColourTransfer> finish(const std::string& source) const;

 private:
  int bin(double t) const;
  double full_;
  uint64_t frames_ = 0;
  // Per bin: three 256-level histograms (R, G, B), the pixel count and the sum of t.
  std::vector<std::array<std::array<uint64_t, 256>, 3>> hist_;
  std::vector<uint64_t> count_;
  std::vector<double> sumT_;
  std::array<std::array<uint64_t, 256>, 3> clipped_{};
  uint64_t clippedCount_ = 0;
  uint64_t flame_ = 0;
  uint64_t background_ = 0;
};

}  // namespace flame::model
