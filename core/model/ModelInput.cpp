// ModelInput: recording + selection + dark + ROI, validated against each other before any frame is read.
#include "core/model/ModelInput.h"

#include <filesystem>

#include "calibration/DarkCorrector.h"
#include "capture/FrameSequence.h"
#include "capture/RecordingReader.h"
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
    in.conditioner = FrameConditioner(roi, cv::Mat());
  }
  in.source.roi = roi;
  FLAME_TRY(in.conditioner.check(in.stream->width(), in.stream->height(), spec.recording));
  return in;
}

}  // namespace flame::model
