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

struct FramePool::Store {
  std::vector<std::unique_ptr<FrameRef::Slot>> slots;
  std::mutex mutex;
  std::vector<FrameRef::Slot*> free;  // capacity reserved up front: push/pop never allocate
  std::atomic<uint64_t> exhausted{0};
  bool orphaned = false;  // the FramePool is gone; the last returning buffer deletes the store

  static void release(FrameRef::Slot* slot) {
    Store* store = slot->store;
    bool last = false;
    {
      std::lock_guard lock(store->mutex);
      store->free.push_back(slot);
      last = store->orphaned && store->free.size() == store->slots.size();
    }
    if (last) delete store;
  }
};

void FrameRef::reset() {
  if (!slot_) return;
  Slot* slot = slot_;
  slot_ = nullptr;
  if (slot->refs.fetch_sub(1, std::memory_order_acq_rel) == 1) FramePool::Store::release(slot);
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

FramePool::FramePool(std::size_t count, int width, int height) : width_(width), height_(height), store_(new Store) {
  store_->slots.reserve(count);
  store_->free.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    auto slot = std::make_unique<FrameRef::Slot>();
    slot->frame.image.create(height, width, CV_16UC1);
    slot->frame.image.setTo(0);
    slot->store = store_;
    store_->free.push_back(slot.get());
    store_->slots.push_back(std::move(slot));
  }
}

FramePool::~FramePool() {
  bool idle = false;
  {
    std::lock_guard lock(store_->mutex);
    idle = store_->free.size() == store_->slots.size();
    store_->orphaned = true;
  }
  if (idle) delete store_;
}

FrameRef FramePool::acquire() {
  std::lock_guard lock(store_->mutex);
  if (store_->free.empty()) {
    store_->exhausted.fetch_add(1, std::memory_order_relaxed);
    return {};
  }
  FrameRef::Slot* slot = store_->free.back();
  store_->free.pop_back();
  slot->refs.store(1, std::memory_order_relaxed);
  slot->frame.info = FrameInfo{};
  return FrameRef(slot);
}

std::size_t FramePool::capacity() const { return store_->slots.size(); }

std::size_t FramePool::available() const {
  std::lock_guard lock(store_->mutex);
  return store_->free.size();
}

uint64_t FramePool::exhaustedCount() const { return store_->exhausted.load(std::memory_order_relaxed); }

}  // namespace flame::capture
