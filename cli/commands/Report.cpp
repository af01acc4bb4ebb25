// flamectl report: reconstructs every frame from the model and prints its fidelity (PSNR flame/frame, NCC); optionally
// writes the reconstructions.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/Command.h"
#include "cli/Output.h"
#include "core/model/FlameModel.h"
#include "core/model/ModelFile.h"
#include "core/model/Quality.h"
#include "core/model/ReportSession.h"

namespace {

using namespace flame;
using namespace flame::model;

struct ReportArgs {
  std::string model, in, selection, dark, reconOut;
  bool json = false;
  bool overwrite = false;
};

int runReport(const ReportArgs& a, const cli::GlobalOptions& g) {
  if (!a.reconOut.empty())
    if (int rc = cli::checkOutput("--recon-out", a.reconOut, capture::OutputKind::Recording, a.overwrite,
                                  {a.model, a.in, a.selection, a.dark}))
      return rc;
  auto model = ModelFile::load(a.model);
  if (!model) return cli::reportError(model.error());
  // The model remembers its ROI and dark: the frames are conditioned exactly as when fitted.
  ReportRequest request{{a.in, a.selection, a.dark, {}}, a.reconOut, a.overwrite};
  const ReportSession session(*model, a.model, request);
  std::unique_ptr<cli::Progress> progress;
  auto report = session.run([&](const StepProgress& p) {
    if (!progress) progress = std::make_unique<cli::Progress>("report", p.total, g.quiet || a.json);
    progress->update(p.done);
  });
  if (progress) progress->finish();
  if (!report) return cli::reportError(cli::asFlag(report.error(), {{"recording", "in"}, {"dark", "dark"}}));
  const QualitySummary& summary = report->summary;
  const std::size_t projected = report->projected;
  const std::size_t frames = report->frames;

  if (a.json) {
    nlohmann::json j = summary.toJson();
    j["model"] = a.model;
    j["recording"] = a.in;
    j["projected_frames"] = projected;
    j["fitted_frames"] = frames - projected;
    if (!a.reconOut.empty()) j["reconstruction"] = a.reconOut;
    std::cout << j.dump(2) << "\n";
  } else if (!g.quiet) {
    std::cout << a.model << " on " << a.in << " (" << frames - projected << " fitted, " << projected
              << " projected frames)\n"
              << summary.table();
    if (!a.reconOut.empty()) std::cout << "reconstructions written to " << a.reconOut << "\n";
  }
  return 0;
}

const bool registered = cli::registerCommand(
    {"report", "Reconstruct frames from a flame model and print its fidelity", 65,
     [](CLI::App& app, const cli::GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<ReportArgs>();
       app.add_option("--model", a->model, "Model folder (NAME.flmodel)")->required();
       app.add_option("--in", a->in, "Recording to reconstruct (the fitted one or one of the same geometry)")
           ->required();
       app.add_option("--selection", a->selection, "Only the selected run of a selection file");
       app.add_option("--dark", a->dark,
                      "Master dark (default: the model's own copy, dark.fldark, of the one it was fitted with)");
       app.add_option("--recon-out", a->reconOut, "Write the reconstructions as a .flrec recording");
       app.add_flag("--overwrite", a->overwrite,
                    "Replace an existing --recon-out recording (anything else is refused)");
       app.add_flag("--json", a->json, "Print the figures as JSON");
       return [a, &g] { return runReport(*a, g); };
     }});

}  // namespace
