// RecordingSession: the record loop both front ends use, with its counters.
#include "capture/RecordingSession.h"

#include <chrono>
#include <cmath>

#include "capture/OutputPolicy.h"

namespace flame::capture {

namespace {

// In front of the recorder: drops frames that arrived in part when the settings say so (backends
// that cannot drop them themselves), counting them.
class IncompleteFilter : public FrameConsumer {
 public:
  IncompleteFilter(FrameConsumer& next, bool keep) : next_(next), keep_(keep) {}
  std::string name() const override { return next_.name(); }
  bool offer(const FrameRef& frame) override {
    if (!keep_ && frame->info.status != FrameStatus::Complete) {
      dropped_.fetch_add(1);
      return true;  // not the recorder's drop: counted as incompleteDropped
    }
    return next_.offer(frame);
  }
  uint64_t dropped() const { return dropped_.load(); }

 private:
  FrameConsumer& next_;
  bool keep_;
  std::atomic<uint64_t> dropped_{0};
};

}  // namespace

Status RecordSettings::check() const {
  if (source.empty()) return fail("--source: required");
  if (out.empty()) return fail("--out: required");
  if (frames == 0 && !(seconds > 0)) return fail("--frames or --seconds: give one of them, greater than 0");
  if (frames > 0 && seconds > 0) return fail("--frames and --seconds: give only one of them");
  if (!std::isfinite(seconds) || seconds < 0) return fail("--seconds: must be a positive number");
  if (fps && !(*fps > 0 && std::isfinite(*fps))) return fail("--fps: must be greater than 0");
  if (exposureUs && !(*exposureUs > 0 && std::isfinite(*exposureUs)))
    return fail("--exposure-us: must be greater than 0");
  if (gainDb && !std::isfinite(*gainDb)) return fail("--gain-db: must be a number");
  if (poolSize < 4) return fail("pool size: at least 4 buffers");
  if (queueDepth < poolSize) return fail("queue depth: must not be smaller than the pool");
  return {};
}

Status applyControls(CaptureSource& source, const RecordSettings& s) {
  if (!s.pixelFormat.empty()) FLAME_TRY(source.setPixelFormat(s.pixelFormat));
  if (s.roi) FLAME_TRY(source.setRoi(*s.roi));
  if (s.fps) FLAME_TRY(source.setFrameRate(*s.fps));
  if (s.exposureUs) FLAME_TRY(source.setExposureUs(*s.exposureUs));
  if (s.gainDb) FLAME_TRY(source.setGainDb(*s.gainDb));
  return {};
}

Result<RecordSummary> record(const RecordSettings& settings, const RecordHooks& hooks) {
  FLAME_TRY(settings.check());
  // The output policy, before the source is opened: never over the replayed recording or the
  // dark, and with overwrite only over a recording.
  std::vector<std::string> inputs;
  for (const std::string& in : {sourceFile(settings.source), settings.calibration})
    if (!in.empty()) inputs.push_back(in);
  if (!settings.overwrite && !outputIsFresh(settings.out))
    return fail(settings.out + ": already exists (choose another name or remove it)");
  FLAME_TRY(checkReplaceable(settings.out, OutputKind::Recording, inputs));
  SourceOptions options;
  options.realtime = settings.realtime;
  options.poolSize = settings.poolSize;
  options.keepIncomplete = settings.keepIncomplete;
  auto opened = openSource(settings.source, options);
  if (!opened) return std::move(opened).takeError();
  CaptureSource& source = **opened;
  FLAME_TRY(applyControls(source, settings));

  SourceInfo si = source.info();
  RecordingInfo info;
  info.backend = si.backend;
  info.deviceId = si.deviceId;
  info.model = si.model;
  info.serial = si.serial;
  info.pixelFormat = si.pixelFormat;
  info.bitDepth = si.bitDepth;
  info.width = si.width;
  info.height = si.height;
  info.roi = si.roi;
  info.fps = settings.fps ? *settings.fps : si.fps;
  info.incompleteFrames = settings.keepIncomplete ? "keep" : "drop";
  info.calibration = settings.calibration.empty() ? si.calibration : settings.calibration;

  RecordingWriter writer;
  RecordingOptions ro;
  ro.deflate = settings.deflate;
  ro.overwrite = settings.overwrite;
  ro.inputs = inputs;
  ro.queueDepth = settings.queueDepth;
  FLAME_TRY(writer.open(settings.out, info, ro));

  Acquisition acq(source);
  IncompleteFilter filter(writer, settings.keepIncomplete);
  acq.addConsumer(filter);
  for (FrameConsumer* c : hooks.consumers) acq.addConsumer(*c);
  acq.setFrameLimit(settings.frames);
  const auto t0 = std::chrono::steady_clock::now();
  Status started = acq.start();
  if (!started) {
    (void)writer.close(0, 0);
    return Error{started.error()};
  }

  RecordSummary summary;
  summary.source = si;
  summary.requestedFps = info.fps;
  summary.pixelFormatChosen = settings.pixelFormat.empty();
  summary.pixelFormatOnly = source.capabilities().pixelFormats.size() <= 1;
  auto fill = [&] {
    summary.sourceStats = source.stats();
    summary.received = acq.delivered();
    summary.written = writer.written();
    summary.incomplete = writer.incompleteWritten();
    summary.incompleteDropped = filter.dropped();
    summary.measuredFps = writer.measuredFps();
    summary.fpsClock = writer.measuredClock();
    summary.recorderDrops = writer.dropped();
    summary.bytes = writer.bytesWritten();
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    summary.consumers = acq.consumerStats();
  };
  const double limitS = settings.seconds;
  // How it ended, for recording.json (a write error of the writer's own overrides it on close).
  std::string reason = kStopEndOfInput, detail;
  auto lastCheckpoint = t0;
  while (true) {
    double left =
        limitS > 0 ? limitS - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() : 0.1;
    if (limitS > 0 && left <= 0) {
      reason = kStopDuration;
      break;
    }
    Status st = acq.wait(settings.frames, std::min(0.1, left > 0 ? left : 0.1));
    if (!st) {
      summary.ended = st;
      reason = kStopCameraLost;
      detail = st.error();
      break;
    }
    if (settings.frames && acq.delivered() >= settings.frames) {
      reason = kStopFrameCount;
      break;
    }
    if (writer.failed()) {
      summary.ended = Error{writer.error()};
      break;
    }
    if (hooks.cancel && hooks.cancel->load()) {
      reason = hooks.cancelReason;
      if (hooks.cancelDetail) detail = hooks.cancelDetail();
      break;
    }
    // A replay that ended by itself: wait() returned ok with no limit reached.
    if (!source.running() && acq.delivered() < (settings.frames ? settings.frames : UINT64_MAX)) break;
    // About once a second recording.json gets the counters so far: a kill -9 leaves them, not zeros.
    const auto now = std::chrono::steady_clock::now();
    if (now - lastCheckpoint >= std::chrono::seconds(1)) {
      lastCheckpoint = now;
      (void)writer.checkpoint(acq.delivered(), source.stats().dropped() + filter.dropped());
    }
    if (hooks.progress) {
      fill();
      hooks.progress(summary);
    }
  }
  acq.stop();
  fill();
  const SourceStats& ss = summary.sourceStats;
  writer.setStopReason(reason, detail);
  Status closed = writer.close(acq.delivered(), ss.dropped() + filter.dropped());
  if (!closed && summary.ended.ok()) summary.ended = closed;
  fill();
  summary.stopReason = writer.stopReason();
  summary.stopDetail = writer.stopDetail();
  return summary;
}

}  // namespace flame::capture
