// ReplaySource: plays a recording, TIFF stack, image folder or video through the CaptureSource interface.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "capture/CaptureSource.h"
#include "capture/FrameSequence.h"

namespace flame::capture {

/// A file played as if it were a camera: frames come from a FramePool on the source's own thread,
/// paced at the recorded rate (from device timestamps, else the nominal fps) or as fast as the pool
/// allows, optionally looping. Frame ids and metadata of a .flrec are kept as recorded (gaps stay
/// gaps); other inputs are numbered 0, 1, 2, … When the pool is empty (consumers hold every buffer)
/// a paced replay drops the frame and counts it, like a camera; an unpaced one waits.
class ReplaySource : public CaptureSource {
 public:
  static Result<std::unique_ptr<ReplaySource>> open(const std::string& path, const SourceOptions& options = {});
  ~ReplaySource() override;

  SourceInfo info() const override;
  SourceCapabilities capabilities() const override;
  Status setFrameRate(double fps) override;
  Status start(FrameHandler onFrame, EndHandler onEnd) override;
  void stop() override;
  bool running() const override { return running_.load(); }
  SourceStats stats() const override;

  const FrameSequence& sequence() const { return *sequence_; }

 private:
  ReplaySource() = default;
  void run();

  std::unique_ptr<FrameSequence> sequence_;
  SourceOptions options_;
  SourceInfo info_;
  std::vector<FrameInfo> recorded_;  // metadata of a .flrec; empty for other inputs
  std::unique_ptr<FramePool> pool_;
  FrameHandler onFrame_;
  EndHandler onEnd_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<bool> stopRequested_{false};
  std::mutex waitMutex_;
  std::condition_variable waitCv_;
  mutable std::mutex statsMutex_;
  SourceStats stats_;
};

}  // namespace flame::capture
