// SequenceCounter: a driver's 32-bit frame sequence number (V4L2, libcamera) made a 64-bit frame id with gaps.
#pragma once

#include <cstdint>

namespace flame::capture {

/// Sequence numbers count every frame the driver produced, delivered or not, and wrap at 2³².
/// next() takes each delivered frame's number in order and returns its 64-bit id and how many
/// frames were lost before it. (GigE Vision's 16-bit block ids, which skip 0 and restart, have
/// their own FrameIdUnwrapper.)
class SequenceCounter {
 public:
  struct Step {
    uint64_t id = 0;
    uint64_t gap = 0;
  };

  Step next(uint32_t sequence) {
    Step s;
    if (started_) {
      const uint32_t delta = sequence - last_;  // unsigned: wraps through 2³²
      s.gap = delta > 0 ? delta - 1 : 0;
      id_ += delta;
    } else {
      id_ = sequence;
      started_ = true;
    }
    last_ = sequence;
    s.id = id_;
    return s;
  }
  void reset() { started_ = false; }

 private:
  bool started_ = false;
  uint32_t last_ = 0;
  uint64_t id_ = 0;
};

}  // namespace flame::capture
