// FrameIdUnwrapper: turns a camera's wrapping frame counter (16-bit GigE Vision block ids) into 64-bit ids and gaps.
#pragma once

#include <cstdint>

namespace flame::capture {

/// GigE Vision 1.x numbers frames with a 16-bit block id that skips 0 when it wraps (65535 → 1);
/// GEV 2 extended ids and USB3 Vision use 64 bits. Feed every id the transport delivered, in order;
/// next() returns the unwrapped id and how many ids were skipped before it (frames that never
/// arrived). A jump backwards by more than a few frames is taken as a camera restart: the count
/// restarts from the new id without counting a gap.
class FrameIdUnwrapper {
 public:
  struct Step {
    uint64_t id = 0;   ///< unwrapped, strictly increasing while the camera runs
    uint64_t gap = 0;  ///< ids missing between the previous frame and this one
    bool restarted = false;
  };

  /// `bits` is 16 for GigE Vision block ids, 64 for counters that do not wrap.
  explicit FrameIdUnwrapper(int bits = 16) : bits_(bits) {}

  Step next(uint64_t raw);
  /// True when `raw` lies a little ahead of the last id (within `window` ids): what a real next
  /// frame looks like. A failed GigE buffer whose leader packet was lost keeps the stale id of its
  /// previous use (behind the last id), which this rejects.
  bool plausibleNext(uint64_t raw, uint64_t window = 1000) const;
  /// Gives the next id to a frame whose own id is unknown (it takes the next slot, so that the
  /// following frame's gap does not count it again).
  Step assumeNext();
  bool started() const { return started_; }
  void reset() { started_ = false; }
  /// Ids seen so far span this many frames (delivered + gaps).
  uint64_t span() const { return started_ ? last_ - first_ + 1 : 0; }

 private:
  int bits_;
  bool started_ = false;
  bool seenZero_ = false;  // a camera that uses id 0 does not skip it on wrap
  uint64_t lastRaw_ = 0;
  uint64_t last_ = 0;
  uint64_t first_ = 0;
};

}  // namespace flame::capture
