// ReportSession: ModelInput → Reconstructor over every frame → QualitySummary (+ a .flrec of the reconstructions).
#include "core/model/ReportSession.h"

#include <filesystem>

#include "capture/OutputPolicy.h"
#include "capture/RecordingWriter.h"
#include "core/model/Reconstructor.h"

namespace flame::model {

namespace fs = std::filesystem;

ReportSession::ReportSession(const FlameModel& model, std::string modelPath, ReportRequest request)
    : model_(model), modelPath_(std::move(modelPath)), request_(std::move(request)) {}

Result<InputSpec> ReportSession::inputFor(const FlameModel& model, InputSpec input) {
  if (input.dark.empty()) {
    auto dark = model.source().pathOf("dark", "--dark");
    if (!dark) return std::move(dark).takeError();
    input.dark = *dark;
  }
  input.roi = model.source().roi;
  if (input.mask.empty()) {
    auto mask = model.source().pathOf("mask", "--model");
    if (!mask) return std::move(mask).takeError();
    input.mask = *mask;
  }
  return input;
}

bool ReportSession::isFittedRecording(const FlameModel& model, const ModelInput& input) {
  const ModelSource& fitted = model.source();
  const std::string& a = input.source.recording;
  if (a.empty() || fitted.recording.empty() || input.source.recordingStart != fitted.recordingStart) return false;
  std::error_code ec;
  // A .flrec carries its start time and source: with its name they identify the recording wherever
  // either lies (a fixture's start time is fixed, its source names its seed).
  const auto nameOf = [](const std::string& p) {
    fs::path n = fs::path(p).lexically_normal();
    return n.has_filename() ? n.filename() : n.parent_path().filename();
  };
  const bool sameSource = fitted.recordingSource.empty() || input.source.recordingSource == fitted.recordingSource;
  if (!fitted.recordingStart.empty() && sameSource && nameOf(a) == nameOf(fitted.recording)) return true;
  // Otherwise the same file: the user's own path (a model fitted in this process), or one inside
  // the model folder.
  auto b = fitted.pathOf("recording", "--in");
  return b && !b->empty() && fs::exists(a, ec) && fs::exists(*b, ec) && fs::equivalent(a, *b, ec);
}

Result<ReportResult> ReportSession::run(const StepCallback& progress, const std::atomic<bool>* cancel) const {
  auto resolved = inputFor(model_, request_.input);
  if (!resolved) return std::move(resolved).takeError();
  const InputSpec spec = *resolved;
  const bool writing = !request_.reconOut.empty();
  // The output policy, before any frame is read: the reconstruction is none of the inputs, and is
  // replaced (with overwrite) only when it is a recording.
  const std::vector<std::string> inputs = {modelPath_, spec.recording, spec.selection, spec.dark};
  if (writing) {
    if (!request_.overwrite && !capture::outputIsFresh(request_.reconOut))
      return fail(request_.reconOut + ": already exists (choose another name or remove it)");
    FLAME_TRY(capture::checkReplaceable(request_.reconOut, capture::OutputKind::Recording, inputs));
  }
  auto input = ModelInput::open(spec);
  if (!input) return std::move(input).takeError();
  auto& stream = *input->stream;
  const cv::Size size = input->conditioner.outputSize(stream.width(), stream.height());
  if (size.width != model_.width() || size.height != model_.height())
    return fail(spec.recording + ": frames are " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                " after the model's ROI, but " + modelPath_ + " was fitted on " + std::to_string(model_.width()) + "x" +
                std::to_string(model_.height()));

  capture::RecordingWriter writer;
  if (writing) {
    capture::RecordingInfo info = input->recordingInfo;
    info.backend = "flame-model";
    info.model = "reconstruction of " + spec.recording + " by " + modelPath_;
    info.width = model_.width();
    info.height = model_.height();
    info.bitDepth = model_.bitDepth();
    if (!input->isRecording) info.fps = stream.sequence().fps();
    if (!model_.source().roi.empty()) {
      // The reconstruction covers the model's crop of the sensor.
      capture::Roi r = model_.source().roi;
      r.x += info.roi.x;
      r.y += info.roi.y;
      info.roi = r;
    }
    info.calibration = "";
    info.startTime = capture::isoTimeNow();
    capture::RecordingOptions ro;
    ro.overwrite = request_.overwrite;
    ro.syncEveryFrames = 0;  // made again from its inputs: flushed once, at close
    ro.syncEverySeconds = 0;
    ro.inputs = inputs;
    FLAME_TRY(writer.open(request_.reconOut, info, ro));
  }
  auto abandon = [&](Status s) -> Result<ReportResult> {
    if (writing) {
      (void)writer.close(0, 0);
      std::error_code ec;
      fs::remove_all(request_.reconOut, ec);
    }
    return Error{s.error()};
  };

  ReportResult out;
  out.frames = stream.size();
  Reconstructor recon(model_, stream, input->conditioner, isFittedRecording(model_, *input));
  Reconstruction frame;
  cv::Mat out16(model_.height(), model_.width(), CV_16U);
  for (std::size_t i = 0; i < stream.size(); ++i) {
    if (cancelled(cancel)) return abandon(fail(spec.recording + ": report cancelled"));
    if (Status s = recon.read(i, frame); !s) return abandon(s);
    if (!frame.fitted) ++out.projected;
    out.summary.add(frame.quality, input->source.firstIndex + i);
    if (writing) {
      model_.render(frame.x, out16);
      capture::Frame f;
      f.image = out16;
      f.info = frame.raw.info;
      f.info.bitDepth = model_.bitDepth();
      if (Status s = writer.write(f); !s) return abandon(s);
    }
    if (progress) progress({1, 1, i + 1, stream.size()});
  }
  out.summary.finish();
  if (writing) FLAME_TRY(writer.close(stream.size(), 0));
  return out;
}

}  // namespace flame::model
