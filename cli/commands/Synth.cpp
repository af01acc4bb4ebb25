// flamectl synth / sidebyside / evaluate: new flames from a learned model, the comparison video, and the realism
// report.
#include <algorithm>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "capture/FileIo.h"
#include "capture/Roi.h"
#include "cli/Command.h"
#include "cli/Output.h"
#include "core/model/ModelFile.h"
#include "core/synthesis/FlameBlend.h"
#include "core/synthesis/FrameOutput.h"
#include "core/synthesis/SynthesisSession.h"

namespace flame::cli {
namespace {

/// --display's help, shared by synth and sidebyside.
constexpr const char* kDisplayHelp =
    "How intensities map to the colour map: auto (the fitted flame's robust peak at full scale, as the "
    "studio shows it; absolute with the learned colour, which was fitted on absolute intensities), absolute "
    "(0 to the full 2^bits - 1), or MIN,MAX in digital numbers; recorded in the MP4's comment tag or the PNG "
    "folder's display.json. A .flrec keeps the raw 16-bit values";

struct SynthArgs {
  std::string model, wind, blend, display = "auto";
  synthesis::SynthJob job;
};

struct InputArgs {
  std::string model, recording, selection, dark, roi, out, colormap, display = "auto", plots, report;
  uint64_t frames = 0, seed = 1;
  bool json = false, overwrite = false, strict = false;
  std::string preset = "ultrafast";
};

Result<model::FlameModel> loadModel(const std::string& path) { return model::ModelFile::load(path); }

/// The file a --colormap names, or "" for the learned colour or a built-in colour map.
std::string colormapFile(const std::string& spec) { return synthesis::colourSpecIsFile(spec) ? spec : std::string(); }

/// A --colormap that names a map or a LUT file is checked before anything is read ("" and
/// "learned" are the model's, checked once it is loaded).
Status checkColormap(const std::string& spec) {
  if (spec.empty() || spec == "learned") return {};
  if (auto cm = synthesis::Colormap::fromSpec(spec); !cm) return Error{cm.error()};
  return {};
}

/// --colormap's help, shared by synth and sidebyside.
constexpr const char* kColormapHelp =
    "learned (the colour transfer the model learned from a colour input), flame, gray, ice, or a LUT file "
    "(docs/synthesis.md). Default: learned when the model has one, else flame";

/// A LUT file's error, naming the option (a built-in name's error names it already).
std::string colormapError(const std::string& e) { return e.rfind("--colormap", 0) == 0 ? e : "--colormap: " + e; }

Result<model::InputSpec> inputSpec(const InputArgs& a) {
  model::InputSpec spec;
  spec.recording = a.recording;
  spec.selection = a.selection;
  spec.dark = a.dark;
  if (!a.roi.empty()) {
    auto roi = capture::parseRoi(a.roi, "--roi");
    if (!roi) return std::move(roi).takeError();
    spec.roi = *roi;
  }
  return spec;
}

int runSynth(SynthArgs& a, const GlobalOptions& g) {
  if (!a.wind.empty()) {
    if (Status st = synthesis::parseWind(a.wind, a.job.manipulation); !st) return reportError(st.error(), kUsageError);
  }
  auto display = synthesis::DisplayMapping::parse(a.display);
  if (!display) return reportError(display.error(), kUsageError);
  a.job.display = *display;
  if (Status st = a.job.check(); !st) return reportError(st.error(), kUsageError);
  if (Status cm = checkColormap(a.job.colormap); !cm) return reportError(colormapError(cm.error()), kUsageError);
  std::string otherPath;
  double weight = 0;
  if (!a.blend.empty()) {
    if (Status st = synthesis::parseBlend(a.blend, otherPath, weight); !st) return reportError(st.error(), kUsageError);
  }
  // The output policy, before anything is read: no output over an input, --overwrite only over
  // an output of the kind written.
  const std::vector<std::string> inputs = {a.model, otherPath, colormapFile(a.job.colormap)};
  if (int rc =
          checkOutput("--out", a.job.out, synthesis::FrameOutput::outputKindOf(a.job.out), a.job.overwrite, inputs))
    return rc;
  if (!a.job.paramsOut.empty())
    if (int rc = checkOutput("--params-out", a.job.paramsOut, capture::OutputKind::CsvFile, a.job.overwrite, inputs))
      return rc;
  if (!otherPath.empty()) a.job.inputs.push_back(otherPath);
  auto m = loadModel(a.model);
  if (!m) return reportError(m.error());
  if (!a.blend.empty()) {
    auto other = loadModel(otherPath);
    if (!other) return reportError(other.error());
    auto blended = synthesis::blendFlames(*m, a.model, *other, otherPath, weight);
    if (!blended) return reportError(blended.error());
    m = std::move(blended);
  }
  Progress progress("synthesizing", a.job.frames, g.quiet);
  Status st = synthesis::synthesize(*m, a.model, a.job, [&](uint64_t d, uint64_t) { progress.update(d); });
  progress.finish();
  if (!st) return reportError(st.error());
  if (!g.quiet)
    std::printf("synthesized %llu frames of %dx%d into %s (seed %llu)\n", static_cast<unsigned long long>(a.job.frames),
                m->width(), m->height(), a.job.out.c_str(), static_cast<unsigned long long>(a.job.seed));
  return kOk;
}

int runSideBySide(const InputArgs& a, const GlobalOptions& g) {
  auto display = synthesis::DisplayMapping::parse(a.display);
  if (!display) return reportError(display.error(), kUsageError);
  if (Status cm = checkColormap(a.colormap); !cm) return reportError(colormapError(cm.error()), kUsageError);
  auto spec = inputSpec(a);
  if (!spec) return reportError(spec.error(), kUsageError);
  if (int rc = checkOutput("--out", a.out, synthesis::FrameOutput::outputKindOf(a.out), a.overwrite,
                           {a.model, a.recording, a.selection, a.dark, colormapFile(a.colormap)}))
    return rc;
  auto m = loadModel(a.model);
  if (!m) return reportError(m.error());
  synthesis::SideBySideJob job;
  job.input = *spec;
  job.out = a.out;
  job.seed = a.seed;
  job.frames = a.frames;
  job.colormap = a.colormap;
  job.display = *display;
  job.overwrite = a.overwrite;
  job.preset = a.preset;
  Progress progress("side by side", a.frames, g.quiet);
  Status st = synthesis::sideBySide(*m, a.model, job, [&](uint64_t d, uint64_t) { progress.update(d); });
  progress.finish();
  if (!st) return reportError(st.error());
  if (!g.quiet) std::printf("wrote %s: input | reconstruction | synthesized\n", a.out.c_str());
  return kOk;
}

int runEvaluate(const InputArgs& a, const GlobalOptions& g) {
  auto spec = inputSpec(a);
  if (!spec) return reportError(spec.error(), kUsageError);
  if (!a.plots.empty())
    if (int rc = checkOutput("--plots", a.plots, capture::OutputKind::PlotFolder, a.overwrite,
                             {a.model, a.recording, a.selection, a.dark}))
      return rc;
  if (!a.report.empty())
    if (int rc = checkOutput("--report", a.report, capture::OutputKind::JsonFile, a.overwrite,
                             {a.model, a.recording, a.selection, a.dark, a.plots}))
      return rc;
  auto m = loadModel(a.model);
  if (!m) return reportError(m.error());
  synthesis::EvaluateJob job;
  job.input = *spec;
  job.frames = a.frames;
  job.seed = a.seed;
  job.plots = a.plots;
  job.overwrite = a.overwrite;
  Progress progress("evaluating", 0, g.quiet);
  auto r = synthesis::evaluate(*m, a.model, job, [&](uint64_t d, uint64_t) { progress.update(d); });
  progress.finish();
  if (!r) return reportError(r.error());
  if (!a.report.empty())
    if (Status st = capture::writeFileAtomic(a.report, r->toJson().dump(2) + "\n"); !st)
      return reportError("--report: " + st.error());
  if (a.json)
    std::printf("%s\n", r->toJson().dump(2).c_str());
  else
    std::printf("%s", r->table().c_str());
  if (!a.plots.empty() && !a.json && !g.quiet)
    std::printf("plots written to %s: spectra, std ratio, total light, EM log-likelihood, contact sheet\n",
                a.plots.c_str());
  std::fflush(stdout);
  const auto warnings = r->warnings();
  for (const auto& w : warnings) std::fprintf(stderr, "%s\n", w.c_str());
  return a.strict && !warnings.empty() ? kGoalsMissed : kOk;
}

void addInputOptions(CLI::App& app, InputArgs& a) {
  app.add_option("--model", a.model, "Flame model NAME.flmodel with learned dynamics")->required();
  app.add_option("--in", a.recording, "Recording to compare with (as fitted)")->required();
  app.add_option("--selection", a.selection, "Selection SEL.json (its chosen run)");
  app.add_option("--dark", a.dark, "Dark calibration NAME.fldark");
  app.add_option("--roi", a.roi, "Region x,y,w,h as when fitting");
  app.add_option("--seed", a.seed, "Seed of the synthesized flame")->capture_default_str();
}

const bool synthRegistered = registerCommand(
    {"synth", "Synthesize a new flame of any length from a learned model", 80,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<SynthArgs>();
       auto& j = a->job;
       app.add_option("--model", a->model, "Flame model NAME.flmodel with learned dynamics")->required();
       app.add_option("--frames", j.frames, "Frames to synthesize")->required();
       app.add_option("--out", j.out, "OUT.mp4 (H.264), OUT.flrec (16-bit recording) or a folder of PNGs")->required();
       app.add_option("--seed", j.seed, "Seed: the same seed gives the same flame")->capture_default_str();
       app.add_option("--params-out", j.paramsOut, "CSV of the synthesized parameters (columns as params.csv)");
       app.add_option("--wind", a->wind,
                      "Wind STRENGTH[,DIRECTION_DEGREES]: tip offset in flame heights; 0° blows right");
       app.add_option("--height-scale", j.manipulation.heightScale, "Multiply the height")->capture_default_str();
       app.add_option("--width-scale", j.manipulation.widthScale, "Multiply the widths")->capture_default_str();
       app.add_option("--intensity-scale", j.manipulation.intensityScale, "Multiply the brightness")
           ->capture_default_str();
       app.add_option("--scale", j.manipulation.scale, "Multiply the whole flame's size")->capture_default_str();
       app.add_option("--colormap", j.colormap, kColormapHelp);
       app.add_option("--display", a->display, kDisplayHelp)->capture_default_str();
       app.add_option("--blend", a->blend, "Blend with OTHER.flmodel:W (weight W in [0, 1])");
       app.add_option("--fps", j.fps, "Frame rate of the output (default: the model's)");
       app.add_option("--preset", j.preset,
                      "x264 preset for MP4 (ultrafast: the least CPU a frame; docs/performance.md)")
           ->capture_default_str();
       app.add_flag("--overwrite", j.overwrite,
                    "Replace existing outputs of the kind written (a video, a recording, a PNG folder, a CSV file); "
                    "anything else is refused");
       return [a, &g] { return runSynth(*a, g); };
     }});

const bool sbsRegistered = registerCommand(
    {"sidebyside", "Video of input | fitted reconstruction | synthesized flame", 85,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<InputArgs>();
       addInputOptions(app, *a);
       app.add_option("--out", a->out, "OUT.mp4 or a folder of PNGs")->required();
       app.add_option("--frames", a->frames, "At most this many frames (default: every input frame)");
       app.add_option("--colormap", a->colormap, kColormapHelp);
       app.add_option("--display", a->display, kDisplayHelp)->capture_default_str();
       app.add_option("--preset", a->preset,
                      "x264 preset for MP4 (ultrafast: the least CPU a frame; docs/performance.md)")
           ->capture_default_str();
       app.add_flag("--overwrite", a->overwrite, "Replace an existing video or PNG folder (anything else is refused)");
       return [a, &g] { return runSideBySide(*a, g); };
     }});

const bool evalRegistered = registerCommand(
    {"evaluate", "Realism report: synthesized against fitted flames", 90,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<InputArgs>();
       addInputOptions(app, *a);
       app.add_option("--frames", a->frames, "Synthesized frames to compare (default max(16 x fitted, 2000))");
       app.add_flag("--json", a->json, "Print JSON");
       app.add_option("--plots", a->plots,
                      "Folder for PNG plots: spectra.png, std_ratio.png, total_light.png, em_log_likelihood.png, "
                      "contact_sheet.png (docs/synthesis.md)");
       app.add_option("--report", a->report, "Also write the report as JSON to this file (as --json prints it)");
       app.add_flag("--overwrite", a->overwrite,
                    "Replace an existing --plots folder (one holding PNGs only) or --report file (one holding JSON)");
       app.add_flag("--strict", a->strict,
                    "Exit with code 3 when a realism goal is missed (a warning line each, always)");
       return [a, &g] { return runEvaluate(*a, g); };
     }});

}  // namespace
}  // namespace flame::cli
