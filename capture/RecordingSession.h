// RecordingSession: open a source, apply its settings, and record N frames or S seconds — shared by flamectl and the
// studio.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "capture/Acquisition.h"
#include "capture/CaptureSource.h"
#include "capture/RecordingWriter.h"

namespace flame::capture {

struct RecordSettings {
  std::string source;    ///< URI, see openSource()
  std::string out;       ///< NAME.flrec
  uint64_t frames = 0;   ///< stop after this many frames (0: use seconds)
  double seconds = 0.0;  ///< or after this long
  std::optional<double> fps;
  std::optional<double> exposureUs;
  std::optional<double> gainDb;
  std::optional<Roi> roi;
  std::string pixelFormat;
  std::string calibration;  ///< dark calibration path noted in recording.json
  bool deflate = false;
  bool overwrite = false;
  bool realtime = true;  ///< replays: pace at the recorded rate (false: as fast as the disk takes)
  /// Frames that arrived only in part: recorded with their status and missing lines (true,
  /// --incomplete keep), or dropped and counted as dropped (false, --incomplete drop).
  bool keepIncomplete = true;
  std::size_t poolSize = 32;
  std::size_t queueDepth = 64;

  /// One-line error naming the option at fault.
  Status check() const;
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
  std::vector<ConsumerStats> consumers;
  double seconds = 0.0;
  uint64_t bytes = 0;
  /// Why the recording ended before its limit (camera lost, disk full), or ok.
  Status ended;
  /// How it ended, as recording.json's stop_reason and stop_detail say (kStop… in RecordingInfo.h).
  std::string stopReason, stopDetail;
  uint64_t dropped() const { return sourceStats.dropped() + recorderDrops + incompleteDropped; }
  /// True when the source delivered less than 95 % of the rate asked for.
  bool rateShort() const { return requestedFps > 0 && measuredFps > 0 && measuredFps < 0.95 * requestedFps; }
};

struct RecordHooks {
  /// More consumers to feed alongside the recorder (analysis, preview). Borrowed.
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
Result<RecordSummary> record(const RecordSettings& settings, const RecordHooks& hooks = {});

/// Applies the optional controls of `settings` to an open source; the first refusal is returned.
Status applyControls(CaptureSource& source, const RecordSettings& settings);

}  // namespace flame::capture
