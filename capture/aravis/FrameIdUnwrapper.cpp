// FrameIdUnwrapper: 16-bit GigE Vision block ids (0 skipped on wrap) and 64-bit counters into gaps and ids.
#include "capture/aravis/FrameIdUnwrapper.h"

namespace flame::capture {

namespace {
// A backwards jump shorter than this is a late or repeated frame; longer, a restart. Aravis
// itself discards late frames within 100 ids, so anything that reaches here further back than
// that is a camera that started counting again.
constexpr uint64_t kRestartThreshold16 = 32768;
}  // namespace

FrameIdUnwrapper::Step FrameIdUnwrapper::next(uint64_t raw) {
  Step step;
  if (bits_ == 16) raw &= 0xFFFFu;
  if (raw == 0) seenZero_ = true;
  if (!started_) {
    started_ = true;
    lastRaw_ = raw;
    last_ = first_ = raw;
    step.id = raw;
    return step;
  }
  uint64_t delta = 0;
  if (bits_ == 16) {
    delta = (raw - lastRaw_) & 0xFFFFu;
    if (delta >= kRestartThreshold16 || delta == 0) {
      // Backwards or repeated: the camera restarted its counter (or re-sent a frame). Keep the ids
      // increasing so that a recording stays ordered, and count no gap.
      step.restarted = true;
      delta = 1;
    } else if (raw < lastRaw_ && !seenZero_) {
      delta -= 1;  // the wrap skipped id 0
    }
  } else {
    if (raw <= lastRaw_) {
      step.restarted = true;
      delta = 1;
    } else {
      delta = raw - lastRaw_;
    }
  }
  lastRaw_ = raw;
  last_ += delta;
  step.id = last_;
  step.gap = step.restarted ? 0 : delta - 1;
  return step;
}

bool FrameIdUnwrapper::plausibleNext(uint64_t raw, uint64_t window) const {
  if (!started_) return false;
  uint64_t delta = 0;
  if (bits_ == 16) {
    delta = ((raw & 0xFFFFu) - lastRaw_) & 0xFFFFu;
  } else {
    if (raw <= lastRaw_) return false;
    delta = raw - lastRaw_;
  }
  return delta >= 1 && delta <= window;
}

FrameIdUnwrapper::Step FrameIdUnwrapper::assumeNext() {
  Step step;
  if (!started_) return step;
  if (bits_ == 16) {
    lastRaw_ = lastRaw_ == 0xFFFFu ? (seenZero_ ? 0 : 1) : lastRaw_ + 1;
  } else {
    lastRaw_ += 1;
  }
  last_ += 1;
  step.id = last_;
  return step;
}

}  // namespace flame::capture
