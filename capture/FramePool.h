// FramePool: a fixed set of preallocated frame buffers recycled between the source and its consumers.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "capture/Frame.h"

namespace flame::capture {

class FramePool;

/// A counted reference to a pooled frame. Copying adds a reference (fan-out to several consumers);
/// when the last reference goes, the buffer returns to its pool. Never allocates. Thread-safe:
/// references to the same frame may be dropped on different threads. The image must be treated as
/// read-only once a frame has been handed to more than one holder.
class FrameRef {
 public:
  FrameRef() = default;
  FrameRef(const FrameRef& other);
  FrameRef(FrameRef&& other) noexcept;
  FrameRef& operator=(FrameRef other) noexcept;
  ~FrameRef();

  explicit operator bool() const { return slot_ != nullptr; }
  Frame& operator*() const;
  Frame* operator->() const;
  /// References held to this frame right now (for tests and statistics).
  int useCount() const;
  void reset();

 private:
  friend class FramePool;
  struct Slot;
  explicit FrameRef(Slot* slot) : slot_(slot) {}
  Slot* slot_ = nullptr;
};

/// Buffers are allocated once, in the constructor, for frames of one geometry. acquire() hands out
/// a free buffer or nothing when every buffer is in use (the caller counts that as a pipeline
/// drop); it never blocks and never allocates. A FrameRef may outlive its pool (a consumer still
/// holding the last frame when its source is closed): the buffers are freed when the last
/// reference goes.
class FramePool {
 public:
  FramePool(std::size_t count, int width, int height);
  ~FramePool();
  FramePool(const FramePool&) = delete;
  FramePool& operator=(const FramePool&) = delete;

  /// A free frame (metadata reset, pixels as last left), or an empty FrameRef when none is free.
  FrameRef acquire();

  std::size_t capacity() const;
  std::size_t available() const;
  int width() const { return width_; }
  int height() const { return height_; }
  /// How many times acquire() found no free buffer.
  uint64_t exhaustedCount() const;

 private:
  friend class FrameRef;
  struct Store;  // the buffers; outlives the pool while references remain
  int width_;
  int height_;
  Store* store_;
};

struct FrameRef::Slot {
  Frame frame;
  std::atomic<int> refs{0};
  FramePool::Store* store = nullptr;
};

}  // namespace flame::capture
