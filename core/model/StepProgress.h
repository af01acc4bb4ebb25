// StepProgress: how the pipeline's sessions (fit, learn, report) report progress and learn of a cancel.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>

namespace flame::model {

/// Where a session is: stage `stage` of `stages` (1-based; a fit's passes, then the quality or
/// held-out pass), `done` of `total` frames or iterations in it. Sent on the session's thread.
struct StepProgress {
  int stage = 1;
  int stages = 1;
  std::size_t done = 0;
  std::size_t total = 0;
};

/// Called on the thread that runs the session; it only stores or prints numbers (the studio hands
/// them to the GUI thread through a mutex).
using StepCallback = std::function<void(const StepProgress&)>;

/// A session given a cancel flag checks it between frames (or iterations) and, once it is set,
/// stops with an error ending in "cancelled" and leaves nothing half-written behind.
inline bool cancelled(const std::atomic<bool>* cancel) { return cancel != nullptr && cancel->load(); }

}  // namespace flame::model
