// AnalysisConsumer: curation in the acquisition pipeline, so the studio shows verdicts while recording.
#pragma once

#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "capture/Acquisition.h"
#include "core/curation/FrameAnalyzer.h"
#include "core/curation/Verdict.h"

namespace flame::curation {

/// A QueuedConsumer that analyses and judges every frame it is offered on its own worker thread
/// (≤ 3 ms per 1000×1000 frame, so a 40 fps camera leaves it idle most of the time). When it falls
/// behind, the queue drops frames (drops()); they then show as frame-id gaps in results(), which
/// run selection never bridges.
class AnalysisConsumer : public capture::QueuedConsumer {
 public:
  /// Called on the worker thread after each frame (e.g. to post to the GUI thread); keep it short.
  using Callback = std::function<void(const FrameResult&)>;

  explicit AnalysisConsumer(FrameAnalyzer analyzer, std::size_t depth = 16);
  ~AnalysisConsumer() override;

  std::string name() const override { return "curation"; }
  /// Set before startWorker().
  void setCallback(Callback callback) { callback_ = std::move(callback); }

  /// Everything judged so far, in arrival order. Any thread.
  std::vector<FrameResult> results() const;
  std::size_t acceptedCount() const;
  /// Frames that could not be analysed (wrong size or type), and the first such error.
  uint64_t failures() const;
  std::string firstError() const;

 protected:
  void process(const capture::Frame& frame) override;

 private:
  FrameAnalyzer analyzer_;
  Callback callback_;
  mutable std::mutex mutex_;
  std::vector<FrameResult> results_;
  std::size_t accepted_ = 0;
  uint64_t failures_ = 0;
  std::string firstError_;
};

}  // namespace flame::curation
