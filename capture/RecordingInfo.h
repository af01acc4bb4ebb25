// RecordingInfo and FrameRecord: the metadata of a .flrec recording (docs/recording-format.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "capture/CaptureSource.h"
#include "capture/Frame.h"
#include "capture/Result.h"

namespace flame::capture {

inline constexpr int kRecordingFormatVersion = 1;

/// recording.json's stop_reason: how a recording ended. Written "interrupted" when it opens (so a
/// recording whose writer was killed says so), then one of the others when it is closed.
inline constexpr const char* kStopInterrupted = "interrupted";  ///< never closed (kill -9, power cut)
inline constexpr const char* kStopFrameCount = "frame_count";   ///< the --frames limit was reached
inline constexpr const char* kStopDuration = "duration";        ///< the --seconds limit was reached
/// software triggers: every trigger of --frames N was sent, and each answered or missed (fewer pages)
inline constexpr const char* kStopTriggersSent = "triggers_sent";
/// a line trigger: no frame came for --trigger-timeout S (stop_detail says how long, on which line)
inline constexpr const char* kStopTriggerTimeout = "trigger_timeout";
inline constexpr const char* kStopEndOfInput = "end_of_input";  ///< the source or the writer's input ran out
inline constexpr const char* kStopRequested = "requested";      ///< stopped by the user (the studio's Stop)
inline constexpr const char* kStopSignal = "signal";            ///< SIGINT, SIGTERM or SIGHUP (stop_detail names it)
inline constexpr const char* kStopCameraLost = "camera_lost";   ///< the source failed (stop_detail: its error)
inline constexpr const char* kStopDiskFull = "disk_full";       ///< no space left, or quota exceeded
inline constexpr const char* kStopFileTooLarge = "file_too_large";  ///< the file-size limit (RLIMIT_FSIZE)
inline constexpr const char* kStopWriteError = "write_error";       ///< any other write failure

/// recording.json's "trigger": what started the frames; for software triggers, the rate they were
/// sent at, how many were sent and how many no frame came for (missed, counted in frames_dropped).
struct TriggerRecord {
  TriggerSettings settings;
  double rate = 0.0;  ///< software: triggers per second (0 otherwise)
  uint64_t sent = 0;
  uint64_t missed = 0;
  bool operator==(const TriggerRecord&) const = default;
};

/// recording.json's "auto_exposure": what the auto exposure settled on before the first frame was
/// recorded (flamectl record --auto-exposure); the recording holds that setting throughout.
struct AutoExposureNote {
  bool used = false;          ///< false: no auto exposure ran (the key is absent)
  double target = 0.0;        ///< "target": the robust peak asked for, fraction of full scale
  std::string state;          ///< "state": "converged" or "at-limit"
  uint64_t framesNeeded = 0;  ///< "frames_needed"
  uint64_t framesSeen = 0;    ///< "frames_seen": frames it looked at before recording began
  double peak = 0.0;          ///< "peak": the flame's robust peak at the setting, fraction of full scale
  double exposureUs = 0.0;    ///< "exposure_us"
  double gainDb = 0.0;        ///< "gain_db"
};

/// recording.json.
struct RecordingInfo {
  int formatVersion = kRecordingFormatVersion;
  std::string backend;
  std::string deviceId;
  std::string model;
  std::string serial;
  std::string pixelFormat;
  int bitDepth = 12;
  int width = 0;
  int height = 0;
  Roi roi;
  /// "binning" and "decimation": {"h", "v"}, as the camera read them back ({1, 1}: off, and in files
  /// written before the fields existed).
  PixelFactor binning;
  PixelFactor decimation;
  double fps = 0.0;                  ///< the rate asked of the source (or its nominal rate): "fps" in recording.json
  double fpsMeasured = 0.0;          ///< the rate the frames arrived at (0: unknown, fewer than 2 frames)
  std::string fpsClock;              ///< whose timestamps measured it: "device", "host" or "" (unknown)
  std::string startTime;             ///< ISO 8601 UTC, e.g. "2026-12-15T10:00:00.123Z"
  std::string calibration;           ///< path of the dark calibration the frames were taken with, or ""
  std::string compression = "none";  ///< "none" or "deflate"
  uint64_t framesReceived = 0;
  uint64_t framesDropped = 0;
  uint64_t framesWritten = 0;
  uint64_t framesIncomplete = 0;          ///< of the pages written, those whose status is not complete
  std::string incompleteFrames = "keep";  ///< "keep": frames that arrived in part are recorded; "drop": not
  /// What started the frames; absent for sources without triggers (replays) and in files written
  /// before the field existed, which free-ran.
  std::optional<TriggerRecord> trigger;
  bool complete = false;  ///< false until the writer closed the recording cleanly
  /// How the recording ended (stop_reason): one of the kStop… codes below; "" only in a
  /// recording.json written before the field existed.
  std::string stopReason;
  std::string stopDetail;  ///< the message behind it (the error, the signal), or "" (stop_detail)
  AutoExposureNote autoExposure;

  /// Ended before its limit or its input ran out: a signal, the user, the camera, the disk.
  bool endedEarly() const;

  nlohmann::json toJson() const;
  static Result<RecordingInfo> fromJson(const nlohmann::json& j, const std::string& file);
};

/// The delivered frame rate of a run of frames: (n − 1) frames over the span between the first and
/// the last timestamp, by the camera's clock when every frame has an increasing device timestamp,
/// by the host's otherwise (a camera without a clock reports 0 throughout). Feed frames in arrival order.
class FrameRateMeter {
 public:
  void add(const FrameInfo& info);
  /// 0 when fewer than two frames or no time passed.
  double fps() const;
  /// "device", "host", or "" when fps() is 0.
  std::string clock() const;
  uint64_t frames() const { return n_; }

 private:
  uint64_t n_ = 0;
  bool deviceOk_ = true;
  int64_t firstDevice_ = 0, lastDevice_ = 0, firstHost_ = 0, lastHost_ = 0;
};

/// One line of frames.jsonl.
struct FrameRecord {
  uint64_t index = 0;
  FrameInfo info;

  nlohmann::json toJson() const;
  static Result<FrameRecord> fromJson(const nlohmann::json& j, const std::string& where);
};

/// Now as ISO 8601 UTC with milliseconds.
std::string isoTimeNow();

}  // namespace flame::capture
