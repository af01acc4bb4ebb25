// ReportSession: the report step — reconstruct a recording's frames with a model, measure them, optionally write the
// reconstructions.
#pragma once

#include <atomic>
#include <cstddef>
#include <string>

#include "capture/Result.h"
#include "core/model/FlameModel.h"
#include "core/model/ModelInput.h"
#include "core/model/Quality.h"
#include "core/model/StepProgress.h"

namespace flame::model {

struct ReportRequest {
  /// The frames to reconstruct. The model's ROI always applies; an empty dark means the model's.
  InputSpec input;
  std::string reconOut;    ///< write the reconstructions as a .flrec recording, or ""
  bool overwrite = false;  ///< replace an existing recording there (never anything else, never an input)
};

struct ReportResult {
  QualitySummary summary;
  std::size_t frames = 0;
  std::size_t projected = 0;  ///< frames the model was not fitted on (projected); the rest keep their fitted x
};

/// flamectl report's controller (and the studio's, through the same Reconstructor). On the
/// recording the model was fitted on (same file and start time) the fitted frames keep their x;
/// every other frame is projected. One stage; cancel stops between frames, removing a partial
/// reconstruction recording.
class ReportSession {
 public:
  /// `modelPath` names the model in messages and in the reconstruction's recording.json.
  ReportSession(const FlameModel& model, std::string modelPath, ReportRequest request);

  Result<ReportResult> run(const StepCallback& progress = {}, const std::atomic<bool>* cancel = nullptr) const;

  /// The input as the model was fitted: its ROI, and its dark unless the request names one (the
  /// model's dark.fldark, through ModelSource::pathOf: a dark model.json places outside the model
  /// folder is refused, naming model.json and source.dark, unless the request names one).
  static Result<InputSpec> inputFor(const FlameModel& model, InputSpec input);
  /// True when `input` (opened) is the recording the model was fitted on: the same start time and
  /// name (a .flrec), or the same file. The model's own path is never opened and never resolved
  /// against the current folder, so the answer does not depend on where report runs.
  static bool isFittedRecording(const FlameModel& model, const ModelInput& input);

 private:
  const FlameModel& model_;
  std::string modelPath_;
  ReportRequest request_;
};

}  // namespace flame::model
