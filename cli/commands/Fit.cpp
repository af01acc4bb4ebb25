// flamectl fit: fits the 26-parameter flame model (§3) to a recording or a selection of it and writes NAME.flmodel/.
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "capture/Roi.h"
#include "cli/Command.h"
#include "cli/Output.h"
#include "core/model/FitSession.h"
#include "core/model/FlameModel.h"

namespace {

using namespace flame;
using namespace flame::model;

struct FitArgs {
  std::string in, selection, dark, roi, out;
  ModelOptions options;
  std::optional<double> holdout;  ///< --holdout, when given
  bool overwrite = false;
  bool json = false;
};

/// The model library names its fields; the command line names its flags.
std::string flagged(const std::string& message) {
  return cli::asFlag(message, {{"np", "np"},
                               {"nw", "nw"},
                               {"ne", "ne"},
                               {"refine", "refine"},
                               {"threads", "threads"},
                               {"roi", "roi"},
                               {"dark", "dark"},
                               {"holdout", "holdout"},
                               {"recording", "in"}});
}

int runFit(const FitArgs& a, const cli::GlobalOptions& g) {
  FitRequest request;
  request.input = {a.in, a.selection, a.dark, {}};
  request.options = a.options;
  request.holdout = a.holdout;
  request.out = a.out;
  request.overwrite = a.overwrite;
  if (Status s = request.check(); !s) return cli::reportError(flagged(s.error()), cli::kUsageError);
  if (!a.roi.empty()) {
    auto roi = capture::parseRoi(a.roi, "--roi");
    if (!roi) return cli::reportError(roi.error(), cli::kUsageError);
    request.input.roi = *roi;
  }
  if (int rc = cli::checkOutput("--out", a.out, capture::OutputKind::Model, a.overwrite, {a.in, a.selection, a.dark}))
    return rc;
  const FitSession session(request);
  std::unique_ptr<cli::Progress> bar;
  int stage = 0;
  auto fit = session.run([&](const StepProgress& p) {
    if (p.stage != stage) {
      if (bar) bar->finish();
      stage = p.stage;
      bar = std::make_unique<cli::Progress>("fit " + std::to_string(p.stage) + "/" + std::to_string(p.stages), p.total,
                                            g.quiet || a.json);
    }
    bar->update(p.done);
  });
  if (bar) bar->finish();
  if (!fit) {
    const std::string e = flagged(fit.error());
    // Options the data cannot satisfy (too few frames for --ne or --holdout) are usage errors.
    const bool usage = e.rfind("--holdout:", 0) == 0;
    return cli::reportError(e, usage ? cli::kUsageError : 1);
  }
  if (!fit->skippedNote.empty()) std::fprintf(stderr, "flamectl: warning: %s\n", fit->skippedNote.c_str());
  // A colour input whose colour could not be learned: said, and the model is saved without it.
  if (!fit->colourNote.empty() && !fit->model.colour())
    std::fprintf(stderr, "flamectl: warning: %s\n", fit->colourNote.c_str());
  const FlameModel* model = &fit->model;
  const std::size_t n = fit->frames;
  const std::optional<HeldOutComparison>& heldOut = fit->heldOut;
  const auto& o = model->options();
  double explained = 0;
  for (double e : model->explainedVariance()) explained += e;
  const auto& X = model->params();
  if (a.json) {
    nlohmann::json j = {{"model", a.out},
                        {"frames", n},
                        {"first_index", model->source().firstIndex},
                        {"last_index", model->source().lastIndex},
                        {"params", o.paramCount()},
                        {"explained_variance", explained},
                        {"refine", o.refine},
                        {"skipped_incomplete", fit->skippedIncomplete},
                        {"skipped_corrupt", fit->skippedCorrupt},
                        {"roi", model->source().roi.empty() ? std::string() : model->source().roi.toString()},
                        {"mask", model->source().mask},
                        {"background", model->source().background},
                        {"held_out", heldOut ? heldOut->toJson() : nlohmann::json(nullptr)},
                        {"colour", model->colour() ? model->colour()->toJson() : nlohmann::json(nullptr)}};
    std::cout << j.dump(2) << "\n";
  } else if (!g.quiet) {
    std::printf("fitted %zu frames (%llu..%llu) of %s%s\n", n,
                static_cast<unsigned long long>(model->source().firstIndex),
                static_cast<unsigned long long>(model->source().lastIndex), a.in.c_str(),
                a.selection.empty() ? "" : (" (selection " + a.selection + ")").c_str());
    if (!model->source().roi.empty())
      std::printf("  region %s%s\n", model->source().roi.toString().c_str(),
                  model->source().mask.empty() ? "" : (", mask " + model->source().mask).c_str());
    if (!model->source().background.empty()) std::printf("  %s\n", model->source().background.c_str());
    std::printf("  %d parameters: height, %d path, %d width, %d eigenflames (%.1f%% of the normalised variance)\n",
                o.paramCount(), o.np, o.nw, o.ne, 100.0 * explained);
    std::printf("  frame %dx%d, canonical grid %dx%d, working scale 1/%d, %s\n", model->width(), model->height(),
                o.gridWidth, o.gridHeight, model->workScale(),
                o.refine > 0 ? ("shapes refined (up to " + std::to_string(o.refine) + " iterations)").c_str()
                             : "shapes from the moments only");
    std::printf("  base (%.1f, %.1f), axis (%.3f, %.3f), height %.1f px mean (%.1f..%.1f)\n", model->pose().base.x,
                model->pose().base.y, model->pose().axis.x, model->pose().axis.y, X.col(0).mean(), X.col(0).minCoeff(),
                X.col(0).maxCoeff());
    if (model->colour()) std::printf("  %s\n", fit->colourNote.c_str());
    if (heldOut) std::printf("%s", heldOut->table().c_str());
    std::printf("  written to %s\n", a.out.c_str());
  }
  return 0;
}

const bool registered = cli::registerCommand(
    {"fit", "Fit the flame model (shape from moments, refined against each frame, + eigenflames) to a recording", 60,
     [](CLI::App& app, const cli::GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<FitArgs>();
       app.add_option("--in", a->in,
                      "Recording (.flrec, TIFF stack, image folder or video); from a colour video or image folder "
                      "the colour transfer is learned too (docs/synthesis.md)")
           ->required();
       app.add_option("--selection", a->selection,
                      "Selection file from flamectl curate: fit its selected run (without it: every frame frames.jsonl "
                      "marks complete)");
       app.add_option("--dark", a->dark,
                      "Master dark (.fldark) to subtract first (copied into the model as dark.fldark)");
       app.add_option("--roi", a->roi, "Crop x,y,w,h before fitting");
       app.add_option("--np", a->options.np, "Path samples")->capture_default_str();
       app.add_option("--nw", a->options.nw, "Width samples")->capture_default_str();
       app.add_option("--ne", a->options.ne, "Eigenflames")->capture_default_str();
       app.add_option("--grid", a->options.gridWidth, "Canonical grid width (height is twice it)")
           ->capture_default_str();
       app.add_option(
              "--refine", a->options.refine,
              "Refinement iterations per frame (analysis by synthesis); 0: shape from the moments only, as the paper")
           ->capture_default_str();
       app.add_option("--threads", a->options.threads, "Worker threads")->capture_default_str();
       app.add_option("--holdout", a->holdout,
                      "Fit on all but the last FRACTION of the frames and compare the model on them with PCA of the "
                      "raw frames (as many components as parameters)");
       app.add_flag("--json", a->json, "Print the summary as JSON");
       app.add_flag("--overwrite", a->overwrite, "Replace an existing model folder (anything else is refused)");
       app.add_option("--out", a->out, "Model folder to write (NAME.flmodel)")->required();
       return [a, &g] {
         a->options.gridHeight = 2 * a->options.gridWidth;
         return runFit(*a, g);
       };
     }});

}  // namespace
