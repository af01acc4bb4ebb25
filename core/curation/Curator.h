// Curator: curates a whole recording offline — analysis, verdicts, clean runs and the chosen run.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "capture/Result.h"
#include "core/curation/CurationOptions.h"
#include "core/curation/Selection.h"
#include "core/curation/Verdict.h"

namespace flame::curation {

/// What to curate and how; flamectl curate and the studio fill it from their options.
struct CurateRequest {
  std::string recording;  ///< NAME.flrec
  std::string dark;       ///< .fldark to subtract, or "" to estimate the background from each frame
  std::string roi;        ///< "x,y,w,h", or ""
  std::string mask;       ///< mask image (nonzero = analysed), or ""
  /// Without a dark: estimate the recording's static background (BackgroundModel) and use it as
  /// the dark; false: estimate one background level from each frame alone.
  bool estimateBackground = true;
  CurationOptions options;
  std::optional<std::size_t> first;  ///< user override of the selected run (page indices)
  std::optional<std::size_t> last;

  /// Options and the combination of fields (not both roi and mask; last needs first).
  Status check() const;
};

/// The controller behind `flamectl curate` and the studio's curation view.
class Curator {
 public:
  /// Called with (frames done, frames total) on the calling thread.
  using Progress = std::function<void(uint64_t, uint64_t)>;

  /// Analyses and judges every frame and lists the clean runs; `selected` is left unset (0-0).
  /// Fails for a missing or empty recording, a bad dark, ROI or mask (each message names it).
  static Result<Selection> analyze(const CurateRequest& request, const Progress& progress = {});
  /// Chooses the run (or validates the user's --first/--last) and stores it in `selection`.
  /// Fails when no frame shows a flame, or when no clean run is long enough; the message then ends
  /// with advice() and `selection` keeps every verdict (hasSelected false), to be saved anyway.
  static Status select(Selection& selection, const CurateRequest& request);
  /// What to try when nothing could be selected, from the reasons that rejected the most frames.
  static std::string advice(const Selection& selection, const CurateRequest& request);
  /// analyze() then select().
  static Result<Selection> run(const CurateRequest& request, const Progress& progress = {});

  /// Builds the selection's frames and runs from per-frame results (offline or from an
  /// AnalysisConsumer); `selected` is left unset.
  static Selection fromResults(const RecordingIdentity& recording, const CurationOptions& options,
                               const std::vector<FrameResult>& results);
};

}  // namespace flame::curation
