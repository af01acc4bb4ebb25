// RecordingSession: the record loop both front ends use, with its counters.
#include "capture/RecordingSession.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <sstream>

#include "capture/AutoExposureConsumer.h"
#include "capture/BackendSupport.h"
#include "capture/Limits.h"
#include "capture/OutputPolicy.h"

namespace flame::capture {

namespace {

// In front of the recorder: drops frames that arrived in part when the settings say so (backends
// that cannot drop them themselves, or a source opened to keep them), counting them; passes the
// others on until `limit` of them were passed (0: no limit), as --frames counts pages to record;
// and wakes the record loop when the limit is reached. offer() runs on the source's thread.
class RecorderGate : public FrameConsumer {
 public:
  RecorderGate(FrameConsumer& next, bool keep, uint64_t limit) : next_(next), keep_(keep), limit_(limit) {}
  std::string name() const override { return next_.name(); }
  bool offer(const FrameRef& frame) override {
    if (limit_ && passed_.load() >= limit_) return true;  // past the limit: not the recording's
    received_.fetch_add(1);
    if (!keep_ && frame->info.status != FrameStatus::Complete) {
      dropped_.fetch_add(1);  // not the recorder's drop: counted as incompleteDropped
      return true;
    }
    const bool taken = next_.offer(frame);  // a refusal is the writer's drop, counted by it
    const uint64_t n = passed_.fetch_add(1) + 1;
    if (limit_ && n >= limit_) {
      std::lock_guard lock(mutex_);
      reached_ = true;
      cv_.notify_all();
    }
    return taken;
  }
  /// Waits until the limit is reached or `seconds` pass; true when it is reached.
  bool waitFor(double seconds) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return reached_; });
  }
  bool limitReached() const { return limit_ && passed_.load() >= limit_; }
  uint64_t received() const { return received_.load(); }
  uint64_t dropped() const { return dropped_.load(); }

 private:
  FrameConsumer& next_;
  bool keep_;
  uint64_t limit_;
  std::atomic<uint64_t> received_{0};  // offered within the recording (passed on or dropped as incomplete)
  std::atomic<uint64_t> passed_{0};    // passed on to the writer
  std::atomic<uint64_t> dropped_{0};
  std::mutex mutex_;
  std::condition_variable cv_;
  bool reached_ = false;
};

// The counters of `now` since `base` (the moment the recorder joined a running source).
SourceStats since(const SourceStats& now, const SourceStats& base) {
  auto d = [](uint64_t a, uint64_t b) { return a >= b ? a - b : 0; };
  SourceStats s;
  s.received = d(now.received, base.received);
  s.incomplete = d(now.incomplete, base.incomplete);
  s.droppedTransport = d(now.droppedTransport, base.droppedTransport);
  s.droppedPipeline = d(now.droppedPipeline, base.droppedPipeline);
  s.underruns = d(now.underruns, base.underruns);
  s.resentPackets = d(now.resentPackets, base.resentPackets);
  return s;
}

bool equalNoCase(const std::string& a, const std::string& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

// `asked` is what the source has: the same mode, and for a line the same line (any, when none was
// named) and activation (any, when none was asked).
bool sameTrigger(const TriggerSettings& asked, const TriggerSettings& has) {
  if (asked.mode != has.mode) return false;
  if (asked.mode != TriggerMode::External) return true;
  return (asked.line.empty() || equalNoCase(asked.line, has.line)) &&
         (asked.activation.empty() || equalNoCase(asked.activation, has.activation));
}

bool sameValue(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b)); }

std::string number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

SourceOptions RecordSettings::sourceOptions() const {
  SourceOptions options;
  options.realtime = realtime;
  options.poolSize = poolSize;
  options.keepIncomplete = keepIncomplete;
  return options;
}

Status RecordSettings::check(bool sourceRequired) const {
  if (sourceRequired && source.empty()) return fail("--source: required");
  if (out.empty()) return fail("--out: required");
  if (frames == 0 && !(seconds > 0)) return fail("--frames or --seconds: give one of them, greater than 0");
  if (frames > 0 && seconds > 0) return fail("--frames and --seconds: give only one of them");
  if (!std::isfinite(seconds) || seconds < 0) return fail("--seconds: must be a positive number");
  if (fps && !(*fps > 0 && std::isfinite(*fps))) return fail("--fps: must be greater than 0");
  if (exposureUs && !(*exposureUs > 0 && std::isfinite(*exposureUs)))
    return fail("--exposure-us: must be greater than 0");
  if (gainDb && !std::isfinite(*gainDb)) return fail("--gain-db: must be a number");
  if (!(syncSeconds >= 0.0 && syncSeconds <= 86400.0))
    return fail("--sync-seconds: must lie in [0, 86400] (0: no flush by time), got " + formatNumber(syncSeconds));
  if (triggerRate && !(*triggerRate > 0 && *triggerRate <= kMaxFps))
    return fail("--trigger-rate: must lie in (0, " + formatNumber(kMaxFps) + "] triggers a second, got " +
                formatNumber(*triggerRate));
  if (triggerRate && trigger && trigger->mode != TriggerMode::Software)
    return fail("--trigger-rate: only with --trigger software (a " + trigger->describe() + " trigger is not sent)");
  if (trigger && !trigger->activation.empty() && trigger->mode != TriggerMode::External)
    return fail("--trigger-activation: applies to a trigger line (--trigger Line0, …), not to --trigger " +
                std::string(toString(trigger->mode)));
  if (triggerTimeoutS && !(*triggerTimeoutS > 0 && *triggerTimeoutS <= kMaxTriggerTimeoutS))
    return fail("--trigger-timeout: must lie in (0, " + formatNumber(kMaxTriggerTimeoutS) + "] s, got " +
                formatNumber(*triggerTimeoutS));
  if (triggerTimeoutS && trigger && trigger->mode == TriggerMode::FreeRun)
    return fail(
        "--trigger-timeout: only with --trigger software or a trigger line (a free-running camera is "
        "watched by its backend)");
  if (autoExposure) {
    if (!(autoExposure->target > 0.0 && autoExposure->target < 1.0))
      return fail("--ae-target: must lie in (0, 1), a fraction of full scale; got " +
                  formatNumber(autoExposure->target));
    if (autoExposureMaxFrames == 0) return fail("--ae-max-frames: must be at least 1");
  }
  if (poolSize < 4) return fail("pool size: at least 4 buffers");
  if (queueDepth < poolSize) return fail("queue depth: must not be smaller than the pool");
  return {};
}

Status applyControls(CaptureSource& source, const RecordSettings& s) {
  if (!s.pixelFormat.empty()) FLAME_TRY(source.setPixelFormat(s.pixelFormat));
  if (s.binning) FLAME_TRY(source.setBinning(*s.binning));
  if (s.decimation) FLAME_TRY(source.setDecimation(*s.decimation));
  if (s.roi) FLAME_TRY(source.setRoi(*s.roi));
  if (s.fps) FLAME_TRY(source.setFrameRate(*s.fps));
  if (s.exposureUs) FLAME_TRY(source.setExposureUs(*s.exposureUs));
  if (s.gainDb) FLAME_TRY(source.setGainDb(*s.gainDb));
  if (s.trigger) FLAME_TRY(source.setTrigger(*s.trigger));
  return {};
}

Status checkStreamingControls(const CaptureSource& source, const RecordSettings& s) {
  const SourceInfo si = source.info();
  auto refuse = [&](const std::string& option, const std::string& asked, const std::string& has) {
    return fail(option + ": " + si.uri + " is streaming with " + has + ", not " + asked +
                "; stop it to change the setting, or record with what it has");
  };
  if (!s.pixelFormat.empty() && s.pixelFormat != si.pixelFormat)
    return refuse("--pixel-format", s.pixelFormat, si.pixelFormat);
  if (s.binning && !(*s.binning == si.binning))
    return refuse("--binning", s.binning->toString(), "binning " + si.binning.toString());
  if (s.decimation && !(*s.decimation == si.decimation))
    return refuse("--decimation", s.decimation->toString(), "decimation " + si.decimation.toString());
  if (s.roi && !(*s.roi == si.roi)) return refuse("--roi", s.roi->toString(), si.roi.toString());
  if (s.fps && !sameValue(*s.fps, si.fps)) return refuse("--fps", number(*s.fps), number(si.fps) + " fps");
  if (s.exposureUs && !sameValue(*s.exposureUs, si.exposureUs))
    return refuse("--exposure-us", number(*s.exposureUs), number(si.exposureUs) + " us");
  if (s.gainDb && !sameValue(*s.gainDb, si.gainDb))
    return refuse("--gain-db", number(*s.gainDb), number(si.gainDb) + " dB");
  if (s.trigger && !sameTrigger(*s.trigger, si.trigger))
    return refuse("--trigger", s.trigger->describe(), "trigger " + si.trigger.describe());
  return {};
}

namespace {

// Runs the auto exposure on the stopped `source` (its controls applied) until it settles, then
// records through the same acquisition at the setting it found.
Result<RecordSummary> recordAfterSettling(CaptureSource& source, const RecordSettings& settings,
                                          const RecordHooks& hooks) {
  auto options = autoExposureOptionsFor(source, *settings.autoExposure);
  if (!options) return std::move(options).takeError();
  const SourceInfo si = source.info();
  const cv::Mat& mask = settings.autoExposureMask;
  if (!mask.empty() && (mask.cols != si.width || mask.rows != si.height))
    return fail("--dark: its hot-pixel map is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) + ", " +
                settings.source + " sends " + std::to_string(si.width) + "x" + std::to_string(si.height) + " frames");
  AutoExposureConsumer ae(*options, mask);
  Acquisition acq(source);
  ae.start(source);
  acq.addConsumer(ae);
  FLAME_TRY(acq.start());
  // About 4 frame periods a frame at the nominal rate (a busy host), and at least 10 s.
  const double timeoutS =
      std::max(10.0, si.fps > 0 ? 4.0 * static_cast<double>(settings.autoExposureMaxFrames) / si.fps : 60.0);
  auto settled = ae.runUntil(
      source,
      [&](const AutoExposureReport& r) { return r.settled() || r.framesSeen >= settings.autoExposureMaxFrames; },
      timeoutS, hooks.cancel);
  acq.removeConsumer(ae);
  ae.stop();
  auto stopWith = [&](Error e) -> Result<RecordSummary> {
    acq.stop();
    return e;
  };
  if (!settled) return stopWith(fail("--auto-exposure: " + settled.error()));
  if (hooks.cancel && hooks.cancel->load())
    return stopWith(fail("--auto-exposure: interrupted while settling; nothing was recorded"));
  if (std::optional<Status> end = acq.ended(); end && !*end) return stopWith(Error{end->error()});
  const AutoExposureReport& r = *settled;
  if (!r.settled())
    return stopWith(
        fail("--auto-exposure: " + settings.source + " did not settle within " +
             std::to_string(settings.autoExposureMaxFrames) + " frames (" +
             (r.peak > 0 ? "peak " + formatNumber(std::round(r.peak * 1000) / 1000) + " of full scale"
                         : std::string("no peak measured yet")) +
             ", target " + formatNumber(options->target) +
             "); allow more with --ae-max-frames, or set --exposure-us and --gain-db; nothing was recorded"));
  RecordSettings rest = settings;
  rest.autoExposure.reset();
  rest.exposureUs.reset();  // applied, then changed by the auto exposure: the source has what it settled on
  rest.gainDb.reset();
  AutoExposureNote note;
  note.used = true;
  note.target = options->target;
  note.state = std::string(toString(r.state));
  note.framesNeeded = r.framesNeeded;
  note.framesSeen = r.framesSeen;
  note.peak = r.peak;
  note.exposureUs = source.info().exposureUs;
  note.gainDb = source.info().gainDb;
  rest.autoExposureNote = note;
  auto summary = record(source, &acq, rest, hooks);
  acq.stop();
  if (summary) summary->autoExposure = note;
  return summary;
}

}  // namespace

Result<RecordSummary> record(const RecordSettings& settings, const RecordHooks& hooks) {
  FLAME_TRY(settings.check());
  // The output policy, before the source is opened (record() below checks it again, as cheaply).
  if (!settings.overwrite && !outputIsFresh(settings.out))
    return fail(settings.out + ": already exists (choose another name or remove it)");
  std::vector<std::string> inputs;
  for (const std::string& in : {sourceFile(settings.source), settings.calibration})
    if (!in.empty()) inputs.push_back(in);
  FLAME_TRY(checkReplaceable(settings.out, OutputKind::Recording, inputs));
  auto opened = openSource(settings.source, settings.sourceOptions());
  if (!opened) return std::move(opened).takeError();
  return record(**opened, nullptr, settings, hooks);
}

Result<RecordSummary> record(CaptureSource& source, Acquisition* running, const RecordSettings& given,
                             const RecordHooks& hooks) {
  RecordSettings settings = given;
  if (settings.source.empty()) settings.source = source.info().uri;
  FLAME_TRY(settings.check());
  if (running && &running->source() != &source)
    return fail(settings.source + ": the acquisition given streams another source");
  const bool joining = running != nullptr;
  if (joining && !source.running())
    return fail(settings.source + ": is not streaming (start it, or record without its acquisition)");
  if (!joining && source.running())
    return fail(settings.source + ": is already streaming; record from it through the acquisition it streams under");
  // The output policy: never over the replayed recording or the dark, and with overwrite only over
  // a recording.
  std::vector<std::string> inputs;
  for (const std::string& in : {sourceFile(settings.source), settings.calibration})
    if (!in.empty()) inputs.push_back(in);
  if (!settings.overwrite && !outputIsFresh(settings.out))
    return fail(settings.out + ": already exists (choose another name or remove it)");
  FLAME_TRY(checkReplaceable(settings.out, OutputKind::Recording, inputs));
  if (joining) {
    if (settings.autoExposure)
      return fail("--auto-exposure: " + settings.source +
                  " is streaming already; the auto exposure settles before "
                  "a recording, on a source that is stopped");
    FLAME_TRY(checkStreamingControls(source, settings));
  } else {
    FLAME_TRY(applyControls(source, settings));
    if (settings.autoExposure) return recordAfterSettling(source, settings, hooks);
  }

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
  info.binning = si.binning;
  info.decimation = si.decimation;
  info.fps = settings.fps ? *settings.fps : si.fps;
  info.incompleteFrames = settings.keepIncomplete ? "keep" : "drop";
  info.calibration = settings.calibration.empty() ? si.calibration : settings.calibration;
  // Software triggers: the recorder sends them, at the rate asked (else --fps, else the nominal rate).
  const bool software = si.trigger.mode == TriggerMode::Software;
  const double triggerRate = settings.triggerRate ? *settings.triggerRate : info.fps;
  if (software && !(triggerRate > 0))
    return fail("--trigger-rate: " + settings.source + " reports no frame rate to send its triggers at; give one");
  if (software) info.fps = triggerRate;  // the rate the frames are asked for
  if (source.capabilities().triggerModes.size() > 1 || si.trigger.mode != TriggerMode::FreeRun) {
    TriggerRecord tr;
    tr.settings = si.trigger;
    tr.rate = software ? triggerRate : 0.0;
    info.trigger = tr;
  }
  info.autoExposure = settings.autoExposureNote;

  RecordingWriter writer;
  RecordingOptions ro;
  ro.deflate = settings.deflate;
  ro.overwrite = settings.overwrite;
  ro.inputs = inputs;
  ro.queueDepth = settings.queueDepth;
  ro.syncEveryFrames = settings.syncFrames;
  ro.syncEverySeconds = settings.syncSeconds;
  FLAME_TRY(writer.open(settings.out, info, ro));

  RecorderGate gate(writer, settings.keepIncomplete, settings.frames);
  std::optional<Acquisition> own;
  Acquisition* acq = running;
  SourceStats base;                   // the source's counters when the recorder joined (zero for a source started here)
  std::vector<FrameConsumer*> added;  // the hooks' consumers that joined a running acquisition here
  if (joining) {
    for (FrameConsumer* c : hooks.consumers)
      if (acq->addConsumer(*c)) added.push_back(c);  // one that was there already stays
    base = source.stats();
    acq->addConsumer(gate);
  } else {
    acq = &own.emplace(source);
    acq->addConsumer(gate);
    for (FrameConsumer* c : hooks.consumers) acq->addConsumer(*c);
    // The other consumers see the same frames, where every frame offered counts towards the limit.
    if (settings.keepIncomplete) acq->setFrameLimit(settings.frames);
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (!joining) {
    Status started = acq->start();
    if (!started) {
      // Nothing was recorded: the recording just made goes, rather than staying as an empty one
      // that would stand in the way of the next attempt under the same name.
      if (Status gone = writer.discard(); !gone) return Error{started.error() + "; " + gone.error()};
      return Error{started.error()};
    }
  }

  RecordSummary summary;
  summary.source = si;
  // A line trigger's rate is the outside world's: nothing to hold the camera's rate against.
  summary.requestedFps = si.trigger.mode == TriggerMode::External ? 0.0 : info.fps;
  summary.trigger = si.trigger;
  summary.triggerRate = software ? triggerRate : 0.0;
  const double softwareTimeoutS = settings.triggerTimeoutS.value_or(RecordSettings::kDefaultTriggerTimeoutS);
  TriggerLedger ledger(softwareTimeoutS);
  // A line trigger with a timeout: the moment the last frame came (the start before the first).
  // (A plain flag and value: GCC 12's -Wmaybe-uninitialized misreads an optional copied here.)
  const bool lineTimeout = si.trigger.mode == TriggerMode::External && settings.triggerTimeoutS.has_value();
  const double lineTimeoutS = lineTimeout ? *settings.triggerTimeoutS : 0.0;
  uint64_t producedAtLastFrame = 0;
  // The frames the camera produced since the recorder began: each answers a trigger (received,
  // whole or not, or lost on the way and counted as a transport or pipeline drop).
  auto produced = [&] {
    const SourceStats s = since(source.stats(), base);
    return s.received + s.dropped();
  };
  summary.pixelFormatChosen = settings.pixelFormat.empty();
  summary.pixelFormatOnly = source.capabilities().pixelFormats.size() <= 1;
  std::vector<ConsumerStats> left;  // the recorder's and the hooks' counters, once they left a running acquisition
  auto fill = [&] {
    summary.sourceStats = since(source.stats(), base);
    summary.received = gate.received();
    summary.written = writer.written();
    summary.incomplete = writer.incompleteWritten();
    summary.incompleteDropped = gate.dropped();
    summary.measuredFps = writer.measuredFps();
    summary.fpsClock = writer.measuredClock();
    summary.recorderDrops = writer.dropped();
    summary.bytes = writer.bytesWritten();
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    summary.consumers = left.empty() ? acq->consumerStats() : left;
    summary.triggers = ledger.counts();
  };
  const double limitS = settings.seconds;
  // How it ended, for recording.json (a write error of the writer's own overrides it on close).
  std::string reason = kStopEndOfInput, detail;
  auto lastCheckpoint = t0;
  using Clock = std::chrono::steady_clock;
  const auto period =
      software ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / triggerRate))
               : Clock::duration::zero();
  auto nextTrigger = t0;
  auto lastFrameAt = t0;
  bool triggering = software;  // false once --frames N triggers are sent, or the time is up
  auto seconds = [](Clock::duration d) { return std::chrono::duration<double>(d).count(); };
  while (true) {
    auto now = Clock::now();
    const bool timeUp = limitS > 0 && seconds(now - t0) >= limitS;
    if (software) {
      ledger.update(produced(), now);
      if (timeUp) triggering = false;
      if (triggering && now >= nextTrigger) {
        if (Status st = source.softwareTrigger(); !st) {
          summary.ended = st;
          reason = kStopCameraLost;
          detail = st.error();
          break;
        }
        ledger.sent(now);
        // On schedule, t0 + k / rate; a trigger that went out late does not bring on a burst.
        nextTrigger += period;
        if (nextTrigger + period < now) nextTrigger = now;
        if (settings.frames > 0 && ledger.counts().sent >= settings.frames) triggering = false;
      }
    }
    // At the time limit, the triggers sent are given their timeout to be answered.
    if (timeUp && ledger.counts().pending == 0) {
      reason = kStopDuration;
      break;
    }
    now = Clock::now();
    double wait = 0.1;
    if (limitS > 0 && !timeUp) wait = std::min(wait, limitS - seconds(now - t0));
    if (triggering) wait = std::min(wait, seconds(nextTrigger - now));
    if (lineTimeout) wait = std::min(wait, lineTimeoutS - seconds(now - lastFrameAt));
    if (ledger.counts().pending > 0) wait = std::min(wait, seconds(ledger.nextDeadline() - now));
    if (wait > 0) gate.waitFor(wait);
    if (std::optional<Status> end = acq->ended(); end && !*end) {
      summary.ended = *end;
      reason = kStopCameraLost;
      detail = end->error();
      break;
    }
    if (gate.limitReached()) {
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
    // A replay that ended by itself, short of the limit.
    if (acq->ended() || !source.running()) break;
    // --frames N software triggers all sent, each answered or missed: fewer frames than N.
    if (software && !triggering && settings.frames > 0) {
      ledger.update(produced());
      if (ledger.counts().pending == 0) {
        const TriggerCounts c = ledger.counts();
        reason = kStopTriggersSent;
        detail = std::to_string(c.sent) + " software triggers sent, " + std::to_string(c.missed) +
                 " missed (no frame within " + formatNumber(softwareTimeoutS) + " s)";
        break;
      }
    }
    // A line trigger that went quiet for its timeout: the recording stops, whole, and says why.
    if (lineTimeout) {
      now = Clock::now();
      if (const uint64_t p = produced(); p != producedAtLastFrame) {
        producedAtLastFrame = p;
        lastFrameAt = now;
      } else if (seconds(now - lastFrameAt) >= lineTimeoutS) {
        reason = kStopTriggerTimeout;
        detail = "no frame on trigger " + si.trigger.describe() + " for " + formatNumber(lineTimeoutS) + " s (" +
                 std::to_string(producedAtLastFrame) + " before)";
        summary.ended = fail(si.uri + ": trigger timeout: " + detail);
        break;
      }
    }
    // About once a second recording.json gets the counters so far: a kill -9 leaves them, not zeros.
    now = Clock::now();
    if (now - lastCheckpoint >= std::chrono::seconds(1)) {
      lastCheckpoint = now;
      const TriggerCounts c = ledger.counts();
      writer.setTriggerCounts(c.sent, c.missed);
      (void)writer.checkpoint(gate.received(), since(source.stats(), base).dropped() + gate.dropped() + c.missed);
    }
    if (hooks.progress) {
      fill();
      hooks.progress(summary);
    }
  }
  if (joining) {
    // Leave the running acquisition: once removeConsumer() returns, no frame reaches the writer.
    if (auto stats = acq->removeConsumer(gate)) left.push_back(*stats);
    for (FrameConsumer* c : added)
      if (auto stats = acq->removeConsumer(*c)) left.push_back(*stats);
  } else {
    acq->stop();
  }
  // Every frame is in (the acquisition stopped or the recorder left it): the triggers still
  // waiting got no frame in the recording.
  if (software) {
    ledger.update(produced());
    ledger.closeOut();
  }
  fill();
  const SourceStats& ss = summary.sourceStats;
  writer.setStopReason(reason, detail);
  writer.setTriggerCounts(summary.triggers.sent, summary.triggers.missed);
  Status closed = writer.close(gate.received(), ss.dropped() + gate.dropped() + summary.triggers.missed);
  if (!closed && summary.ended.ok()) summary.ended = closed;
  fill();
  summary.stopReason = writer.stopReason();
  summary.stopDetail = writer.stopDetail();
  return summary;
}

}  // namespace flame::capture
