// Synthetic frames and recordings for tests that must not depend on the fixture simulator, the
// frame ids a recording holds, a consumer that notes the ids it is offered, and a video's frames.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "capture/Acquisition.h"
#include "capture/Frame.h"
#include "capture/RecordingWriter.h"

namespace flame::test {

/// A deterministic 16-bit frame with values in [0, 2^bits − 1]: a moving blob over seeded noise.
capture::Frame syntheticFrame(int width, int height, uint64_t index, int bits = 12, uint64_t seed = 1);

/// Writes a recording of `count` synthetic frames; `ids` overrides the frame ids (gaps) when given.
void writeSyntheticRecording(const std::string& dir, int width, int height, std::size_t count, double fps = 40.0,
                             const std::vector<uint64_t>& ids = {}, bool deflate = false);

/// The frame id of every page of the recording at `path`, in page order (a failed expectation and
/// none when it does not open).
std::vector<uint64_t> recordedIds(const std::string& path);

/// True when `ids` is a non-empty run of consecutive ids (no frame lost between them).
bool consecutive(const std::vector<uint64_t>& ids);

/// A consumer that notes the id of every frame it is offered, from any thread; set `removed` once
/// it is taken off an acquisition and `lateFrames` counts the frames offered after that.
class IdLog : public capture::FrameConsumer {
 public:
  explicit IdLog(std::string name = "ids") : name_(std::move(name)) {}
  std::string name() const override { return name_; }
  bool offer(const capture::FrameRef& frame) override {
    if (removed.load()) lateFrames.fetch_add(1);
    std::lock_guard lock(mutex_);
    ids_.push_back(frame->info.frameId);
    return true;
  }
  std::vector<uint64_t> ids() const {
    std::lock_guard lock(mutex_);
    return ids_;
  }
  std::size_t count() const {
    std::lock_guard lock(mutex_);
    return ids_.size();
  }
  std::atomic<bool> removed{false};
  std::atomic<uint64_t> lateFrames{0};

 private:
  std::string name_;
  mutable std::mutex mutex_;
  std::vector<uint64_t> ids_;
};

/// Every frame of a video, decoded by ffmpeg into PNGs in `dir` and read back (8-bit, channel
/// order BGR as OpenCV reads them); a test failure when ffmpeg fails.
std::vector<cv::Mat> decodeVideoFrames(const std::string& video, const std::string& dir);

}  // namespace flame::test
