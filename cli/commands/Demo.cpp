// flamectl demo: the whole pipeline out of the box — record the demo camera, dark, curate, fit, learn, synthesize, side
// by side.
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "capture/CaptureSource.h"
#include "cli/Command.h"
#include "cli/DataPath.h"
#include "cli/Output.h"
#include "cli/Subprocess.h"

namespace flame::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "flame-demo";
  std::string source;
  uint64_t frames = 300;
  uint64_t synthFrames = 400;
  uint64_t length = 100;
  std::string method = "em-kalman";
  bool fast = false;
  bool recordOnly = false;
};

/// The demo runs each step as a flamectl subcommand of this same binary, so that what it shows is
/// exactly what a user typing the commands gets; it stops at the first failing step.
int runDemo(const DemoArgs& a, const GlobalOptions& g) {
  if (a.frames == 0) return reportError("--frames: must be greater than 0", kUsageError);
  if (a.length == 0 || a.length > a.frames) return reportError("--length: must lie in 1..--frames", kUsageError);
  std::string source = a.source;
  if (source.empty()) {
    // The demo camera when this build has it (an in-process GigE Vision fake streaming the bundled
    // flame), else a replay of the same flame.
    for (const auto& d : capture::listDevices())
      if (d.backend == "fake") {
        source = d.uri;
        break;
      }
    if (source.empty()) source = "replay:" + bundledFixture("steady.flrec");
  }
  const std::string darkFrames = bundledFixture("dark.flrec");
  // Covering the demo camera's lens: the same in-process camera, streaming the bundled dark frames.
  const bool fakeCamera = source.rfind("fake:", 0) == 0;
  const std::string coveredCamera = source.substr(0, source.find('?')) + "?recording=" + darkFrames;
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) return reportError(a.out + ": cannot create folder: " + ec.message());
  const std::string d = a.out + "/";
  const std::string self = selfPath();

  struct Step {
    std::string title;
    std::vector<std::string> args;
  };
  std::vector<Step> steps = {
      {"record " + std::to_string(a.frames) + " frames from " + source,
       {"record", "--source", source, "--frames", std::to_string(a.frames), "--out", d + "capture.flrec",
        "--overwrite"}},
  };
  if (a.fast) steps.back().args.push_back("--fast");
  if (!a.recordOnly) {
    std::vector<Step> rest = {
        {"master dark: the same camera with the lens covered",
         {"dark", "--source", fakeCamera ? coveredCamera : "replay:" + darkFrames, "--frames", "32", "--method",
          "sigma-clip", "--out", d + "dark.fldark", "--overwrite"}},
        {"curate: reject multi-plume, empty, saturated frames; pick a clean run",
         {"curate", "--in", d + "capture.flrec", "--dark", d + "dark.fldark", "--length", std::to_string(a.length),
          "--out", d + "selection.json", "--overwrite"}},
        {"fit the 26-parameter flame model",
         {"fit", "--in", d + "capture.flrec", "--selection", d + "selection.json", "--dark", d + "dark.fldark", "--out",
          d + "flame.flmodel", "--overwrite"}},
        {"learn the dynamics (" + a.method + ")", {"learn", "--model", d + "flame.flmodel", "--method", a.method}},
        {"synthesize " + std::to_string(a.synthFrames) + " new frames",
         {"synth", "--model", d + "flame.flmodel", "--frames", std::to_string(a.synthFrames), "--out",
          d + "synthesized.mp4", "--overwrite"}},
        {"side-by-side video: input | reconstruction | synthesized",
         {"sidebyside", "--model", d + "flame.flmodel", "--in", d + "capture.flrec", "--selection",
          d + "selection.json", "--dark", d + "dark.fldark", "--out", d + "sidebyside.mp4", "--overwrite"}},
        {"realism report, with its plots",
         {"evaluate", "--model", d + "flame.flmodel", "--in", d + "capture.flrec", "--selection", d + "selection.json",
          "--dark", d + "dark.fldark", "--plots", d + "plots", "--overwrite", "--strict"}},
    };
    steps.insert(steps.end(), rest.begin(), rest.end());
  }
  const auto t0 = std::chrono::steady_clock::now();
  int index = 0;
  bool goalsMissed = false;
  for (const Step& s : steps) {
    ++index;
    if (!g.quiet) std::printf("\n[%d/%zu] %s\n$ flamectl", index, steps.size(), s.title.c_str());
    if (!g.quiet) {
      for (const auto& arg : s.args) std::printf(" %s", arg.c_str());
      std::printf("\n");
      std::fflush(stdout);
    }
    std::vector<std::string> argv{self};
    if (g.quiet) argv.push_back("--quiet");
    argv.insert(argv.end(), s.args.begin(), s.args.end());
    int rc = runInherited(argv);
    // The realism report ran but misses a goal: its warning lines are above; say so again at the end.
    if (rc == kGoalsMissed && s.args[0] == "evaluate") {
      goalsMissed = true;
      continue;
    }
    if (rc != 0)
      return reportError("demo: step " + std::to_string(index) + " (" + s.args[0] + ") failed with exit code " +
                         std::to_string(rc));
  }
  if (goalsMissed)
    std::fprintf(stderr,
                 "\ndemo: warning: the synthesized flame misses realism goals (the report's warning lines above)\n");
  if (!g.quiet) {
    std::printf("\ndemo: done in %.1f s%s; outputs in %s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                goalsMissed ? ", with realism goals missed" : "", a.out.c_str());
    for (const char* f : {"capture.flrec", "dark.fldark", "selection.json", "flame.flmodel", "synthesized.mp4",
                          "sidebyside.mp4", "plots"})
      if (fs::exists(d + f)) std::printf("  %s%s\n", d.c_str(), f);
  }
  return kOk;
}

const bool registered = registerCommand(
    {"demo", "Run the whole pipeline on the demo camera: record, dark, curate, fit, learn, synthesize", 5,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<DemoArgs>();
       app.add_option("--out", a->out, "Folder for the demo's outputs")->capture_default_str();
       app.add_option("--source", a->source, "Source instead of the demo camera (any --source URI)");
       app.add_option("--frames", a->frames, "Frames to record")->capture_default_str();
       app.add_option("--length", a->length, "Clean frames to select for fitting")->capture_default_str();
       app.add_option("--synth-frames", a->synthFrames, "Frames to synthesize")->capture_default_str();
       app.add_option("--method", a->method, "Learner: em-kalman, em-condensation or least-squares")
           ->capture_default_str();
       app.add_flag("--fast", a->fast, "Do not pace a replay at its recorded rate");
       app.add_flag("--record-only", a->recordOnly, "Stop after recording");
       return [a, &g] { return runDemo(*a, g); };
     }});

}  // namespace
}  // namespace flame::cli
