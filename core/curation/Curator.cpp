// Curator: reading a recording frame by frame through the analyzer, then choosing the run.
#include "core/curation/Curator.h"

#include "calibration/DarkCorrector.h"
#include "capture/RecordingReader.h"
#include "core/curation/BackgroundModel.h"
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
    e.smokeStreaks = r.analysis.smokeStreaks;
    e.flamePresent = r.analysis.flamePresent;
    e.area = r.analysis.area;
    e.light = r.analysis.light;
    e.saturatedPixels = r.analysis.saturatedPixels;
    e.saturatedFraction = r.analysis.saturatedFraction;
    e.boundingBox = r.analysis.boundingBox;
    e.touchesEdge = r.analysis.touchesEdge;
    s.frames.push_back(e);
  }
  s.saturation = SaturationReport::apply(s.frames, options);
  for (const auto& e : s.frames)
    runFrames.push_back({e.frameId, e.accepted(), static_cast<double>(e.area), e.saturatedPixels});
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
  // Without a dark, the recording's own static background stands in for it (a lit jar, a wall, the
  // camera's black level and fixed pattern): subtracted like a dark level, with its noise map.
  cv::Mat level;
  std::string background;
  if (!corrector && request.estimateBackground && reader.size() >= BackgroundModel::kMinFrames) {
    auto model = BackgroundModel::estimate(reader);
    if (!model) return std::move(model).takeError();
    noise = model->noise;
    level = model->level;
    background = model->description();
  }
  auto analyzer = FrameAnalyzer::create(request.options, *region, noise, level);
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
  s.background = background;
  return s;
}

std::string Curator::advice(const Selection& selection, const CurateRequest& request) {
  Reason worst = Reason::NoFlame;
  std::size_t most = 0;
  for (Reason r : kAllReasons)
    if (selection.rejectedBy(r) > most) {
      most = selection.rejectedBy(r);
      worst = r;
    }
  const std::string share = std::to_string(most) + " of " + std::to_string(selection.frames.size()) + " frames are " +
                            std::string(toString(worst));
  if (most == 0 || selection.acceptedCount() * 2 > selection.frames.size())
    return "the accepted frames are scattered in short runs: try a smaller --length";
  switch (worst) {
    case Reason::Saturated:
      return share + ": lower the exposure or gain, or accept clipping with --max-saturated " +
             std::to_string(std::min(1.0, 2.0 * std::max(selection.saturation.medianFraction, 0.01))).substr(0, 4);
    case Reason::MultiplePlumes:
      return share + ": frame a single flame with --roi or --mask";
    case Reason::NoFlame:
      return share + (request.dark.empty() ? ": check --roi/--mask, or give a --dark" : ": check --roi/--mask");
    case Reason::CutOff:
      return share + ": widen --roi, or accept it with --keep-cut-off";
    case Reason::Incomplete:
      return share + ": the camera delivered partial frames; record again";
    case Reason::Smoke:
      return share + ": frame the flame without its smoke with --roi or --mask, or accept it with --keep-smoke";
  }
  return share;
}

Status Curator::select(Selection& selection, const CurateRequest& request) {
  selection.hasSelected = false;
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
  if (!chosen) {
    if (request.first) return fail(rec + ": " + chosen.error());
    return fail(rec + ": " + chosen.error() + "; " + advice(selection, request));
  }
  selection.selected = *chosen;
  selection.hasSelected = true;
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
