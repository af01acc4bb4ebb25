// TriggerLedger: software triggers sent against the frames that answered them; a trigger left unanswered is missed.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>

namespace flame::capture {

/// What a ledger counted: every trigger sent is answered, missed or still pending.
struct TriggerCounts {
  uint64_t sent = 0;
  uint64_t answered = 0;  ///< triggers a frame came for
  uint64_t missed = 0;    ///< triggers no frame came for within the timeout: a drop
  uint64_t pending = 0;   ///< sent less than the timeout ago, no frame yet
  uint64_t extra = 0;     ///< frames beyond the triggers sent (one already under way when counting began)
};

/// A camera answers its triggers in order, one frame each, or not at all: a trigger that comes
/// while it is still busy with the previous one is ignored (the demo camera and Aravis's fakes
/// latch a single trigger bit between frames). The ledger takes each frame the camera produced as
/// the answer to the oldest trigger still waiting, and a trigger that waited `timeoutS` for one as
/// missed. The frames to count are all the camera produced: those received, whole or not, and
/// those lost on the way (frame-id gaps, no free buffer), so that a lost frame is a transport
/// drop and not a missed trigger too. Not thread-safe: one thread sends and updates.
class TriggerLedger {
 public:
  using Clock = std::chrono::steady_clock;
  explicit TriggerLedger(double timeoutS = 1.0) : timeoutS_(timeoutS) {}

  /// Forgets everything; `framesSoFar` is the frame count updates are to be measured from.
  void reset(uint64_t framesSoFar = 0);
  /// A trigger went out at `at`.
  void sent(Clock::time_point at = Clock::now());
  /// `frames`: the camera's frame count (same origin as reset()'s); triggers older than the
  /// timeout at `now` with no frame become missed.
  void update(uint64_t frames, Clock::time_point now = Clock::now());
  TriggerCounts counts() const;
  /// The end of counting: the triggers still pending are missed (no frame came while counting).
  void closeOut();
  double timeoutS() const { return timeoutS_; }
  /// The moment the oldest pending trigger times out (Clock::time_point::max() when none is pending).
  Clock::time_point nextDeadline() const;

 private:
  double timeoutS_;
  uint64_t framesSeen_ = 0;
  std::deque<Clock::time_point> waiting_;  // sent, neither answered nor missed, oldest first
  TriggerCounts counts_;
};

}  // namespace flame::capture
