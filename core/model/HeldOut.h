// HeldOut: the held-out test of §Quality — fit the model on the first part of a run, project the rest, and compare with
// plain PCA of the raw frames (the dynamic-textures appearance model) with as many parameters.
#pragma once

#include <cstddef>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "core/model/FlameModel.h"
#include "core/model/FrameConditioner.h"
#include "core/model/FrameStream.h"
#include "core/model/ModelOptions.h"
#include "core/model/Quality.h"

namespace flame::model {

/// Frames `first .. first + count − 1` of another stream (which must outlive it).
class RangeFrameStream : public FrameStream {
 public:
  RangeFrameStream(FrameStream& base, std::size_t first, std::size_t count)
      : base_(base), first_(first), count_(count) {}
  std::size_t size() const override { return count_; }
  int width() const override { return base_.width(); }
  int height() const override { return base_.height(); }
  int bitDepth() const override { return base_.bitDepth(); }
  std::string name() const override { return base_.name(); }
  Status read(std::size_t index, capture::Frame& out) override;

 private:
  FrameStream& base_;
  std::size_t first_, count_;
};

/// PCA of the unnormalised, conditioned frames: mean + the `components` leading principal images,
/// through the T × T Gram matrix. Holds the training frames while fitting (T × pixels floats, at
/// most kMaxBaselineBytes; more is refused with a message naming --holdout).
class FramePca {
 public:
  static Result<FramePca> fit(FrameStream& frames, const FrameConditioner& conditioner, int components);
  /// Projection onto the components and back: the best the baseline can do for this frame.
  cv::Mat reconstruct(const cv::Mat& conditioned) const;
  int components() const { return static_cast<int>(basis_.cols()); }

 private:
  int width_ = 0, height_ = 0;
  Eigen::VectorXf mean_;
  Eigen::MatrixXf basis_;  // pixels × components, orthonormal columns
};

/// The comparison: quality of the model and of the baseline on the held-out frames.
struct HeldOutComparison {
  std::size_t trainFrames = 0, testFrames = 0;
  int params = 0;  ///< parameters per frame of the model = components of the baseline
  QualitySummary model, pca;
  double gainDb() const { return model.mean.psnrFlame - pca.mean.psnrFlame; }
  nlohmann::json toJson() const;
  std::string table() const;
};

/// How many of T frames a held-out comparison fits on: T − ⌊holdout·T⌋. Fails (naming --holdout)
/// unless holdout ∈ (0, 0.9], at least one frame is held out and enough remain to fit both the
/// model and the baseline (paramCount + 1 frames).
Result<std::size_t> heldOutTrainFrames(std::size_t T, double holdout, const ModelOptions& options,
                                       const std::string& name);

/// The most memory the baseline may hold (its training frames as floats): 2 GiB.
inline constexpr std::size_t kMaxBaselineBytes = std::size_t{2} << 30;

/// Compares `model`, fitted on frames [0, train) of `frames`, with the baseline fitted on the same
/// frames, on the held-out frames [train, T): each is projected and rendered back.
Result<HeldOutComparison> compareHeldOut(FrameStream& frames, const FlameModel& model, std::size_t train,
                                         const FrameConditioner& conditioner);

/// Both steps: fits the model on the first frames (heldOutTrainFrames) and compares.
Result<HeldOutComparison> compareHeldOut(FrameStream& frames, const ModelOptions& options,
                                         const FrameConditioner& conditioner, double holdout,
                                         const FitProgress& progress = {});

}  // namespace flame::model
