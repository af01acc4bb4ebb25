// ShapeEstimator: the deformation parameters of §3.1 — moments up to order 3, the sequence pose, height, path and width
// per slice.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "core/model/ModelOptions.h"

namespace flame::model {

/// Moments of one frame, in the coordinates of the conditioned (full-resolution) frame.
struct FrameMoments {
  double mass = 0.0;                 ///< m00 of the thresholded image
  double peak = 0.0;                 ///< brightest pixel of the working image
  cv::Point2d centroid;              ///< (m10, m01) / m00
  double cxx = 0, cxy = 0, cyy = 0;  ///< second-order central moments / m00 (pixels²)
  cv::Point2d axis;                  ///< unit main axis, pointing from the base to the tip (3rd moment)
  double sigmaAxis = 0.0;            ///< standard deviation along the main axis (pixels)
  /// Share of the thresholded light on the outermost column or row: left, right, top, bottom.
  double border[4] = {0, 0, 0, 0};
  cv::Size size;  ///< the frame's geometry (full resolution, a multiple of the scale)
};

/// The part of the pose that is fixed for a whole sequence, so that render(x) alone gives an
/// image: the base point and the main axis (tip direction). The per-frame tilt and lateral sway
/// are carried by the path samples, the per-frame extent by the height.
struct SequencePose {
  cv::Point2d base;
  cv::Point2d axis{0.0, -1.0};
  /// Unit normal to the right of the axis (x for an upright flame).
  cv::Point2d normal() const { return {-axis.y, axis.x}; }
};

/// Shape parameters of one frame: the first 1 + Np + Nw entries of x.
struct FlameShape {
  double height = 0.0;        ///< pixels from the base to the tip, along the axis
  std::vector<double> path;   ///< Np lateral offsets of the slice centres from the axis (pixels)
  std::vector<double> width;  ///< Nw slice widths (pixels): 2·√3 · lateral standard deviation
};

/// sqrt(12): the extent of a uniform distribution in units of its standard deviation. Height from
/// the axial, width from the lateral second moment both use it (docs/flame-model.md §Shape).
inline constexpr double kExtentPerSigma = 3.4641016151377544;

class ShapeEstimator {
 public:
  explicit ShapeEstimator(const ModelOptions& options) : options_(options) {}

  /// Moments of a working image (the conditioned frame downsampled by `scale`). Fails for a black
  /// frame; `fullScale` is the largest pixel value. Borders are checked by checkBorders.
  Result<FrameMoments> moments(const cv::Mat& work, int scale, double fullScale) const;
  /// Refuses a frame whose flame lies on a border (more than edgeTolerance of its light) other
  /// than the one the sequence's base rests on (the burner may be at or below it).
  Status checkBorders(const FrameMoments& m, const SequencePose& pose) const;
  /// The sequence pose: mean tip direction and mean base (base_i = centroid_i − √3·σ_i·axis_i).
  static SequencePose pose(const std::vector<FrameMoments>& frames);
  /// Height, path and width of one frame relative to the sequence pose.
  FlameShape shape(const cv::Mat& work, int scale, const FrameMoments& m, const SequencePose& pose) const;

  /// The working image with the flame's fragments set to 0: connected parts of the image above
  /// threshold·peak that hold less than fragmentShare of its light. `flame` shares `work`'s
  /// pixels when nothing is left out.
  void flameOnly(const cv::Mat& work, double peak, cv::Mat& flame) const;

  /// Relative heights of n equidistant samples over the slices [0, span): span·(j + ½) / n
  /// (span = ModelOptions::sliceSpan; t = 1 is the moment height).
  static std::vector<double> sampleHeights(int n, double span);
  /// The smallest width the warp accepts, so that a thin tip never divides by zero.
  static double minWidth(double height, int scale);

 private:
  ModelOptions options_;
};

/// Shrinks a conditioned frame by an integer factor with area averaging (the working image).
void downsample(const cv::Mat& conditioned, int scale, cv::Mat& work);

}  // namespace flame::model
