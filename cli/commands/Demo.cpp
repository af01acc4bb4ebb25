// flamectl demo: the whole pipeline out of the box — record the demo camera, dark, curate, fit, learn, synthesize, side
// by side.
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "capture/CaptureSource.h"
#include "capture/FileIo.h"
#include "capture/Roi.h"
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
  std::string size = "512x512";
  uint64_t frames = 300;
  uint64_t synthFrames = 400;
  uint64_t length = 100;
  std::string method = "em-kalman";
  bool fast = false;
  bool recordOnly = false;
  bool sceneOnly = false;
  bool sizeGiven = false;
};

/// The demo camera's scene at a size: the fixture generator's steady candle (the bundled
/// steady.flrec, made larger) and the covered lens of the same sensor (dark.flrec's settings). A
/// made scene is a data folder (steady.flrec and dark.flrec) that FLAME_DATA_DIR can name, so that
/// the studio's demo camera streams it too (scripts/studio does this).
struct Scene {
  std::string flame, dark;  ///< recordings the demo camera streams
  bool generate = false;    ///< not there yet (or of another size): made by the first steps
};

constexpr uint64_t kSceneFrames = 200, kSceneDarkFrames = 32;
/// The demo camera's zoom on the candle, framed tightly as a lab would: the flame stands over four
/// fifths of the frame high, and now and then a puff leaves the top, which curation rejects as cut
/// off (at zoom 1, the bundled fixtures' framing, it stands 40 % high in a mostly black frame).
constexpr double kSceneZoom = 2.3;

/// True when `recording` is a fixture of `kind` of exactly the given size, frames and seed (a scene
/// an earlier demo made): the demo streams it again instead of simulating it anew.
bool sceneMatches(const std::string& recording, const std::string& kind, int w, int h, uint64_t frames, uint64_t seed,
                  double zoom) {
  auto text = capture::readBoundedFile(recording + "/fixture.json", 1 << 20);
  std::error_code ec;
  if (!text || !fs::exists(recording + "/recording.json", ec)) return false;
  auto j = nlohmann::json::parse(*text, nullptr, false);
  if (!j.is_object()) return false;
  try {
    return j.value("kind", "") == kind && j.value("width", 0) == w && j.value("height", 0) == h &&
           j.value("frames", uint64_t{0}) == frames && j.value("seed", uint64_t{0}) == seed &&
           j.value("zoom", 1.0) == zoom;
  } catch (const nlohmann::json::exception&) {
    return false;  // a value of another type: not a scene the demo made, so it is made again
  }
}

/// A JSON file an earlier step wrote, or null when it cannot be read (the summary says so).
nlohmann::json readJson(const std::string& path) {
  auto text = capture::readBoundedFile(path, 256u << 20);
  if (!text) return nullptr;
  auto j = nlohmann::json::parse(*text, nullptr, false);
  return j.is_discarded() ? nlohmann::json(nullptr) : j;
}

/// One line of the closing summary: a goal and whether it was met ("unknown" when its figure is missing).
struct Verdict {
  std::string text;
  int met;  ///< 1 met, 0 missed, -1 unknown
};

/// The summary lines one earlier step's file gives, or one "unknown" line naming the file when it
/// cannot be read or does not hold what that step writes (`read` throws on a value of another type).
void verdictsOf(const std::string& path, const std::string& what, std::vector<Verdict>& out,
                const std::function<void(nlohmann::json&, std::vector<Verdict>&)>& read) {
  nlohmann::json j = readJson(path);  // not const: a missing key reads as null, never undefined
  std::vector<Verdict> lines;
  try {
    if (j.is_object()) read(j, lines);
  } catch (const nlohmann::json::exception&) {
    lines.clear();
  }
  if (lines.empty()) lines.push_back({what + ": " + path + " cannot be read (or holds no figures)", -1});
  out.insert(out.end(), lines.begin(), lines.end());
}

/// The closing summary: the recording's rate and drops, the curation's run, every realism goal of
/// evaluate's report (its own words and verdicts, read from the report it wrote) and the demo's time.
std::vector<Verdict> demoVerdicts(const std::string& d, const DemoArgs& a, double seconds, bool recordOnly) {
  std::vector<Verdict> v;
  verdictsOf(d + "capture.flrec/recording.json", "recording", v, [&](nlohmann::json& rec, std::vector<Verdict>& out) {
    char line[512];
    const double fps = rec.value("fps", 0.0);
    const double measured = rec["fps_measured"].is_number() ? rec["fps_measured"].get<double>() : 0.0;
    const auto dropped = rec.value("frames_dropped", uint64_t{0});
    const auto written = rec.value("frames_written", uint64_t{0});
    std::snprintf(line, sizeof line, "recorded %llu of %llu frames, %llu dropped (goal: all, none dropped)",
                  static_cast<unsigned long long>(written), static_cast<unsigned long long>(a.frames),
                  static_cast<unsigned long long>(dropped));
    out.push_back({line, written == a.frames && dropped == 0 ? 1 : 0});
    if (a.fast) return;  // unpaced: the rate is the disk's, not a camera's
    if (measured > 0) {
      std::snprintf(line, sizeof line, "camera rate %.1f frames/s, requested %.1f (goal: within 5 %%)", measured, fps);
      out.push_back({line, std::abs(measured - fps) <= 0.05 * fps ? 1 : 0});
    } else {
      out.push_back({"camera rate: not measured (recording.json has no fps_measured)", -1});
    }
  });
  if (!recordOnly) {
    verdictsOf(d + "selection.json", "curation", v, [&](nlohmann::json& sel, std::vector<Verdict>& out) {
      if (!sel["frames"].is_array()) return;
      std::size_t rejected = 0;
      for (const auto& f : sel["frames"])
        if (!f.value("accepted", false)) ++rejected;
      nlohmann::json& chosen = sel["selected"];
      const bool run = chosen.is_object() && chosen["first_index"].is_number_unsigned() &&
                       chosen["last_index"].is_number_unsigned() &&
                       chosen["last_index"].get<uint64_t>() >= chosen["first_index"].get<uint64_t>();
      const uint64_t length =
          run ? chosen["last_index"].get<uint64_t>() - chosen["first_index"].get<uint64_t>() + 1 : 0;
      char line[512];
      std::snprintf(line, sizeof line, "curation: a clean run of %llu frames (goal %llu); %zu of %zu frames rejected",
                    static_cast<unsigned long long>(length), static_cast<unsigned long long>(a.length), rejected,
                    sel["frames"].size());
      out.push_back({line, length >= a.length ? 1 : 0});
    });
    verdictsOf(d + "realism.json", "realism", v, [&](nlohmann::json& report, std::vector<Verdict>& out) {
      if (!report["goal_details"].is_array()) return;
      for (const auto& g : report["goal_details"])
        out.push_back({"realism: " + g.value("description", g.value("key", "")), g.value("met", false) ? 1 : 0});
    });
  }
  char line[128];
  std::snprintf(line, sizeof line, "whole demo in %.1f s (goal under 60 s)", seconds);
  v.push_back({line, seconds < 60.0 ? 1 : 0});
  return v;
}

/// The demo runs each step as a flamectl subcommand of this same binary, so that what it shows is
/// exactly what a user typing the commands gets; it stops at the first failing step.
int runDemo(const DemoArgs& a, const GlobalOptions& g) {
  const auto t0 = std::chrono::steady_clock::now();
  if (a.frames == 0) return reportError("--frames: must be greater than 0", kUsageError);
  if (!a.recordOnly && !a.sceneOnly && (a.length == 0 || a.length > a.frames))
    return reportError("--length: must lie in 1..--frames (" + std::to_string(a.frames) + ")", kUsageError);
  auto size = capture::parseSize(a.size, "--size");
  if (!size) return reportError(size.error(), kUsageError);
  const auto [width, height] = *size;
  if (width < 32 || height < 32 || width > 2048 || height > 2048)
    return reportError("--size: " + a.size + " must lie within 32x32 .. 2048x2048 (the demo camera's sensor)",
                       kUsageError);
  if (a.sceneOnly && !a.source.empty())
    return reportError("--scene-only: makes the demo camera's scene; it cannot apply to --source " + a.source,
                       kUsageError);
  if (a.sceneOnly && width == 128 && height == 128)
    return reportError("--scene-only: at 128x128 the demo camera streams the bundled flame; there is no scene to make",
                       kUsageError);
  if (!a.source.empty() && a.sizeGiven)
    return reportError("--size: sets the demo camera's size; it cannot apply to --source " + a.source, kUsageError);
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) return reportError(a.out + ": cannot create folder: " + ec.message());
  const std::string d = a.out + "/";
  const std::string self = selfPath();

  // The demo camera (an in-process GigE Vision fake) streams the scene: at 128x128 the bundled
  // flame, else the same candle simulated at the size asked for, made once into OUT/scene.
  Scene scene{bundledFixture("steady.flrec"), bundledFixture("dark.flrec"), false};
  if (width != 128 || height != 128) {
    scene.flame = d + "scene/steady.flrec";
    scene.dark = d + "scene/dark.flrec";
    scene.generate = !sceneMatches(scene.flame, "steady", width, height, kSceneFrames, 1, kSceneZoom) ||
                     !sceneMatches(scene.dark, "dark", width, height, kSceneDarkFrames, 3, 1.0);
  }
  std::string source = a.source;
  bool fakeCamera = false;
  if (source.empty()) {
    for (const auto& dev : capture::listDevices())
      if (dev.backend == "fake") {
        source = dev.uri.substr(0, dev.uri.find('?')) + "?recording=" + scene.flame;
        fakeCamera = true;
        break;
      }
    if (source.empty()) source = "replay:" + scene.flame;  // a build without Aravis: a replay of the same flame
  } else {
    fakeCamera = source.rfind("fake:", 0) == 0;
    scene = {bundledFixture("steady.flrec"), bundledFixture("dark.flrec"), false};
  }
  // Covering the demo camera's lens: the same in-process camera, streaming the scene's dark frames.
  const std::string coveredCamera = source.substr(0, source.find('?')) + "?recording=" + scene.dark;

  struct Step {
    std::string title;
    std::vector<std::string> args;
  };
  std::vector<Step> steps;
  const std::string sizeText = std::to_string(width) + "x" + std::to_string(height);
  char zoomText[32];
  std::snprintf(zoomText, sizeof zoomText, "%g", kSceneZoom);
  if (scene.generate) {
    steps.push_back(
        {"the demo camera's scene: a candle simulated at " + sizeText + ", 12-bit (made once)",
         {"fixtures", "generate", "--kind", "steady", "--size", sizeText, "--frames", std::to_string(kSceneFrames),
          "--seed", "1", "--zoom", zoomText, "--out", scene.flame, "--overwrite"}});
    steps.push_back(
        {"the demo camera's lens covered: dark frames of the same sensor",
         {"fixtures", "generate", "--kind", "dark", "--size", sizeText, "--frames", std::to_string(kSceneDarkFrames),
          "--seed", "3", "--sensor-seed", "1", "--out", scene.dark, "--overwrite"}});
  }
  if (a.sceneOnly) {
    if (!scene.generate) {
      if (!g.quiet) std::printf("demo: the %s scene in %sscene is already made\n", sizeText.c_str(), d.c_str());
      return kOk;
    }
  }
  if (!a.sceneOnly)
    steps.push_back({"record " + std::to_string(a.frames) + " frames from " + source,
                     {"record", "--source", source, "--frames", std::to_string(a.frames), "--out", d + "capture.flrec",
                      "--overwrite"}});
  if (a.fast && !a.sceneOnly) steps.back().args.push_back("--fast");
  if (!a.recordOnly && !a.sceneOnly) {
    std::vector<Step> rest = {
        {"master dark: the same camera with the lens covered",
         {"dark", "--source", fakeCamera ? coveredCamera : "replay:" + scene.dark, "--frames",
          std::to_string(kSceneDarkFrames), "--method", "sigma-clip", "--out", d + "dark.fldark", "--overwrite"}},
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
          "--dark", d + "dark.fldark", "--plots", d + "plots", "--report", d + "realism.json", "--overwrite",
          "--strict"}},
    };
    steps.insert(steps.end(), rest.begin(), rest.end());
  }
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
    const auto stepStart = std::chrono::steady_clock::now();
    int rc = runInherited(argv);
    if (!g.quiet)
      std::printf("(step %d took %.1f s)\n", index,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - stepStart).count());
    // The realism report ran but misses a goal: its warning lines are above; the summary says it again.
    if (rc == kGoalsMissed && s.args[0] == "evaluate") {
      goalsMissed = true;
      continue;
    }
    if (rc != 0)
      return reportError("demo: step " + std::to_string(index) + " (" + s.args[0] + ") failed with exit code " +
                         std::to_string(rc));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (a.sceneOnly) {
    if (!g.quiet) std::printf("\ndemo: the %s scene made in %.1f s: %sscene\n", sizeText.c_str(), seconds, d.c_str());
    return kOk;
  }
  const auto verdicts = demoVerdicts(d, a, seconds, a.recordOnly);
  std::size_t missed = 0, unknown = 0;
  for (const auto& v : verdicts) {
    missed += v.met == 0;
    unknown += v.met < 0;
  }
  if (!g.quiet) {
    std::printf("\ndemo: summary, goal by goal\n");
    for (const auto& v : verdicts)
      std::printf("  %-7s %s\n", v.met > 0 ? "met" : v.met == 0 ? "MISSED" : "unknown", v.text.c_str());
    std::printf("\ndemo: done in %.1f s; %zu of %zu goals met; outputs in %s\n", seconds,
                verdicts.size() - missed - unknown, verdicts.size(), a.out.c_str());
    for (const char* f : {"capture.flrec", "dark.fldark", "selection.json", "flame.flmodel", "synthesized.mp4",
                          "sidebyside.mp4", "realism.json", "plots"})
      if (fs::exists(d + f)) std::printf("  %s%s\n", d.c_str(), f);
    std::fflush(stdout);
  }
  if (missed > 0 || goalsMissed)
    std::fprintf(stderr, "demo: warning: %zu goal%s missed (the summary above)\n", missed, missed == 1 ? "" : "s");
  return kOk;
}

const bool registered = registerCommand(
    {"demo", "Run the whole pipeline on the demo camera: record, dark, curate, fit, learn, synthesize", 5,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<DemoArgs>();
       app.add_option("--out", a->out, "Folder for the demo's outputs")->capture_default_str();
       app.add_option("--source", a->source, "Source instead of the demo camera (any --source URI)");
       auto* sizeOption =
           app.add_option("--size", a->size,
                          "The demo camera's size WxH (128x128 streams the bundled flame; other sizes simulate the "
                          "same candle once into OUT/scene)")
               ->capture_default_str();
       app.add_option("--frames", a->frames, "Frames to record")->capture_default_str();
       app.add_option("--length", a->length, "Clean frames to select for fitting")->capture_default_str();
       app.add_option("--synth-frames", a->synthFrames, "Frames to synthesize")->capture_default_str();
       app.add_option("--method", a->method, "Learner: em-kalman, em-condensation or least-squares")
           ->capture_default_str();
       app.add_flag("--fast", a->fast, "Do not pace a replay at its recorded rate");
       app.add_flag("--record-only", a->recordOnly, "Stop after recording");
       app.add_flag("--scene-only", a->sceneOnly,
                    "Only make the demo camera's scene (OUT/scene: steady.flrec and dark.flrec, a data folder for "
                    "FLAME_DATA_DIR)");
       return [a, sizeOption, &g] {
         a->sizeGiven = sizeOption->count() > 0;
         return runDemo(*a, g);
       };
     }});

}  // namespace
}  // namespace flame::cli
