// flamectl curate: judge every frame of a recording, list its clean runs and write the selection file.
#include <cstdio>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "capture/Roi.h"
#include "cli/Command.h"
#include "cli/Output.h"
#include "core/curation/Curator.h"

namespace flame::cli {
namespace {

struct CurateArgs {
  curation::CurateRequest request;
  std::string out;
  long long first = -1;
  long long last = -1;
  bool keepCutOff = false;
  bool keepSmoke = false;
  bool perFrame = false;
  bool json = false;
  bool overwrite = false;
};

std::string runText(const curation::FrameRun& r) {
  return std::to_string(r.first) + "-" + std::to_string(r.last) + " (" + std::to_string(r.length()) + ")";
}

int runCurate(CurateArgs& a, const GlobalOptions& g) {
  curation::CurateRequest& r = a.request;
  if (a.first < -1 || a.last < -1) return reportError("--first/--last: frame indices are ≥ 0", kUsageError);
  if (a.first >= 0) r.first = static_cast<std::size_t>(a.first);
  if (a.last >= 0) r.last = static_cast<std::size_t>(a.last);
  r.options.rejectCutOff = !a.keepCutOff;
  r.options.rejectSmoke = !a.keepSmoke;
  r.estimateBackground = !a.perFrame;
  if (Status st = r.check(); !st) return reportError(st.error(), kUsageError);
  if (!r.roi.empty())
    if (auto roi = capture::parseRoi(r.roi, "--roi"); !roi) return reportError(roi.error(), kUsageError);
  if (int rc = checkOutput("--out", a.out, capture::OutputKind::JsonFile, a.overwrite, {r.recording, r.dark, r.mask}))
    return rc;

  std::optional<Progress> progress;  // made on the first callback, when the frame count is known
  auto analysed = curation::Curator::analyze(r, [&](uint64_t done, uint64_t total) {
    if (!progress) progress.emplace("curating", total, g.quiet || a.json);
    progress->update(done);
  });
  if (progress) progress->finish();
  if (!analysed) return reportError(analysed.error());
  curation::Selection& s = *analysed;
  Status chosen = curation::Curator::select(s, r);

  const std::size_t accepted = s.acceptedCount();
  if (a.json) {
    nlohmann::json j;
    j["recording"] = s.recording.path;
    j["frames"] = s.frames.size();
    j["accepted"] = accepted;
    j["rejected"] = s.frames.size() - accepted;
    for (curation::Reason reason : curation::kAllReasons)
      j["rejected_by"][std::string(curation::toString(reason))] = s.rejectedBy(reason);
    j["background"] = s.background.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.background);
    j["saturation"] = {{"frame_fraction", s.saturation.frameFraction()},
                       {"pixel_fraction", s.saturation.pixelFraction},
                       {"median_fraction", s.saturation.medianFraction},
                       {"limit", s.saturation.limit},
                       {"throughout", s.saturation.throughout}};
    j["runs"] = nlohmann::json::array();
    for (const auto& run : s.runs) j["runs"].push_back({{"first_index", run.first}, {"last_index", run.last}});
    if (chosen) {
      j["selected"] = {{"first_index", s.selected.first},
                       {"last_index", s.selected.last},
                       {"by", s.userSelected ? "user" : "score"}};
    } else {
      j["selected"] = nullptr;
      j["error"] = chosen.error();
    }
    j["out"] = a.out;
    std::printf("%s\n", j.dump(1).c_str());
  } else if (!g.quiet) {
    std::printf("%s: %zu frames, %zu accepted, %zu rejected\n", s.recording.path.c_str(), s.frames.size(), accepted,
                s.frames.size() - accepted);
    if (!s.background.empty()) std::printf("%s\n", s.background.c_str());
    std::printf("%s\n", s.saturation.summary().c_str());
    for (curation::Reason reason : curation::kAllReasons)
      if (std::size_t n = s.rejectedBy(reason))
        std::printf("  %-16s %zu\n", std::string(curation::toString(reason)).c_str(), n);
    std::printf("clean runs: %zu\n", s.runs.size());
    for (const auto& run : s.runs) std::printf("  %s\n", runText(run).c_str());
    if (chosen)
      std::printf("selected: %s, by %s\n", runText(s.selected).c_str(), s.userSelected ? "--first/--last" : "score");
  }
  // The selection file is written either way: without a run it still holds every verdict to look at.
  if (Status st = s.save(a.out); !st) return reportError(st.error());
  if (!chosen) return reportError(chosen.error() + " (the verdicts are in " + a.out + ")");
  if (!g.quiet && !a.json) std::printf("wrote %s\n", a.out.c_str());
  return kOk;
}

const bool registered = registerCommand(
    {"curate", "Reject unusable frames and select a clean run of a recording", 50,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<CurateArgs>();
       curation::CurationOptions& o = a->request.options;
       app.add_option("--in", a->request.recording, "Recording NAME.flrec")->required();
       app.add_option("--out", a->out, "Selection file to write (SEL.json)")->required();
       app.add_option("--dark", a->request.dark,
                      "Dark calibration NAME.fldark (default: estimate the recording's static background)");
       app.add_option("--roi", a->request.roi, "Analyse only x,y,w,h");
       app.add_option("--mask", a->request.mask, "Analyse only where this PNG image (the frames' size) is nonzero");
       app.add_option("--length", o.runLength, "Frames to select; 0: the whole best clean run")->capture_default_str();
       app.add_option("--first", a->first, "Select from this frame index (overrides the score)");
       app.add_option("--last", a->last, "Select up to this frame index (with --first; default first + length - 1)");
       app.add_option("--noise-k", o.noiseK, "Threshold in noise levels")->capture_default_str();
       app.add_option("--peak-fraction", o.peakFraction, "Threshold as a share of the flame's peak")
           ->capture_default_str();
       app.add_option("--plume-fraction", o.plumeLightFraction, "Share of the light a plume must hold")
           ->capture_default_str();
       app.add_option("--min-area", o.minComponentArea, "Smaller components are specks (pixels)")
           ->capture_default_str();
       app.add_option("--max-saturated", o.maxSaturatedFraction, "Largest clipped share of the flame accepted")
           ->capture_default_str();
       app.add_option("--saddle-fraction", o.saddleFraction,
                      "Two maxima are separate plumes when the saddle between them is below this share of the "
                      "smaller peak")
           ->capture_default_str();
       app.add_option("--smoke-peak-fraction", o.smokePeakFraction,
                      "A component dimmer than this share of the flame's peak and elongated is a smoke streak, not "
                      "a plume (0: no smoke rule)")
           ->capture_default_str();
       app.add_flag("--keep-cut-off", a->keepCutOff, "Accept frames whose flame touches the region's edge");
       app.add_flag("--keep-smoke", a->keepSmoke, "Accept frames with a smoke streak beside the flame");
       app.add_flag("--background-per-frame", a->perFrame,
                    "Without --dark, estimate one background level from each frame instead of the recording's "
                    "static background");
       app.add_flag("--overwrite", a->overwrite,
                    "Replace an existing selection file (anything but a JSON file is refused)");
       app.add_flag("--json", a->json, "Print the summary as JSON");
       return [a, &g] { return runCurate(*a, g); };
     }});

}  // namespace
}  // namespace flame::cli
