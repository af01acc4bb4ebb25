// SynthesisSession: the jobs flamectl and the studio share — synthesize to an output, side-by-side video, realism
// evaluation.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "capture/Result.h"
#include "core/model/FlameModel.h"
#include "core/model/ModelInput.h"
#include "core/synthesis/Colormap.h"
#include "core/synthesis/DisplayMapping.h"
#include "core/synthesis/Manipulation.h"
#include "core/synthesis/RealismReport.h"

namespace flame::synthesis {

using Progress = std::function<void(uint64_t done, uint64_t total)>;

struct SynthJob {
  uint64_t frames = 400;
  uint64_t seed = 1;
  std::string out;        ///< OUT.mp4 | OUT.flrec | DIR
  std::string paramsOut;  ///< CSV of the synthesized (manipulated) parameters, or ""
  Manipulation manipulation;
  std::string colormap;  ///< exportColour()'s spec: "" = the model's learned colour, else flame
  /// How MP4 and PNG frames map intensities (resolved by displayFor(); auto is absolute with the
  /// learned colour); a .flrec keeps the raw values, and refuses any mapping but auto.
  DisplayMapping display;
  double fps = 0;          ///< 0: the model's
  bool overwrite = false;  ///< replace existing outputs of the same kind (never anything else, never an input)
  std::string preset = "ultrafast";
  /// Files the job reads besides the model (a blended model): no output may be written over them.
  std::vector<std::string> inputs;
  Status check() const;
};

/// The range an export of `model` maps through: auto stretches to the robust peak (stretchRange)
/// of up to 16 of the model's fitted frames, rendered, evenly spaced — the flame as fitted, so a
/// manipulation (--intensity-scale) still shows. The studio's live preview uses the same range.
DisplayMapping displayFor(const model::FlameModel& model, const DisplayMapping& requested);

/// The colour an export maps through, from `spec`: "" — the model's learned colour transfer
/// (model.colour()) when it has one, else the flame map; "learned" — the model's, refused naming
/// `modelPath` when it has none; anything else — Colormap::fromSpec (a named map or a LUT file).
/// The learned colour was fitted on absolute intensities (I / full scale), so an `auto` display
/// range is absolute with it: `display` is set so (MIN,MAX stays as given).
Result<Colormap> exportColour(const model::FlameModel& model, const std::string& modelPath, const std::string& spec,
                              DisplayMapping* display = nullptr);
/// Whether `spec` names a file (a LUT), not the learned colour or a built-in map.
bool colourSpecIsFile(const std::string& spec);

/// Synthesizes job.frames frames of `model` (which must hold learned dynamics) into job.out.
/// `modelPath` names the model in errors. Nothing is left at job.out on failure. The outputs are
/// checked first (capture::checkReplaceable): neither is the model, a LUT file or job.inputs, and
/// an existing one is replaced, with overwrite, only when it is of the kind written.
Status synthesize(const model::FlameModel& model, const std::string& modelPath, const SynthJob& job,
                  const Progress& progress = {}, const std::atomic<bool>* cancel = nullptr);

struct SideBySideJob {
  model::InputSpec input;  ///< the recording (with selection, dark, ROI as when fitting)
  std::string out;         ///< OUT.mp4 or DIR
  uint64_t seed = 1;
  uint64_t frames = 0;        ///< 0: every input frame
  std::string colormap;       ///< exportColour()'s spec, for all three panels
  DisplayMapping display;     ///< one range for all three panels (resolved by displayFor())
  Manipulation manipulation;  ///< applied to the synthesized panel
  bool overwrite = false;     ///< replace an existing video or PNG folder (never anything else, never an input)
  std::string preset = "ultrafast";
  std::vector<std::string> inputs;  ///< more files the job reads, never written over
};

/// Writes a video whose every frame is input | fitted reconstruction | synthesized, each panel the
/// model's geometry under a title strip (SideBySideCanvas: titles, frame number, the
/// reconstruction's PSNR), at the model's rate, as many frames as the input has (or job.frames).
/// `cancel` set stops it with an error "cancelled" and nothing left under job.out.
Status sideBySide(const model::FlameModel& model, const std::string& modelPath, const SideBySideJob& job,
                  const Progress& progress = {}, const std::atomic<bool>* cancel = nullptr);

struct EvaluateJob {
  model::InputSpec input;
  /// A folder for the report's PNG plots (synthesis::kPlotFiles; written through DIR.partial and a
  /// rename), or "". An existing one is replaced, with overwrite, only when it holds PNGs only.
  std::string plots;
  bool overwrite = false;
  std::string colormap = "flame";  ///< the contact sheet's
  uint64_t frames = 0;  ///< synthesized frames to compare; 0: max(16 × fitted, 2000) — a long synthesized run keeps its
                        ///< spectrum estimate from adding noise to the comparison
  uint64_t seed = 1;
};

struct EvaluationSeries;

/// The realism report of synthesized against fitted flames (and the input's frames), and its
/// plots when job.plots names a folder. With `series`, also what the plots draw (Plots.h), for a
/// front end that draws them itself (the studio's Preview page): the same data the PNGs show.
Result<RealismReport> evaluate(const model::FlameModel& model, const std::string& modelPath, const EvaluateJob& job,
                               const Progress& progress = {}, EvaluationSeries* series = nullptr);

}  // namespace flame::synthesis
