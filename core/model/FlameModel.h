// FlameModel: the generic flame model of §3 — fit(frames) → model + parameters X, project(frame) → x, render(x) →
// image.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "capture/Frame.h"
#include "capture/Result.h"
#include "capture/Roi.h"
#include "core/learning/ArProcess.h"
#include "core/model/ColourTransfer.h"
#include "core/model/FrameConditioner.h"
#include "core/model/FrameStream.h"
#include "core/model/ModelOptions.h"
#include "core/model/ShapeEstimator.h"

namespace flame::model {

/// Where the fitted frames came from (stored in model.json "source").
struct ModelSource {
  std::string recording;        ///< path of the recording, as given to the fit (provenance: never opened from a file)
  std::string recordingStart;   ///< its start time (identifies it beside the path), or ""
  std::string recordingSource;  ///< its recording.json source, "BACKEND DEVICE_ID SERIAL" (identifies it too), or ""
  std::string selection;        ///< the selection file, or ""
  uint64_t firstIndex = 0;      ///< frame indices of the recording that were fitted
  uint64_t lastIndex = 0;
  std::string dark;        ///< the dark calibration subtracted before fitting, or "" (saved as dark.fldark)
  std::string darkOrigin;  ///< where that dark was when the model was fitted (provenance), or ""
  capture::Roi roi;        ///< crop applied before fitting (empty: whole frame)
  std::string mask;        ///< the selection's mask applied before fitting, or "" (saved as mask.png)
  /// Without a dark: the background estimated from the recording and subtracted instead
  /// (curation::BackgroundModel::description), or "".
  std::string background;
  double fps = 0.0;  ///< the recording's frame rate (0: unknown); model.json "fps"
  /// The model.json these paths were read from, or "" for a model fitted in this process, whose
  /// paths are the user's own (as given, relative to the current folder).
  std::string file;

  /// `key` ("recording", "selection", "dark" or "mask") as a path to open: the user's own path for a model
  /// fitted in this process; for a loaded model resolved against its folder, and refused (one line
  /// naming model.json and source.KEY, and `option`) when it leads outside it
  /// (capture::pathInFile). "" when the model names none.
  Result<std::string> pathOf(const std::string& key, const std::string& option) const;
};

/// Called after each frame of each pass: pass 1 = moments, 2 = shape and normalisation, and with
/// refinement (ModelOptions::refine > 0) 3 = refined normalisation, 4 = refined parameters; done
/// of total. FlameModel::fitPasses tells how many passes a fit makes.
using FitProgress = std::function<void(int pass, std::size_t done, std::size_t total)>;

/// The 26-parameter model. x = [height, path_0..Np−1, width_0..Nw−1, eigen_0..Ne−1]; the pose
/// that x does not hold (base, axis, intensity scale, frame geometry) is fixed per sequence and
/// stored with the model, so render(x) alone gives an image. See docs/flame-model.md.
class FlameModel {
 public:
  FlameModel() = default;

  /// Fits a model to every frame of `frames` after `conditioner` (ROI, dark). Two streamed passes:
  /// moments and pose, then shape and normalisation; PCA runs on the normalised images only.
  /// Errors name the stream and frame; too few frames names --ne.
  static Result<FlameModel> fit(FrameStream& frames, const ModelOptions& options,
                                const FrameConditioner& conditioner = {}, const FitProgress& progress = {});

  /// Passes over the frames that fit() makes with these options (2, or 4 with refinement).
  static int fitPasses(const ModelOptions& options) { return options.refine > 0 ? 4 : 2; }

  /// x for one conditioned frame (CV_32F, the model's geometry), with the model's pose.
  Result<Eigen::VectorXd> project(const cv::Mat& conditioned) const;
  /// The frame for x on the dark-subtracted scale (CV_32FC1, the model's geometry).
  cv::Mat render(const Eigen::VectorXd& x) const;
  /// The same into a preallocated CV_32FC1 or CV_16UC1 image (16-bit: rounded, clamped to the bit depth).
  void render(const Eigen::VectorXd& x, cv::Mat& out) const;
  /// The normalised image for the eigen part of x: mean + Σ e_i · eigenflame_i.
  void canonical(const Eigen::VectorXd& x, cv::Mat& out) const;
  FlameShape shapeOf(const Eigen::VectorXd& x) const;

  const ModelOptions& options() const { return options_; }
  int paramCount() const { return options_.paramCount(); }
  int width() const { return width_; }
  int height() const { return height_; }
  int bitDepth() const { return bitDepth_; }
  int workScale() const { return workScale_; }
  const SequencePose& pose() const { return pose_; }
  /// Canonical values are frame values divided by this (the sequence's mean peak).
  double intensityScale() const { return intensityScale_; }
  const cv::Mat& mean() const { return mean_; }
  const std::vector<cv::Mat>& eigenflames() const { return eigenflames_; }
  const std::vector<double>& eigenvalues() const { return eigenvalues_; }
  /// Fraction of the normalised images' variance each eigenflame explains.
  const std::vector<double>& explainedVariance() const { return explained_; }
  /// T × paramCount(): one row x per fitted frame.
  const Eigen::MatrixXd& params() const { return params_; }
  const std::vector<uint64_t>& frameIds() const { return frameIds_; }
  ModelSource& source() { return source_; }
  const ModelSource& source() const { return source_; }
  /// The learned process (LearnSession fills it); empty until then. ModelFile saves it in
  /// model.json "dynamics" and loads it back, validated.
  std::optional<learning::ArProcess>& dynamics() { return dynamics_; }
  const std::optional<learning::ArProcess>& dynamics() const { return dynamics_; }
  /// The colour transfer learned from a colour input (FitSession, when the input is colour), or
  /// empty. ModelFile saves it in model.json "colour" and loads it back, validated.
  std::optional<ColourTransfer>& colour() { return colour_; }
  const std::optional<ColourTransfer>& colour() const { return colour_; }
  /// Column names of params.csv after frame_id: height, path_0.., width_0.., eigen_0..
  std::vector<std::string> paramNames() const;

  /// The appearance and pose of (1 − w)·a + w·b, for interpolating between two learned flames.
  /// Needs equal Np, Nw, Ne, frame and grid geometry and bit depth (the error names what differs).
  /// Eigenflames are signed arbitrarily by PCA, so b's eigenflame i is negated where it points
  /// away from a's; `flipped[i]` is −1 there (the caller flips b's dynamics the same way), else 1.
  /// Parameters and frame ids are a's; dynamics are left to the caller.
  static Result<FlameModel> blendAppearance(const FlameModel& a, const FlameModel& b, double w,
                                            std::vector<int>* flipped);

 private:
  friend class ModelFile;

  /// PCA of the normalised images D (one column per frame; centred in place): mean, eigenflames,
  /// eigenvalues, and every frame's coefficients by projection.
  Status computeEigenflames(Eigen::MatrixXf& D, const std::string& name);
  /// x of one working image with its moments: shape from the moments, coefficients by projection,
  /// then the refinement (options.refine iterations). fit() and project() both use it.
  Eigen::VectorXd paramsOf(const cv::Mat& work, const FrameMoments& mo) const;

  ModelOptions options_;
  int width_ = 0, height_ = 0, bitDepth_ = 12, workScale_ = 1;
  SequencePose pose_;
  double intensityScale_ = 1.0;
  cv::Mat mean_;
  std::vector<cv::Mat> eigenflames_;
  std::vector<double> eigenvalues_, explained_;
  Eigen::MatrixXd params_;
  std::vector<uint64_t> frameIds_;
  ModelSource source_;
  std::optional<learning::ArProcess> dynamics_;
  std::optional<ColourTransfer> colour_;
};

}  // namespace flame::model
