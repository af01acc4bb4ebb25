// RecordingReader: opens and validates a .flrec recording and reads its frames.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "capture/FrameSequence.h"
#include "capture/RecordingInfo.h"

namespace flame::capture {

/// Validates recording.json, frames.jsonl and frames.tif against each other on open; a recording
/// that was not closed (the process was killed) opens with `interrupted()` true and holds every
/// frame whose metadata line is complete. Every error names the file at fault.
class RecordingReader : public FrameSequence {
 public:
  static Result<std::unique_ptr<RecordingReader>> open(const std::string& dir);
  ~RecordingReader() override;

  const RecordingInfo& info() const { return info_; }
  /// Metadata of every frame, in page order.
  const std::vector<FrameRecord>& frames() const { return records_; }
  /// True when the writer never closed the recording (kill -9, power loss).
  bool interrupted() const { return !info_.complete; }
  /// Frames missing from the frame-id sequence (gaps), counted from the metadata.
  uint64_t frameIdGaps() const;

  std::size_t size() const override { return records_.size(); }
  int width() const override { return info_.width; }
  int height() const override { return info_.height; }
  int bitDepth() const override { return info_.bitDepth; }
  double fps() const override { return info_.fps; }
  std::string path() const override { return dir_; }
  Status read(std::size_t index, Frame& out) override;

 private:
  RecordingReader() = default;
  class Pages;
  std::string dir_;
  RecordingInfo info_;
  std::vector<FrameRecord> records_;
  std::unique_ptr<Pages> pages_;
};

}  // namespace flame::capture
