// ModelInput: opens what fit and report read — a recording, optionally a selection's run of it, a dark and an ROI.
#pragma once

#include <memory>
#include <string>

#include "capture/RecordingInfo.h"
#include "capture/Roi.h"
#include "core/model/FlameModel.h"
#include "core/model/FrameConditioner.h"
#include "core/model/SequenceFrameStream.h"

namespace flame::model {

/// What the user named on the command line or chose in the studio: the same four inputs for fit,
/// report, side-by-side and evaluation.
struct InputSpec {
  std::string recording;  ///< --in: a .flrec, TIFF stack, image folder or video
  std::string selection;  ///< --selection SEL.json (needs a .flrec), or ""
  std::string dark;       ///< --dark CAL.fldark, or ""
  capture::Roi roi;       ///< --roi, empty for the whole frame (or the selection's ROI or mask when it has one)
  /// Without a dark, subtract the recording's static background (curation::BackgroundModel);
  /// false: fit the frames as they are.
  bool estimateBackground = true;
  /// A mask image (nonzero = the flame's region) to apply when no selection brings one: a model's
  /// mask.png for report and side-by-side. Its bounding box is the ROI unless `roi` is given.
  std::string mask;
};

/// The opened input: frames, their conditioning and the provenance a model records.
struct ModelInput {
  std::unique_ptr<SequenceFrameStream> stream;
  FrameConditioner conditioner;
  ModelSource source;
  /// recording.json of a .flrec input (default-constructed for other inputs).
  capture::RecordingInfo recordingInfo;
  bool isRecording = false;

  /// Opens and cross-checks everything: a selection made for another recording, a dark of another
  /// camera or geometry, or an ROI outside the frame is refused with one line naming the file or option.
  static Result<ModelInput> open(const InputSpec& spec);
};

}  // namespace flame::model
