// RecordingSession: record N frames or S seconds from a source URI or from a source already open (and streaming) —
// shared by flamectl and the studio.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "capture/Acquisition.h"
#include "capture/AutoExposure.h"
#include "capture/CaptureSource.h"
#include "capture/RecordingInfo.h"
#include "capture/RecordingWriter.h"
#include "capture/TriggerLedger.h"

namespace flame::capture {

struct RecordSettings {
  /// URI, see openSource(). Recording from an open source: the URI it was opened with (its
  /// sourceFile() is never written over), or "" for the source's own info().uri.
  std::string source;
  std::string out;       ///< NAME.flrec
  uint64_t frames = 0;   ///< stop after this many frames recorded, incomplete ones dropped not counted (0: seconds)
  double seconds = 0.0;  ///< or after this long
  // Controls: applied before the frames start; a source already streaming keeps its settings, so
  // there a control that differs from what it streams with is refused, naming the option.
  std::optional<double> fps;
  std::optional<double> exposureUs;
  std::optional<double> gainDb;
  std::optional<Roi> roi;
  std::string pixelFormat;
  /// --binning and --decimation: set before the ROI (whose coordinates are in the pixels that
  /// result); the frame size the camera then reports is the recording's.
  std::optional<PixelFactor> binning;
  std::optional<PixelFactor> decimation;
  /// What starts the frames (--trigger, --trigger-activation), set last; unset leaves the source's own.
  std::optional<TriggerSettings> trigger;
  /// When the source is in software-trigger mode, the recorder sends the triggers, this many a
  /// second (--trigger-rate; unset: `fps`, else the source's nominal rate), and with `frames` N it
  /// sends N. Each frame the camera produces answers the oldest waiting trigger; a trigger with no
  /// frame for triggerTimeoutS (unset: 1 s) is missed, and counts as a drop (TriggerLedger).
  std::optional<double> triggerRate;
  /// --trigger-timeout, in (0, kMaxTriggerTimeoutS] s. Software triggers: the time a trigger may go
  /// unanswered before it is missed (unset: 1 s). A line trigger: no frame for this long, from the
  /// start or since the last frame, stops the recording (closed, whole) with stop_reason
  /// trigger_timeout and summary.ended an Error saying so; unset, a line trigger waits for its
  /// frames until the --frames or --seconds limit, or until cancelled. Free-run: refused.
  std::optional<double> triggerTimeoutS;
  static constexpr double kDefaultTriggerTimeoutS = 1.0;
  static constexpr double kMaxTriggerTimeoutS = 3600.0;
  std::string calibration;  ///< dark calibration path noted in recording.json
  bool deflate = false;
  bool overwrite = false;
  /// Replays: pace at the recorded rate (false: as fast as the disk takes). Used when record()
  /// opens the source; an open source keeps the pace it was opened with.
  bool realtime = true;
  /// Frames that arrived only in part: recorded with their status and missing lines (true,
  /// --incomplete keep), or dropped and counted as dropped (false, --incomplete drop). An open
  /// source delivers what it was opened to deliver (SourceOptions::keepIncomplete); false drops the
  /// incomplete ones it delivers.
  bool keepIncomplete = true;
  /// Power-loss durability: the written frames are flushed to the disk every syncFrames pages or
  /// syncSeconds seconds, whichever comes first (0 turns a rule off): RecordingOptions.
  uint64_t syncFrames = 0;
  double syncSeconds = 1.0;
  /// Auto exposure (flamectl record --auto-exposure): before the first frame is recorded, the
  /// controller runs on the streaming source until it settles (converged, or at a limit) within
  /// autoExposureMaxFrames frames; the recording then holds that setting throughout (a dark and the
  /// fit need one exposure), and recording.json notes it ("auto_exposure"). Its ranges are filled
  /// from the source (autoExposureOptionsFor); exposureUs and gainDb above are where it starts.
  /// Not for a source already streaming.
  std::optional<AutoExposureOptions> autoExposure;
  cv::Mat autoExposureMask;              ///< hot pixels it ignores (a dark's hotMask), or empty
  uint64_t autoExposureMaxFrames = 200;  ///< not settled after this many frames: an error, nothing recorded
  AutoExposureNote autoExposureNote;     ///< written to recording.json as it is (record() fills it after settling)
  std::size_t poolSize = 32;             ///< buffers of the source's FramePool, when record() opens it
  std::size_t queueDepth = 64;

  /// One-line error naming the option at fault. `sourceRequired`: false for an open source.
  Status check(bool sourceRequired = true) const;
  /// What openSource() is asked for: realtime pacing, the pool size, incomplete frames kept.
  SourceOptions sourceOptions() const;
};

/// What a recording received and wrote. received, written, incomplete and dropped() are the numbers
/// recording.json holds (frames_received, frames_written, frames_incomplete, frames_dropped).
struct RecordSummary {
  SourceInfo source;
  SourceStats sourceStats;  ///< the source's own counters (they may include frames past the limit)
  uint64_t received = 0;    ///< frames that reached the recorder
  uint64_t written = 0;
  uint64_t incomplete = 0;         ///< pages written whose frame arrived in part
  uint64_t incompleteDropped = 0;  ///< frames that arrived in part, dropped (keepIncomplete false)
  uint64_t recorderDrops = 0;
  double requestedFps = 0.0;       ///< --fps, else the source's nominal rate (0: unknown)
  double measuredFps = 0.0;        ///< the rate the frames arrived at (0: unknown)
  std::string fpsClock;            ///< "device" or "host"
  bool pixelFormatChosen = false;  ///< no pixel format was asked for: the source chose (the deepest it offers)
  bool pixelFormatOnly = false;    ///< the source offers no other format (a replay, a video): nothing was chosen
  TriggerSettings trigger;         ///< what started the frames (the source's, read back)
  double triggerRate = 0.0;        ///< software triggers: the rate they were sent at
  TriggerCounts
      triggers;  ///< software triggers sent, answered and missed (every pending one counted missed at the end)
  std::vector<ConsumerStats> consumers;
  AutoExposureNote autoExposure;  ///< what the auto exposure settled on (used: false without one)
  double seconds = 0.0;
  uint64_t bytes = 0;
  /// Why the recording ended before its limit (camera lost, disk full), or ok.
  Status ended;
  /// How it ended, as recording.json's stop_reason and stop_detail say (kStop… in RecordingInfo.h).
  std::string stopReason, stopDetail;
  uint64_t dropped() const { return sourceStats.dropped() + recorderDrops + incompleteDropped + triggers.missed; }
  /// True when the source delivered less than 95 % of the rate asked for.
  bool rateShort() const { return requestedFps > 0 && measuredFps > 0 && measuredFps < 0.95 * requestedFps; }
};

struct RecordHooks {
  /// More consumers to feed alongside the recorder (analysis, preview), for as long as the
  /// recording lasts. Borrowed.
  std::vector<FrameConsumer*> consumers;
  /// Set to true from any thread to stop early (Ctrl-C, the studio's Stop button).
  const std::atomic<bool>* cancel = nullptr;
  /// The stop_reason a cancel is recorded with ("requested"; flamectl: "signal"), and the detail
  /// (asked when the cancel is seen; flamectl names the signal).
  std::string cancelReason = kStopRequested;
  std::function<std::string()> cancelDetail;
  /// Called about every 100 ms on the calling thread with the frames written so far.
  std::function<void(const RecordSummary&)> progress;
};

/// Records as the settings say. Returns an Error when nothing could be recorded (bad source,
/// refused setting, folder exists); otherwise a summary whose `ended` says whether the recording
/// stopped early — in which case the recording on disk is still whole and readable up to there.
/// Opens settings.source, records from it (the form below) and closes it.
Result<RecordSummary> record(const RecordSettings& settings, const RecordHooks& hooks = {});

/// Records from a source that is already open, without closing or reopening it; it is left open
/// (and, with `running`, streaming) as it was found. Call from the source's control thread.
/// - `running` null: the source must be stopped; the controls are applied, the source is started
///   under an Acquisition of record()'s own and stopped when the recording ends.
/// - `running` the Acquisition the source streams under (the live view): the recorder joins it as
///   one more consumer and leaves it at the end, so the recording's first frame is the one after
///   the last frame its other consumers saw before the call, at most (no frame is lost at the
///   switch), and they go on seeing every frame. A control that differs from what the source
///   streams with is refused (stop the stream to change it); the counters in the summary and in
///   recording.json count from the moment the recorder joined.
/// Errors name the source or the option.
Result<RecordSummary> record(CaptureSource& source, Acquisition* running, const RecordSettings& settings,
                             const RecordHooks& hooks = {});

/// Applies the optional controls of `settings` to an open source; the first refusal is returned.
Status applyControls(CaptureSource& source, const RecordSettings& settings);
/// For a source that is streaming: ok when every control `settings` asks for is what the source
/// streams with already (info()), else an error naming the option, the value asked and the value
/// it streams with.
Status checkStreamingControls(const CaptureSource& source, const RecordSettings& settings);

}  // namespace flame::capture
