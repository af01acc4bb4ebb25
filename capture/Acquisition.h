// Acquisition: the pipeline from one source's thread to its consumers (recorder, analysis, preview).
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "capture/CaptureSource.h"

namespace flame::capture {

/// Something that receives frames from an Acquisition. offer() runs on the source's thread and must
/// not block: it keeps a reference (queue, latest slot) and returns; false means it dropped the frame.
class FrameConsumer {
 public:
  virtual ~FrameConsumer() = default;
  virtual std::string name() const = 0;
  virtual bool offer(const FrameRef& frame) = 0;
};

/// A consumer that sees every frame in order on its own worker thread, behind a bounded queue:
/// when the queue is full (or after finish() or discard()) the frame is dropped and counted (drops()). Every
/// frame offered is numbered, dropped ones too, so that process() knows how many frames the camera
/// sent before it (sequence()). Subclasses implement process().
class QueuedConsumer : public FrameConsumer {
 public:
  explicit QueuedConsumer(std::size_t depth = 16);
  ~QueuedConsumer() override;
  bool offer(const FrameRef& frame) final;
  /// Starts the worker thread; call before frames arrive. May follow finish() or discard().
  void startWorker();
  /// Processes what is queued, then joins the worker.
  void finish();
  /// Joins the worker once the frame it is processing is done; the frames still queued are dropped
  /// (back to their pool now) unprocessed and counted in drops().
  void discard();
  uint64_t processed() const { return processed_.load(); }
  uint64_t drops() const { return drops_.load(); }
  /// Frames offered so far, queued or dropped.
  uint64_t offered() const { return offered_.load(); }

 protected:
  /// Runs on the worker thread, once per frame, in order.
  virtual void process(const Frame& frame) = 0;
  /// Within process(): the number of the frame being processed among every frame offered (the
  /// first is 1; offered() when it was offered).
  uint64_t sequence() const { return sequence_; }

 private:
  void run();
  std::size_t depth_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::pair<FrameRef, uint64_t>> queue_;
  bool stopping_ = false;
  bool draining_ = true;
  std::thread worker_;
  uint64_t sequence_ = 0;  // the worker's own
  std::atomic<uint64_t> offered_{0};
  std::atomic<uint64_t> processed_{0};
  std::atomic<uint64_t> drops_{0};
};

/// Keeps only the newest frame, for a preview that renders at its own pace and skips the rest.
class LatestFrameConsumer : public FrameConsumer {
 public:
  std::string name() const override { return "preview"; }
  bool offer(const FrameRef& frame) override;
  /// The newest frame since the last take(), or an empty ref. Any thread.
  FrameRef take();
  uint64_t skipped() const { return skipped_.load(); }

 private:
  std::mutex mutex_;
  FrameRef latest_;
  std::atomic<uint64_t> skipped_{0};
};

/// Per-consumer counters.
struct ConsumerStats {
  std::string name;
  uint64_t offered = 0;
  uint64_t dropped = 0;
};

/// Runs a source and fans each frame out to the consumers. The consumers are borrowed and must
/// outlive the acquisition (or their removal). Threading: start/stop/wait from the control thread;
/// consumers are offered frames on the source's thread, in the order they were added.
/// Consumers may be added and removed at any time, also while frames flow (a recorder joining the
/// live view), from any thread but the source's own: a consumer added is offered every frame that
/// arrives after addConsumer() returns (it may see the one being delivered at that moment), and
/// once removeConsumer() returns it is offered no other frame. Delivery holds a mutex that only
/// addConsumer()/removeConsumer()/consumerStats() also take, so offer() must not call them.
class Acquisition {
 public:
  explicit Acquisition(CaptureSource& source);
  ~Acquisition();

  /// Adds a consumer, before start() or while running. A consumer already added is left as it is
  /// (returns false): it is never offered a frame twice.
  bool addConsumer(FrameConsumer& consumer);
  /// Removes a consumer and returns its counters (offered since it was added, dropped); nullopt
  /// when it is not a consumer of this acquisition. When it returns, the consumer's offer() is not
  /// running and will not be called again.
  std::optional<ConsumerStats> removeConsumer(FrameConsumer& consumer);
  CaptureSource& source() const { return source_; }
  /// Deliver at most `n` frames (0: no limit); set before start() for an exact count.
  void setFrameLimit(uint64_t n) { limit_ = n; }
  Status start();
  /// Stops the source; returns once no consumer will be offered another frame.
  void stop();
  /// Blocks until the source ends by itself, `maxFrames` frames were delivered (0: the limit set by
  /// setFrameLimit, if any), or `timeoutS` passes (≤ 0: no limit). Returns the source's end status
  /// (ok when a limit was reached).
  Status wait(uint64_t maxFrames = 0, double timeoutS = 0.0);

  uint64_t delivered() const { return delivered_.load(); }
  /// The source's end status once it ended by itself (ok: end of a replay; an Error: camera lost),
  /// or nullopt while it runs (or was stopped). Does not wait.
  std::optional<Status> ended() const;
  std::vector<ConsumerStats> consumerStats() const;
  SourceStats sourceStats() const { return source_.stats(); }

 private:
  void onFrame(FrameRef frame);
  void onEnd(Status why);

  // One consumer with its counters; allocated by addConsumer() (never on the source's thread).
  struct Slot {
    FrameConsumer* consumer = nullptr;
    std::atomic<uint64_t> offered{0};
    std::atomic<uint64_t> dropped{0};
  };

  CaptureSource& source_;
  mutable std::mutex consumersMutex_;  // held by onFrame() for one frame's delivery
  std::vector<std::unique_ptr<Slot>> consumers_;
  std::atomic<uint64_t> delivered_{0};
  std::atomic<uint64_t> limit_{0};
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool ended_ = false;
  bool limitReached_ = false;
  Status endStatus_;
};

}  // namespace flame::capture
