// flamectl fit: fits the 26-parameter flame model (§3) to a recording or a selection of it and writes NAME.flmodel/.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "capture/Roi.h"
#include "cli/Command.h"
#include "cli/Output.h"
#include "core/model/FlameModel.h"
#include "core/model/ModelFile.h"
#include "core/model/ModelInput.h"

namespace {

using namespace flame;
using namespace flame::model;

struct FitArgs {
  std::string in, selection, dark, roi, out;
  ModelOptions options;
  bool overwrite = false;
};

int runFit(const FitArgs& a, const cli::GlobalOptions& g) {
  if (Status s = a.options.check(); !s) return cli::reportError(s.error(), cli::kUsageError);
  InputSpec spec{a.in, a.selection, a.dark, {}};
  if (!a.roi.empty()) {
    auto roi = capture::parseRoi(a.roi, "--roi");
    if (!roi) return cli::reportError(roi.error(), cli::kUsageError);
    spec.roi = *roi;
  }
  auto input = ModelInput::open(spec);
  if (!input) return cli::reportError(input.error());
  const std::size_t n = input->stream->size();
  cli::Progress progress("fit", 2 * n, g.quiet);
  auto model = FlameModel::fit(*input->stream, a.options, input->conditioner,
                               [&](int pass, std::size_t done, std::size_t) { progress.update((pass - 1) * n + done); });
  progress.finish();
  if (!model) return cli::reportError(model.error());
  model->source() = input->source;
  if (Status s = ModelFile::save(*model, a.out, a.overwrite); !s) return cli::reportError(s.error());
  if (!g.quiet) {
    const auto& o = model->options();
    double explained = 0;
    for (double e : model->explainedVariance()) explained += e;
    const auto& X = model->params();
    std::printf("fitted %zu frames (%llu..%llu) of %s%s\n", n, static_cast<unsigned long long>(input->source.firstIndex),
                static_cast<unsigned long long>(input->source.lastIndex), a.in.c_str(),
                a.selection.empty() ? "" : (" (selection " + a.selection + ")").c_str());
    std::printf("  %d parameters: height, %d path, %d width, %d eigenflames (%.1f%% of the normalised variance)\n",
                o.paramCount(), o.np, o.nw, o.ne, 100.0 * explained);
    std::printf("  frame %dx%d, canonical grid %dx%d, working scale 1/%d\n", model->width(), model->height(), o.gridWidth,
                o.gridHeight, model->workScale());
    std::printf("  base (%.1f, %.1f), axis (%.3f, %.3f), height %.1f px mean (%.1f..%.1f)\n", model->pose().base.x,
                model->pose().base.y, model->pose().axis.x, model->pose().axis.y, X.col(0).mean(), X.col(0).minCoeff(),
                X.col(0).maxCoeff());
    std::printf("  written to %s\n", a.out.c_str());
  }
  return 0;
}

const bool registered = cli::registerCommand(
    {"fit", "Fit the flame model (shape from moments + eigenflames) to a recording", 60,
     [](CLI::App& app, const cli::GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<FitArgs>();
       app.add_option("--in", a->in, "Recording (.flrec, TIFF stack, image folder or video)")->required();
       app.add_option("--selection", a->selection, "Selection file from flamectl curate: fit its selected run");
       app.add_option("--dark", a->dark, "Master dark (.fldark) to subtract first");
       app.add_option("--roi", a->roi, "Crop x,y,w,h before fitting");
       app.add_option("--np", a->options.np, "Path samples")->capture_default_str();
       app.add_option("--nw", a->options.nw, "Width samples")->capture_default_str();
       app.add_option("--ne", a->options.ne, "Eigenflames")->capture_default_str();
       app.add_option("--grid", a->options.gridWidth, "Canonical grid width (height is twice it)")->capture_default_str();
       app.add_option("--threads", a->options.threads, "Worker threads")->capture_default_str();
       app.add_flag("--overwrite", a->overwrite, "Replace an existing model folder");
       app.add_option("--out", a->out, "Model folder to write (NAME.flmodel)")->required();
       return [a, &g] {
         a->options.gridHeight = 2 * a->options.gridWidth;
         return runFit(*a, g);
       };
     }});

}  // namespace
