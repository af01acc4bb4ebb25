// FramePool: fixed buffers and the reference counting that returns them.
#include "capture/FramePool.h"

#include <cassert>

namespace flame::capture {

FrameRef::FrameRef(const FrameRef& other) : slot_(other.slot_) {
  if (slot_) slot_->refs.fetch_add(1, std::memory_order_relaxed);
}

FrameRef::FrameRef(FrameRef&& other) noexcept : slot_(other.slot_) { other.slot_ = nullptr; }

FrameRef& FrameRef::operator=(FrameRef other) noexcept {
  std::swap(slot_, other.slot_);
  return *this;
}

FrameRef::~FrameRef() { reset(); }

void FrameRef::reset() {
  if (!slot_) return;
  Slot* slot = slot_;
  slot_ = nullptr;
  if (slot->refs.fetch_sub(1, std::memory_order_acq_rel) == 1) slot->pool->release(slot);
}

Frame& FrameRef::operator*() const {
  assert(slot_);
  return slot_->frame;
}

Frame* FrameRef::operator->() const {
  assert(slot_);
  return &slot_->frame;
}

int FrameRef::useCount() const { return slot_ ? slot_->refs.load(std::memory_order_relaxed) : 0; }

FramePool::FramePool(std::size_t count, int width, int height) : width_(width), height_(height) {
  slots_.reserve(count);
  free_.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    auto slot = std::make_unique<FrameRef::Slot>();
    slot->frame.image.create(height, width, CV_16UC1);
    slot->frame.image.setTo(0);
    slot->pool = this;
    free_.push_back(slot.get());
    slots_.push_back(std::move(slot));
  }
}

FramePool::~FramePool() {
  // Every FrameRef must be gone by now; a held one would dangle.
  assert(available() == slots_.size());
}

FrameRef FramePool::acquire() {
  std::lock_guard lock(mutex_);
  if (free_.empty()) {
    exhausted_.fetch_add(1, std::memory_order_relaxed);
    return {};
  }
  FrameRef::Slot* slot = free_.back();
  free_.pop_back();
  slot->refs.store(1, std::memory_order_relaxed);
  slot->frame.info = FrameInfo{};
  return FrameRef(slot);
}

std::size_t FramePool::available() const {
  std::lock_guard lock(mutex_);
  return free_.size();
}

void FramePool::release(FrameRef::Slot* slot) {
  std::lock_guard lock(mutex_);
  free_.push_back(slot);
}

}  // namespace flame::capture
