// ShapeWarp: the normalisation transform of §3.1 (frame → canonical grid) and its inverse used for rendering.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "core/model/ModelOptions.h"
#include "core/model/ShapeEstimator.h"

namespace flame::model {

/// The warp for one shape: the path and width splines evaluated along the canonical rows.
/// Canonical row r has relative height t_r = t_max − r·(t_max − t_min)/(H−1) (tip up), column c
/// has lateral coordinate u_c = −u_max + c·2u_max/(W−1) in units of the local width. A canonical
/// pixel (r, c) sits at  base + t_r·h·axis + (path(t_r) + u_c·width(t_r))·normal  in the frame.
class ShapeWarp {
 public:
  ShapeWarp(const ModelOptions& options, const SequencePose& pose, const FlameShape& shape, int scale);

  /// Samples a working image (conditioned frame downsampled by `scale`) onto the canonical grid.
  void normalise(const cv::Mat& work, cv::Mat& canonical) const;
  /// The inverse: draws `canonical`·intensity into `out` (preallocated CV_32FC1 or CV_16UC1 of the
  /// frame geometry; 16-bit output is rounded and clamped to [0, maxValue]). Pixels outside the
  /// grid's footprint become 0.
  void render(const cv::Mat& canonical, double intensity, cv::Mat& out, double maxValue) const;

 private:
  template <typename T>
  void renderRows(const cv::Mat& padded, double intensity, cv::Mat& out, double maxValue, cv::Rect box) const;

  ModelOptions o_;
  SequencePose pose_;
  double height_;
  int scale_;
  // Path and 1/width along the axis, kLutPerRow entries per canonical row.
  std::vector<float> lutPath_, lutInvWidth_;
  std::vector<double> rowPath_, rowWidth_;
};

}  // namespace flame::model
