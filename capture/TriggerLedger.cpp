// TriggerLedger: frames matched to software triggers in order, unanswered triggers timed out as missed.
#include "capture/TriggerLedger.h"

namespace flame::capture {

void TriggerLedger::reset(uint64_t framesSoFar) {
  framesSeen_ = framesSoFar;
  waiting_.clear();
  counts_ = {};
}

void TriggerLedger::sent(Clock::time_point at) {
  waiting_.push_back(at);
  counts_.sent += 1;
}

void TriggerLedger::update(uint64_t frames, Clock::time_point now) {
  // A counter that went back (the source restarted) starts afresh from there.
  uint64_t fresh = frames >= framesSeen_ ? frames - framesSeen_ : frames;
  framesSeen_ = frames;
  for (; fresh > 0; --fresh) {
    if (waiting_.empty()) {
      counts_.extra += 1;
      continue;
    }
    waiting_.pop_front();
    counts_.answered += 1;
  }
  const auto timeout = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeoutS_));
  while (!waiting_.empty() && now - waiting_.front() >= timeout) {
    waiting_.pop_front();
    counts_.missed += 1;
  }
}

void TriggerLedger::closeOut() {
  counts_.missed += waiting_.size();
  waiting_.clear();
}

TriggerCounts TriggerLedger::counts() const {
  TriggerCounts c = counts_;
  c.pending = waiting_.size();
  return c;
}

TriggerLedger::Clock::time_point TriggerLedger::nextDeadline() const {
  if (waiting_.empty()) return Clock::time_point::max();
  return waiting_.front() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeoutS_));
}

}  // namespace flame::capture
