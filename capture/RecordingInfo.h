// RecordingInfo and FrameRecord: the metadata of a .flrec recording (docs/recording-format.md).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "capture/CaptureSource.h"
#include "capture/Frame.h"
#include "capture/Result.h"

namespace flame::capture {

inline constexpr int kRecordingFormatVersion = 1;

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
  double fps = 0.0;
  std::string startTime;     ///< ISO 8601 UTC, e.g. "2026-12-15T10:00:00.123Z"
  std::string calibration;   ///< path of the dark calibration the frames were taken with, or ""
  std::string compression = "none";  ///< "none" or "deflate"
  uint64_t framesReceived = 0;
  uint64_t framesDropped = 0;
  uint64_t framesWritten = 0;
  bool complete = false;     ///< false until the writer closed the recording cleanly
  std::string stopReason;    ///< why the recording ended early (disk full, camera lost), or ""

  nlohmann::json toJson() const;
  static Result<RecordingInfo> fromJson(const nlohmann::json& j, const std::string& file);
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
