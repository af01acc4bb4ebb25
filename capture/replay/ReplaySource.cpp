// ReplaySource: a thread that reads frames from disk into pool buffers and paces them like a camera.
#include "capture/replay/ReplaySource.h"

#include <algorithm>
#include <chrono>

#include "capture/RecordingReader.h"

namespace flame::capture {

namespace {
constexpr double kDefaultFps = 40.0;     // the studio's camera rate, for inputs that state none
constexpr std::size_t kUnpacedPool = 8;  // buffers of an unpaced replay: reading stays that far ahead

int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
}  // namespace

Result<std::unique_ptr<ReplaySource>> ReplaySource::open(const std::string& path, const SourceOptions& options) {
  if (options.poolSize < 2) return fail("replay:" + path + ": the frame pool needs at least 2 buffers");
  if (options.fps < 0) return fail("--fps: must not be negative");
  SequenceOptions seqOptions;
  seqOptions.bitDepth = options.bitDepth;
  auto seq = FrameSequence::open(path, seqOptions);
  if (!seq) return std::move(seq).takeError();
  std::unique_ptr<ReplaySource> s(new ReplaySource());
  s->sequence_ = std::move(seq).value();
  if (s->sequence_->size() == 0) return fail(path + ": holds no frames to replay");
  s->options_ = options;

  SourceInfo& info = s->info_;
  info.uri = "replay:" + path;
  info.backend = "replay";
  info.deviceId = path;
  info.model = "replay";
  info.pixelFormat = "Mono16";
  info.width = s->sequence_->width();
  info.height = s->sequence_->height();
  info.bitDepth = s->sequence_->bitDepth();
  info.fps = options.fps > 0 ? options.fps : (s->sequence_->fps() > 0 ? s->sequence_->fps() : kDefaultFps);
  if (auto* rec = dynamic_cast<RecordingReader*>(s->sequence_.get())) {
    // A recording replays as the camera that made it, with its metadata and frame-id gaps.
    const RecordingInfo& ri = rec->info();
    info.model = ri.model.empty() ? ri.backend : ri.model;
    info.serial = ri.serial;
    info.pixelFormat = ri.pixelFormat.empty() ? "Mono16" : ri.pixelFormat;
    info.roi = ri.roi;
    info.calibration = ri.calibration;
    for (const FrameRecord& r : rec->frames()) s->recorded_.push_back(r.info);
    if (!s->recorded_.empty()) {
      info.exposureUs = s->recorded_.front().exposureUs;
      info.gainDb = s->recorded_.front().gainDb;
    }
  }
  return s;
}

ReplaySource::~ReplaySource() { stop(); }

SourceInfo ReplaySource::info() const { return info_; }

SourceCapabilities ReplaySource::capabilities() const {
  SourceCapabilities c;
  c.pixelFormats = {info_.pixelFormat};
  c.bitDepths = {info_.bitDepth};
  c.maxWidth = info_.width;
  c.maxHeight = info_.height;
  c.frameRate = {0.1, 10000.0};
  c.triggerModes = {TriggerMode::FreeRun};
  return c;
}

Status ReplaySource::setFrameRate(double fps) {
  if (running_) return fail(info_.uri + ": stop the replay before changing its rate");
  if (!(fps >= 0.1 && fps <= 10000.0))
    return fail(info_.uri + ": frame rate " + std::to_string(fps) + " out of range [0.1, 10000]");
  info_.fps = fps;
  options_.fps = fps;
  return {};
}

SourceStats ReplaySource::stats() const {
  std::lock_guard lock(statsMutex_);
  return stats_;
}

Status ReplaySource::start(FrameHandler onFrame, EndHandler onEnd) {
  if (running_) return fail(info_.uri + ": already started");
  if (!onFrame) return fail(info_.uri + ": no frame handler");
  if (thread_.joinable()) thread_.join();
  if (!pool_) {
    // Unpaced, the replay waits for a free buffer instead of dropping a frame, so buffers beyond a
    // few only cost their setting up: FramePool touches each one (page faults: 32 buffers of 2 MB
    // took 0.24 s of `record --fast`'s start, docs/performance.md).
    const std::size_t buffers = options_.realtime ? options_.poolSize : std::min(options_.poolSize, kUnpacedPool);
    pool_ = std::make_unique<FramePool>(buffers, info_.width, info_.height);
  }
  onFrame_ = std::move(onFrame);
  onEnd_ = std::move(onEnd);
  {
    std::lock_guard lock(statsMutex_);
    stats_ = SourceStats{};
  }
  stopRequested_ = false;
  running_ = true;
  thread_ = std::thread([this] { run(); });
  return {};
}

void ReplaySource::stop() {
  {
    std::lock_guard lock(waitMutex_);
    stopRequested_ = true;
  }
  waitCv_.notify_all();
  if (thread_.joinable()) thread_.join();
  running_ = false;
}

void ReplaySource::run() {
  using clock = std::chrono::steady_clock;
  const std::size_t n = sequence_->size();
  const bool paced = options_.realtime;
  const double period = 1.0 / info_.fps;
  // Pace from the recorded device clock when there is one, else at the nominal rate.
  const bool useTimestamps = !recorded_.empty() && recorded_.front().deviceTimestampNs != 0 &&
                             recorded_.back().deviceTimestampNs > recorded_.front().deviceTimestampNs &&
                             options_.fps <= 0;
  const uint64_t idSpan = recorded_.empty() ? n : recorded_.back().frameId - recorded_.front().frameId + 1;
  Frame scratch;  // read target for frames that find no buffer, so the sequence still advances
  Status end;
  auto t0 = clock::now();
  double elapsed = 0.0;  // seconds of stream time since t0
  uint64_t lap = 0;
  bool finished = false;
  while (!finished && !stopRequested_) {
    for (std::size_t i = 0; i < n && !stopRequested_; ++i) {
      double due = elapsed;
      if (useTimestamps) {
        due = lap * (static_cast<double>(recorded_.back().deviceTimestampNs - recorded_.front().deviceTimestampNs) *
                         1e-9 +
                     period) +
              static_cast<double>(recorded_[i].deviceTimestampNs - recorded_.front().deviceTimestampNs) * 1e-9;
      }
      if (paced) {
        std::unique_lock lock(waitMutex_);
        waitCv_.wait_until(lock, t0 + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(due)),
                           [&] { return stopRequested_.load(); });
        if (stopRequested_) break;
      }
      elapsed = due + period;

      FrameRef ref = pool_->acquire();
      while (!ref && !paced && !stopRequested_) {
        // Unpaced replay waits for a consumer to return a buffer rather than dropping.
        std::unique_lock lock(waitMutex_);
        waitCv_.wait_for(lock, std::chrono::milliseconds(1), [&] { return stopRequested_.load(); });
        ref = pool_->acquire();
      }
      if (stopRequested_) break;
      Frame& target = ref ? *ref : scratch;
      Status st = sequence_->read(i, target);
      if (!st) {
        end = st;
        finished = true;
        break;
      }
      if (!recorded_.empty()) {
        target.info = recorded_[i];
        target.info.frameId += lap * idSpan;
      } else {
        target.info.frameId = lap * n + i;
        target.info.deviceTimestampNs = static_cast<int64_t>(due * 1e9);
      }
      target.info.hostTimestampNs = nowNs();
      {
        std::lock_guard lock(statsMutex_);
        if (i > 0 && !recorded_.empty()) stats_.droppedTransport += recorded_[i].frameId - recorded_[i - 1].frameId - 1;
        if (!ref) {
          ++stats_.droppedPipeline;
          continue;
        }
        ++stats_.received;
        if (target.info.status != FrameStatus::Complete) ++stats_.incomplete;
      }
      onFrame_(std::move(ref));
    }
    if (finished || stopRequested_) break;
    if (!options_.loop) finished = true;
    ++lap;
  }
  bool byItself = !stopRequested_;
  running_ = false;
  if (byItself && onEnd_) onEnd_(end);
}

}  // namespace flame::capture
