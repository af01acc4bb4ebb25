// Acquisition: fan-out of each frame to its consumers, and the bounded-queue and latest-frame consumers.
#include "capture/Acquisition.h"

#include <chrono>

namespace flame::capture {

QueuedConsumer::QueuedConsumer(std::size_t depth) : depth_(depth ? depth : 1) {}

QueuedConsumer::~QueuedConsumer() {
  // Subclasses must call finish() in their destructor (process() is theirs); this is the safety net.
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    queue_.clear();
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

bool QueuedConsumer::offer(const FrameRef& frame) {
  {
    std::lock_guard lock(mutex_);
    const uint64_t seq = offered_.fetch_add(1) + 1;
    if (stopping_ || queue_.size() >= depth_) {
      drops_.fetch_add(1);
      return false;
    }
    queue_.emplace_back(frame, seq);
  }
  cv_.notify_one();
  return true;
}

void QueuedConsumer::startWorker() {
  std::lock_guard lock(mutex_);
  if (worker_.joinable()) return;
  stopping_ = false;
  draining_ = true;
  worker_ = std::thread([this] { run(); });
}

void QueuedConsumer::finish() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void QueuedConsumer::discard() {
  std::deque<std::pair<FrameRef, uint64_t>> dropped;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    draining_ = false;
    dropped.swap(queue_);
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
  drops_.fetch_add(dropped.size());
}

void QueuedConsumer::run() {
  while (true) {
    FrameRef frame;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty() || (stopping_ && !draining_)) return;
      frame = std::move(queue_.front().first);
      sequence_ = queue_.front().second;
      queue_.pop_front();
    }
    process(*frame);
    processed_.fetch_add(1);
  }
}

bool LatestFrameConsumer::offer(const FrameRef& frame) {
  std::lock_guard lock(mutex_);
  if (latest_) skipped_.fetch_add(1);
  latest_ = frame;
  return true;
}

FrameRef LatestFrameConsumer::take() {
  std::lock_guard lock(mutex_);
  FrameRef out = std::move(latest_);
  latest_ = FrameRef();
  return out;
}

Acquisition::Acquisition(CaptureSource& source) : source_(source) {}

Acquisition::~Acquisition() { stop(); }

bool Acquisition::addConsumer(FrameConsumer& consumer) {
  auto slot = std::make_unique<Slot>();  // allocated here, on the caller's thread, not in onFrame()
  slot->consumer = &consumer;
  std::lock_guard lock(consumersMutex_);
  for (const auto& s : consumers_)
    if (s->consumer == &consumer) return false;
  consumers_.push_back(std::move(slot));
  return true;
}

std::optional<ConsumerStats> Acquisition::removeConsumer(FrameConsumer& consumer) {
  std::unique_ptr<Slot> removed;
  {
    // Taken after any delivery in progress: once it is held, onFrame() is not inside offer().
    std::lock_guard lock(consumersMutex_);
    for (auto it = consumers_.begin(); it != consumers_.end(); ++it) {
      if ((*it)->consumer != &consumer) continue;
      removed = std::move(*it);
      consumers_.erase(it);
      break;
    }
  }
  if (!removed) return std::nullopt;
  return ConsumerStats{consumer.name(), removed->offered.load(), removed->dropped.load()};
}

Status Acquisition::start() {
  {
    std::lock_guard lock(consumersMutex_);
    for (const auto& s : consumers_) {
      s->offered = 0;
      s->dropped = 0;
    }
  }
  delivered_ = 0;
  {
    std::lock_guard lock(mutex_);
    ended_ = false;
    limitReached_ = false;
    endStatus_ = Status();
  }
  return source_.start([this](FrameRef f) { onFrame(std::move(f)); }, [this](Status why) { onEnd(std::move(why)); });
}

void Acquisition::stop() { source_.stop(); }

void Acquisition::onFrame(FrameRef frame) {
  const uint64_t limit = limit_.load();
  if (limit && delivered_.load() >= limit) return;  // past the requested count: not ours to deliver
  {
    std::lock_guard lock(consumersMutex_);
    for (const auto& s : consumers_) {
      s->offered.fetch_add(1);
      if (!s->consumer->offer(frame)) s->dropped.fetch_add(1);
    }
  }
  const uint64_t n = delivered_.fetch_add(1) + 1;
  if (limit && n >= limit) {
    std::lock_guard lock(mutex_);
    limitReached_ = true;
    cv_.notify_all();
  }
}

void Acquisition::onEnd(Status why) {
  std::lock_guard lock(mutex_);
  ended_ = true;
  endStatus_ = std::move(why);
  cv_.notify_all();
}

Status Acquisition::wait(uint64_t maxFrames, double timeoutS) {
  if (maxFrames && !limit_.load()) limit_ = maxFrames;
  if (!maxFrames) maxFrames = limit_.load();
  std::unique_lock lock(mutex_);
  auto done = [&] { return ended_ || limitReached_ || (maxFrames && delivered_.load() >= maxFrames); };
  if (timeoutS > 0) {
    cv_.wait_for(lock, std::chrono::duration<double>(timeoutS), done);
  } else {
    cv_.wait(lock, done);
  }
  return ended_ ? endStatus_ : Status();
}

std::optional<Status> Acquisition::ended() const {
  std::lock_guard lock(mutex_);
  if (!ended_) return std::nullopt;
  return endStatus_;
}

std::vector<ConsumerStats> Acquisition::consumerStats() const {
  std::lock_guard lock(consumersMutex_);
  std::vector<ConsumerStats> out;
  for (const auto& s : consumers_) out.push_back({s->consumer->name(), s->offered.load(), s->dropped.load()});
  return out;
}

}  // namespace flame::capture
