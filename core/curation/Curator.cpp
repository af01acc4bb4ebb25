// Curator: reading a recording frame by frame through the analyzer, then choosing the run.
#include "core/curation/Curator.h"

#include "calibration/DarkCorrector.h"
#include "capture/RecordingReader.h"
#include "core/curation/FrameAnalyzer.h"

#include <algorithm>

namespace flame::curation {

Status CurateRequest::check() const {
  FLAME_TRY(options.check());
  if (recording.empty()) return fail("--in: no recording given");
  if (!roi.empty() && !mask.empty()) return fail("--roi and --mask: give one or the other, not both");
  if (last && !first) return fail("--last: needs --first");
  if (first && last && *first > *last)
    return fail("--first " + std::to_string(*first) + " --last " + std::to_string(*last) +
                ": the first frame comes after the last");
  return {};
}

Selection Curator::fromResults(const RecordingIdentity& recording, const CurationOptions& options,
                               const std::vector<FrameResult>& results) {
  Selection s;
  s.recording = recording;
  s.settings = options;
  std::vector<RunFrame> runFrames;
  runFrames.reserve(results.size());
  for (const auto& r : results) {
    FrameEntry e;
    e.index = r.index;
    e.frameId = r.info.frameId;
    e.reasons = r.verdict.reasons;
    e.plumes = r.analysis.plumes;
    e.flamePresent = r.analysis.flamePresent;
    e.area = r.analysis.area;
    e.light = r.analysis.light;
    e.saturatedPixels = r.analysis.saturatedPixels;
    e.saturatedFraction = r.analysis.saturatedFraction;
    e.boundingBox = r.analysis.boundingBox;
    e.touchesEdge = r.analysis.touchesEdge;
    s.frames.push_back(e);
    runFrames.push_back({e.frameId, e.accepted(), static_cast<double>(e.area), r.analysis.saturatedPixels});
  }
  s.runs = RunSelector(std::move(runFrames)).runs();
  return s;
}

Result<Selection> Curator::analyze(const CurateRequest& request, const Progress& progress) {
  FLAME_TRY(request.check());
  auto opened = capture::RecordingReader::open(request.recording);
  if (!opened) return std::move(opened).takeError();
  capture::RecordingReader& reader = **opened;
  if (reader.size() == 0) return fail(request.recording + ": the recording has no frames");
  const int w = reader.width(), h = reader.height();

  Result<AnalysisRegion> region = AnalysisRegion::whole(w, h);
  if (!request.mask.empty()) {
    region = AnalysisRegion::loadMask(request.mask, w, h);
  } else if (!request.roi.empty()) {
    auto roi = capture::parseRoi(request.roi, "--roi");
    if (!roi) return std::move(roi).takeError();
    region = AnalysisRegion::fromRoi(*roi, w, h, "--roi");
  }
  if (!region) return std::move(region).takeError();

  // With a dark, frames go through the calibration's corrector (exposure matching, hot-pixel
  // repair) and the analysis uses the dark's per-pixel noise; without one the analyzer estimates
  // background and noise from each frame.
  std::unique_ptr<calibration::DarkCorrector> corrector;
  cv::Mat noise;
  if (!request.dark.empty()) {
    auto loaded = calibration::DarkCorrector::open(request.dark);
    if (!loaded) return std::move(loaded).takeError();
    corrector = std::move(*loaded);
    const auto& header = corrector->dark().header;
    if (header.width != w || header.height != h)
      return fail(request.dark + ": the dark is " + std::to_string(header.width) + "x" + std::to_string(header.height) +
                  " but " + request.recording + " has " + std::to_string(w) + "x" + std::to_string(h) + " frames");
    FLAME_TRY(corrector->matchRecording(reader.info()));
    noise = corrector->dark().noise;
  }
  auto analyzer = FrameAnalyzer::create(request.options, *region, noise);
  if (!analyzer) return std::move(analyzer).takeError();

  std::vector<FrameResult> results;
  results.reserve(reader.size());
  capture::Frame frame;
  cv::Mat signal;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    FLAME_TRY(reader.read(i, frame));
    Result<FrameAnalysis> analysis = FrameAnalysis{};
    if (corrector) {
      FLAME_TRY(corrector->apply(frame, signal));
      analysis = analyzer->analyzeSignal(signal, frame.image, frame.info.bitDepth);
    } else {
      analysis = analyzer->analyze(frame);
    }
    if (!analysis) return fail(request.recording + ": " + analysis.error());
    FrameResult r;
    r.index = i;
    r.info = frame.info;
    r.analysis = *analysis;
    r.verdict = judge(r.analysis, frame.info, request.options);
    results.push_back(std::move(r));
    if (progress) progress(i + 1, reader.size());
  }
  Selection s = fromResults(RecordingIdentity::of(reader), request.options, results);
  s.roi = request.mask.empty() ? request.roi : std::string();
  s.mask = request.mask;
  s.dark = request.dark;
  return s;
}

Status Curator::select(Selection& selection, const CurateRequest& request) {
  const std::string& rec = selection.recording.path;
  if (selection.frames.empty()) return fail(rec + ": the recording has no frames");
  bool anyFlame = false;
  for (const auto& f : selection.frames) anyFlame = anyFlame || f.flamePresent;
  if (!anyFlame)
    return fail(rec + ": no flame in any of its " + std::to_string(selection.frames.size()) +
                " frames (all dark: lens covered, flame out, or the ROI/mask misses it)");
  std::vector<RunFrame> runFrames;
  for (const auto& f : selection.frames)
    runFrames.push_back({f.frameId, f.accepted(), static_cast<double>(f.area), f.saturatedPixels});
  RunSelector selector(std::move(runFrames));
  Result<FrameRun> chosen = FrameRun{};
  if (request.first) {
    const std::size_t first = *request.first;
    const std::size_t last =
        request.last ? *request.last : first + static_cast<std::size_t>(std::max(request.options.runLength, 1)) - 1;
    chosen = selector.checkUserRun(first, last);
  } else {
    chosen = selector.choose(request.options.runLength);
  }
  if (!chosen) return fail(rec + ": " + chosen.error());
  selection.selected = *chosen;
  selection.userSelected = request.first.has_value();
  return {};
}

Result<Selection> Curator::run(const CurateRequest& request, const Progress& progress) {
  auto s = analyze(request, progress);
  if (!s) return s;
  FLAME_TRY(select(*s, request));
  return s;
}

}  // namespace flame::curation
