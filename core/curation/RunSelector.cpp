// RunSelector: splitting verdicts into clean runs at rejected frames and frame-id gaps; scoring windows.
#include "core/curation/RunSelector.h"

#include <cmath>
#include <limits>
#include <tuple>

namespace flame::curation {

namespace {

std::string span(const FrameRun& r) { return std::to_string(r.first) + "-" + std::to_string(r.last); }

}  // namespace

RunSelector::RunSelector(std::vector<RunFrame> frames) : frames_(std::move(frames)) {
  bool open = false;
  FrameRun current;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    const bool continues = open && frames_[i].accepted && frames_[i].frameId == frames_[i - 1].frameId + 1;
    if (continues) {
      current.last = i;
      continue;
    }
    if (open) runs_.push_back(current);
    open = frames_[i].accepted;
    current = {i, i};
  }
  if (open) runs_.push_back(current);
}

Result<FrameRun> RunSelector::choose(int length) const {
  if (frames_.empty()) return fail("curation: the recording has no frames");
  if (runs_.empty()) return fail("curation: no frame was accepted, so there is no clean run");
  const FrameRun* longest = &runs_[0];
  for (const auto& r : runs_)
    if (r.length() > longest->length()) longest = &r;
  if (length > 0 && longest->length() < static_cast<std::size_t>(length))
    return fail("--length " + std::to_string(length) + ": no clean run is that long; the longest has " +
                std::to_string(longest->length()) + " frames (" + span(*longest) + ")");

  // Prefix sums over the pages for O(1) window statistics.
  const std::size_t n = frames_.size();
  std::vector<double> sum(n + 1, 0.0), sumSq(n + 1, 0.0), clipped(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    sum[i + 1] = sum[i] + frames_[i].area;
    sumSq[i + 1] = sumSq[i] + frames_[i].area * frames_[i].area;
    clipped[i + 1] = clipped[i] + frames_[i].saturatedPixels;
  }
  using Score = std::tuple<std::size_t, double, double, std::size_t>;  // smaller is better
  Score best{std::numeric_limits<std::size_t>::max(), 0, 0, 0};
  FrameRun chosen;
  for (const auto& r : runs_) {
    const std::size_t len = length > 0 ? static_cast<std::size_t>(length) : r.length();
    if (r.length() < len) continue;
    for (std::size_t first = r.first; first + len - 1 <= r.last; ++first) {
      const std::size_t end = first + len;
      const double mean = (sum[end] - sum[first]) / len;
      const double var = std::max(0.0, (sumSq[end] - sumSq[first]) / len - mean * mean);
      const double cv = mean > 0.0 ? std::sqrt(var) / mean : std::numeric_limits<double>::infinity();
      const Score s{std::numeric_limits<std::size_t>::max() - r.length(), cv, clipped[end] - clipped[first], first};
      if (s < best) {
        best = s;
        chosen = {first, end - 1};
      }
    }
  }
  return chosen;
}

Result<FrameRun> RunSelector::checkUserRun(std::size_t first, std::size_t last) const {
  const std::string what = "--first " + std::to_string(first) + " --last " + std::to_string(last);
  if (first > last) return fail(what + ": the first frame comes after the last");
  if (last >= frames_.size())
    return fail(what + ": the recording has frames 0-" + std::to_string(frames_.size() ? frames_.size() - 1 : 0));
  for (const auto& r : runs_)
    if (r.contains(first)) {
      if (r.contains(last)) return FrameRun{first, last};
      return fail(what + ": not inside one clean run; the clean run from frame " + std::to_string(first) + " is " +
                  span(r));
    }
  return fail(what + ": frame " + std::to_string(first) + " is not in a clean run (rejected)");
}

}  // namespace flame::curation
