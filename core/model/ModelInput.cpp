// ModelInput: recording + selection + dark + ROI, validated against each other before any frame is read.
#include "core/model/ModelInput.h"

#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "calibration/DarkCorrector.h"
#include "capture/FrameSequence.h"
#include "capture/RecordingReader.h"
#include "core/curation/BackgroundModel.h"
#include "core/curation/Selection.h"

namespace flame::model {

namespace fs = std::filesystem;

Result<ModelInput> ModelInput::open(const InputSpec& spec) {
  if (spec.recording.empty()) return fail("recording: none given");
  std::error_code ec;
  if (!fs::exists(spec.recording, ec)) return fail(spec.recording + ": no such recording");
  ModelInput in;
  in.source.recording = spec.recording;
  capture::Roi roi = spec.roi;
  std::unique_ptr<capture::FrameSequence> sequence;
  std::size_t first = 0, last = 0;
  cv::Mat mask;
  const bool isFlrec =
      fs::is_directory(spec.recording, ec) && fs::exists(fs::path(spec.recording) / "recording.json", ec);
  if (isFlrec) {
    auto reader = capture::RecordingReader::open(spec.recording);
    if (!reader) return std::move(reader).takeError();
    in.recordingInfo = (*reader)->info();
    in.isRecording = true;
    in.source.recordingStart = in.recordingInfo.startTime;
    in.source.recordingSource =
        in.recordingInfo.backend + " " + in.recordingInfo.deviceId + " " + in.recordingInfo.serial;
    if ((*reader)->size() == 0) return fail(spec.recording + ": the recording holds no frames");
    last = (*reader)->size() - 1;
    if (!spec.selection.empty()) {
      auto sel = curation::Selection::load(spec.selection);
      if (!sel) return std::move(sel).takeError();
      FLAME_TRY(sel->checkMatches(**reader));
      if (!sel->hasSelected)
        return fail(spec.selection +
                    ": no run was selected (curation found no clean run long enough); curate again with other "
                    "settings, or choose the frames with --first/--last");
      first = sel->selected.first;
      last = sel->selected.last;
      if (first > last || last >= (*reader)->size())
        return fail(spec.selection + ": the selected run " + std::to_string(first) + ".." + std::to_string(last) +
                    " lies outside " + spec.recording);
      in.source.selection = spec.selection;
      // Without an ROI of its own the fit crops to the region curation analysed (both front ends).
      if (roi.empty() && !sel->roi.empty()) {
        auto r = capture::parseRoi(sel->roi, spec.selection + ": roi");
        if (!r) return std::move(r).takeError();
        roi = *r;
      }
      // A mask: pixels outside it are zeroed, and the fit crops to its bounding box.
      if (!sel->mask.empty()) {
        auto region = sel->region();
        if (!region) return fail(spec.selection + ": " + region.error());
        mask = region->mask().clone();
        if (roi.empty()) {
          const cv::Rect box = cv::boundingRect(mask);
          roi = capture::Roi{box.x, box.y, box.width, box.height};
        }
        in.source.mask = sel->mask;
      }
    }
    sequence = std::move(*reader);
  } else {
    if (!spec.selection.empty())
      return fail(spec.selection + ": a selection needs a .flrec recording, but " + spec.recording + " is not one");
    auto seq = capture::FrameSequence::open(spec.recording);
    if (!seq) return std::move(seq).takeError();
    sequence = std::move(*seq);
    if (sequence->size() == 0) return fail(spec.recording + ": holds no frames");
    last = sequence->size() - 1;
  }
  if (mask.empty() && !spec.mask.empty()) {
    auto region = curation::AnalysisRegion::loadMask(spec.mask, sequence->width(), sequence->height());
    if (!region) return std::move(region).takeError();
    mask = region->mask().clone();
    if (roi.empty()) {
      const cv::Rect box = cv::boundingRect(mask);
      roi = capture::Roi{box.x, box.y, box.width, box.height};
    }
    in.source.mask = spec.mask;
  }
  // Without a dark, the recording's static background stands in for it (estimated over the whole
  // recording, where the flame has most chances to leave each pixel).
  cv::Mat background;
  if (spec.dark.empty() && spec.estimateBackground && sequence->size() >= curation::BackgroundModel::kMinFrames) {
    auto model = curation::BackgroundModel::estimate(*sequence);
    if (!model) return std::move(model).takeError();
    background = model->level;
    in.source.background = model->description();
  }
  auto stream = SequenceFrameStream::create(std::move(sequence), first, last);
  if (!stream) return std::move(stream).takeError();
  in.stream = std::move(*stream);
  in.source.fps = in.stream->sequence().fps();
  in.source.firstIndex = first;
  in.source.lastIndex = last;

  if (!spec.dark.empty()) {
    auto corrector = calibration::DarkCorrector::open(spec.dark);
    if (!corrector) return std::move(corrector).takeError();
    if (in.isRecording) FLAME_TRY((*corrector)->matchRecording(in.recordingInfo));
    in.conditioner = FrameConditioner(roi, std::shared_ptr<const calibration::DarkCorrector>(std::move(*corrector)));
    in.source.dark = spec.dark;
  } else {
    in.conditioner = FrameConditioner(roi, background);
  }
  if (!mask.empty()) in.conditioner.setMask(mask);
  in.source.roi = roi;
  FLAME_TRY(in.conditioner.check(in.stream->width(), in.stream->height(), spec.recording));
  return in;
}

}  // namespace flame::model
