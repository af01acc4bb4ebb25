// RecordingWriter: writes a .flrec recording on its own thread behind a bounded queue.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "capture/Acquisition.h"
#include "capture/FramePool.h"
#include "capture/RecordingInfo.h"
#include "capture/Result.h"

namespace flame::capture {

struct RecordingOptions {
  bool deflate = false;         ///< compress pages with deflate (slower, smaller)
  std::size_t queueDepth = 64;  ///< frames waiting for the disk before new ones are dropped
  bool overwrite = false;       ///< replace an existing recording of the same name (never anything else)
  /// Power-loss durability: frames.tif and frames.jsonl are flushed to the disk (fdatasync) once
  /// syncEveryFrames pages or syncEverySeconds seconds have been written since the last flush,
  /// whichever comes first, so that a power cut loses at most that much of a recording (a kill
  /// loses nothing: the kernel has the pages). 0 turns a rule off; both 0: the files are flushed
  /// only at close(). The default, once a second whatever the rate, costs nothing at 40 fps and
  /// 5 % at disk speed; a flush every 40 pages cost 23-30 % of the throughput at ~400 frames/s of
  /// 2 MB (bench/recording_bench).
  uint64_t syncEveryFrames = 0;
  double syncEverySeconds = 1.0;
  /// Files and folders the writer's caller reads: the recording must not be one, lie inside one or
  /// hold one (capture::checkReplaceable).
  std::vector<std::string> inputs;
};

/// Threading: open(), close() and counters from the control thread; push() from the source's
/// thread (never blocks), or enqueue() from the control thread (waits for room); pages are written on the writer's own
/// thread. Frames are written in push order. When the queue is full, push() drops the frame and counts it. On a write
/// error (disk full, I/O error) the writer stops, keeps what was written readable, and reports the error from error()
/// and close(). Frames already in the queue on close() are written before it returns.
class RecordingWriter : public FrameConsumer {
 public:
  RecordingWriter();
  ~RecordingWriter() override;
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Creates DIR.flrec/ (the folder must not exist unless overwrite, and then must be a recording
  /// that is none of options.inputs: the output policy) and writes recording.json
  /// marked incomplete. `info` gives source, geometry and fps; counters are the writer's own.
  Status open(const std::string& dir, const RecordingInfo& info, const RecordingOptions& options = {});
  /// Queues a frame; false when it was dropped (queue full or writer stopped by an error).
  bool push(const FrameRef& frame);
  /// FrameConsumer: the recorder in an Acquisition (same as push()).
  std::string name() const override { return "recorder"; }
  bool offer(const FrameRef& frame) override { return push(frame); }
  /// Queues a frame as push() does, but waits while the queue is full instead of dropping it: for
  /// a producer that makes frames as fast as it can (synth, convert), whose rendering or reading
  /// then overlaps the writer's disk writes. The writer's error, once it has one, is returned.
  Status enqueue(const FrameRef& frame);
  /// Writes a frame synchronously on the calling thread (tools, tests, the fixture generator).
  Status write(const Frame& frame);
  /// How the recording ended, for recording.json's stop_reason and stop_detail (a kStop… code of
  /// RecordingInfo.h), set before close(). A write error of the writer's own overrides it
  /// (disk_full, file_too_large, write_error); without either, close() writes end_of_input.
  void setStopReason(std::string reason, std::string detail = {});
  /// The software triggers sent and missed so far, for recording.json's "trigger" (which the
  /// RecordingInfo given to open() must hold); written by the next checkpoint() or close().
  void setTriggerCounts(uint64_t sent, uint64_t missed);
  /// Rewrites recording.json, still marked incomplete and "interrupted", with the counters so far,
  /// so that a recording whose process is killed holds counts up to its last checkpoint rather
  /// than zeros. Control thread; the session calls it about once a second.
  Status checkpoint(uint64_t framesReceived, uint64_t framesDroppedUpstream);
  /// Drains the queue, writes the final recording.json and closes. `framesReceived` and
  /// `framesDroppedUpstream` (transport and pipeline drops before the writer) go into recording.json.
  Status close(uint64_t framesReceived = 0, uint64_t framesDroppedUpstream = 0);
  /// Undoes open() for a recording that never began (its source failed to start): stops the
  /// writer and removes the files and the folders that this open() created, and nothing else: a
  /// folder that already existed above the recording stays. Refused (and the recording left to
  /// close()) once a frame has been written or queued.
  Status discard();

  uint64_t written() const { return written_.load(); }
  /// Pages written whose frame status is not complete.
  uint64_t incompleteWritten() const { return incompleteWritten_.load(); }
  /// The rate of the frames offered so far (pushed, dropped or not, and written): see
  /// FrameRateMeter. Goes into recording.json as fps_measured / fps_clock. Any thread.
  double measuredFps() const;
  std::string measuredClock() const;
  uint64_t dropped() const { return dropped_.load(); }
  uint64_t bytesWritten() const { return bytes_.load(); }
  /// Flushes of frames.tif and frames.jsonl to the disk during the recording (the sync policy of
  /// RecordingOptions; the one at close() not counted).
  uint64_t syncs() const { return syncs_.load(); }
  /// Empty while all is well; the first write error otherwise.
  std::string error() const;
  bool failed() const { return failed_.load(); }
  /// recording.json's stop_reason and stop_detail as last written ("interrupted" until close()).
  /// Control thread.
  const std::string& stopReason() const { return info_.stopReason; }
  const std::string& stopDetail() const { return info_.stopDetail; }
  const std::string& path() const { return dir_; }

 private:
  class Tiff;
  void run();
  /// Stops the writer thread once it has written what is queued (close() and discard()). With
  /// `onlyIfEmpty`, nothing is stopped and false returned when a frame was written, is queued or is
  /// being written: checked under the lock that stops it, so none slips in between.
  bool stopWorker(bool onlyIfEmpty = false);
  Status writePage(const Frame& frame);
  /// The sync policy, after each page: flushes both files when a rule of RecordingOptions is due.
  Status syncIfDue();
  Status writeInfo(bool complete);
  void setError(const std::string& message);
  /// frames.reserve: kReserveBytes allocated at open and removed at close, before the final
  /// recording.json is written, so that a full disk still lets the recording close. (Named
  /// frames.* so a killed recording that still holds it is recognised as a recording.)
  void reserveSpace();
  void releaseSpace();
  static constexpr const char* kReserveFile = "frames.reserve";
  static constexpr long kReserveBytes = 64 * 1024;
  std::string reserve_;

  std::string dir_;
  std::vector<std::string> createdDirs_;  // the folders open() created, the recording's own first
  RecordingInfo info_;
  RecordingOptions options_;
  std::unique_ptr<Tiff> tiff_;
  int jsonlFd_ = -1;

  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<FrameRef> queue_;
  bool stopping_ = false;
  bool busy_ = false;  // the writer thread is writing a page it has taken off the queue
  std::thread thread_;

  std::atomic<uint64_t> written_{0};
  std::atomic<uint64_t> incompleteWritten_{0};
  mutable std::mutex meterMutex_;  // push() (source thread) and write() feed it; counters read it
  FrameRateMeter meter_;
  std::atomic<uint64_t> dropped_{0};
  std::atomic<uint64_t> bytes_{0};
  std::atomic<uint64_t> syncs_{0};
  uint64_t pagesSinceSync_ = 0;                       // writer thread (or write()'s caller)
  std::chrono::steady_clock::time_point lastSync_{};  // likewise
  std::atomic<bool> failed_{false};
  mutable std::mutex errorMutex_;
  std::string error_;
  std::string errorReason_;  // the stop_reason of error_ (disk_full, file_too_large, write_error)
  std::string stopReason_, stopDetail_;
  bool open_ = false;
};

}  // namespace flame::capture
