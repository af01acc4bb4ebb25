// RunSelector: the clean runs of a recording (accepted frames, no frame-id gap) and the choice among them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "capture/Result.h"

namespace flame::curation {

/// A stretch of pages, `first` to `last` inclusive (page indices in the recording, not frame ids).
struct FrameRun {
  std::size_t first = 0;
  std::size_t last = 0;
  std::size_t length() const { return last - first + 1; }
  bool contains(std::size_t index) const { return index >= first && index <= last; }
  bool operator==(const FrameRun&) const = default;
};

/// What run selection needs to know of each page.
struct RunFrame {
  uint64_t frameId = 0;
  bool accepted = false;
  double area = 0.0;  ///< flame pixels, for steadiness
  int saturatedPixels = 0;
};

/// Lists every clean run — a maximal stretch of accepted pages whose frame ids go up by exactly one
/// from page to page, so that no run bridges a dropped frame — and picks one.
///
/// The automatic choice considers every window of the requested length inside a clean run and
/// takes, in this order of priority: the window in the longest clean run; then the steadiest flame
/// (lowest coefficient of variation of the flame area over the window); then the fewest clipped
/// pixels; then the earliest.
class RunSelector {
 public:
  explicit RunSelector(std::vector<RunFrame> frames);

  const std::vector<FrameRun>& runs() const { return runs_; }
  std::size_t frameCount() const { return frames_.size(); }

  /// The best window of `length` frames (0: the whole best run). Fails with a message that gives
  /// the longest clean run when none is long enough.
  Result<FrameRun> choose(int length) const;
  /// Validates a user's choice: `first` ≤ `last`, both inside the recording and inside one clean run.
  Result<FrameRun> checkUserRun(std::size_t first, std::size_t last) const;

 private:
  std::vector<RunFrame> frames_;
  std::vector<FrameRun> runs_;
};

}  // namespace flame::curation
