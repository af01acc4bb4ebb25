// FitSession: the fit step flamectl fit and the studio's Fit page both run — inputs, fit, quality, held-out comparison,
// save.
#pragma once

#include <atomic>
#include <cstddef>
#include <optional>
#include <string>

#include "capture/Result.h"
#include "core/model/FlameModel.h"
#include "core/model/HeldOut.h"
#include "core/model/ModelInput.h"
#include "core/model/ModelOptions.h"
#include "core/model/Quality.h"
#include "core/model/StepProgress.h"

namespace flame::model {

/// Everything a fit needs, the same in both front ends.
struct FitRequest {
  InputSpec input;  ///< recording, selection, dark (hot pixels repaired, camera checked), ROI
  ModelOptions options;
  std::optional<double> holdout;  ///< fit on all but this fraction at the end; compare them with PCA
  bool measureQuality = false;    ///< also reconstruct every fitted frame and measure it
  std::string out;                ///< NAME.flmodel to save, or "" to keep the model in memory only
  bool overwrite = false;         ///< replace an existing model folder (never anything else, never an input)

  /// The options' check (messages name the field: "np: ...").
  Status check() const { return options.check(); }
};

struct FitResult {
  FlameModel model;        ///< with its source: recording, start time, selection, range, dark, ROI, fps
  std::size_t frames = 0;  ///< fitted
  std::optional<HeldOutComparison> heldOut;
  std::optional<QualitySummary> quality;  ///< of the fitted frames, with measureQuality
  /// Without a selection, frames of a recording whose frames.jsonl status is not complete are left
  /// out of the fit: how many, by status, and one line saying so ("" when none was).
  std::size_t skippedIncomplete = 0, skippedCorrupt = 0;
  std::string skippedNote;
  /// The colour transfer: for a colour input (a colour video or image folder) one line saying what
  /// was learned and its error, stored as model.colour(); for one whose frames are grey, or too
  /// dark to learn from, "no colour was learned: …" and no transfer; "" for a grey recording.
  std::string colourNote;
};

/// COLMAP's controller for the fit: flamectl runs it on its own thread, the studio on a worker
/// (without a selection it fits only the recording's whole frames: FitResult::skippedNote)
/// with the callback feeding its progress bar. Stages: the fit's passes
/// (FlameModel::fitPasses), then one for the quality and one for the held-out comparison when
/// asked. A colour input is read once more, at most kColourFrames of the fitted frames evenly
/// spaced, to learn the colour transfer (ColourTransferFit). Cancel stops between frames with an error ending in
/// "cancelled"; nothing is saved then.
class FitSession {
 public:
  /// The fitted frames, at most, the colour transfer is learned on.
  static constexpr std::size_t kColourFrames = 64;

  explicit FitSession(FitRequest request) : request_(std::move(request)) {}

  /// How many stages run() reports.
  int stages() const;
  Result<FitResult> run(const StepCallback& progress = {}, const std::atomic<bool>* cancel = nullptr) const;

  const FitRequest& request() const { return request_; }

 private:
  FitRequest request_;
};

}  // namespace flame::model
