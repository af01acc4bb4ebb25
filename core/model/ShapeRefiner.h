// ShapeRefiner: analysis by synthesis — refines the moment-based shape and the eigenflame coefficients of one frame so
// that the rendered model matches the frame in the least-squares sense.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/model/ModelOptions.h"
#include "core/model/ShapeEstimator.h"

namespace flame::model {

/// The moments of §3.1 give a shape that is right on average but not the one that best explains
/// the frame with the model's own eigenflames. ShapeRefiner starts from it and runs damped
/// Gauss–Newton (Levenberg–Marquardt) on all of x against the working image: the residual is
/// work − render(x), the Jacobian is exact for the eigenflame coefficients (rendering is linear
/// in them) and by forward differences for height, path and width. A step is taken only when it
/// lowers the error, so the result is never worse than the start. See docs/flame-model.md,
/// "Refinement". Thread-safe (const); holds references to the model's images, which must outlive it.
class ShapeRefiner {
 public:
  ShapeRefiner(const ModelOptions& options, const SequencePose& pose, int scale, double intensityScale,
               const cv::Mat& mean, const std::vector<cv::Mat>& eigenflames);

  /// Refines x (1 + Np + Nw shape entries in frame pixels, then Ne coefficients) in place for the
  /// working image `work` (the conditioned frame downsampled by `scale`), with at most
  /// `options.refine` iterations. Returns the final sum of squared errors over the region refined.
  double refine(const cv::Mat& work, Eigen::VectorXd& x) const;

 private:
  /// Renders x's shape with the canonical image `canon` into `out`, an image of frame pixels
  /// downsampled by `scale` whose pixel (0, 0) is pixel `origin` of the whole downsampled frame.
  void renderWork(const Eigen::VectorXd& x, const cv::Mat& canon, double intensity, int scale, cv::Point origin,
                  cv::Mat& out) const;
  /// Keeps x a valid shape: height and widths above their floors.
  void clampShape(Eigen::VectorXd& x) const;

  ModelOptions o_;
  SequencePose pose_;
  int scale_;
  double intensity_;
  const cv::Mat& mean_;
  const std::vector<cv::Mat>& eigen_;
};

}  // namespace flame::model
