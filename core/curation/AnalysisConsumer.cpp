// AnalysisConsumer: per-frame analysis and verdicts on the consumer's worker thread.
#include "core/curation/AnalysisConsumer.h"

namespace flame::curation {

AnalysisConsumer::AnalysisConsumer(FrameAnalyzer analyzer, std::size_t depth)
    : QueuedConsumer(depth), analyzer_(std::move(analyzer)) {}

AnalysisConsumer::~AnalysisConsumer() { finish(); }

void AnalysisConsumer::process(const capture::Frame& frame) {
  auto analysis = analyzer_.analyze(frame);
  if (!analysis) {
    std::lock_guard lock(mutex_);
    if (failures_++ == 0) firstError_ = analysis.error();
    return;
  }
  FrameResult result;
  result.info = frame.info;
  result.analysis = *analysis;
  result.verdict = judge(result.analysis, frame.info, analyzer_.options());
  {
    std::lock_guard lock(mutex_);
    result.index = results_.size();
    accepted_ += result.verdict.accepted();
    results_.push_back(result);
  }
  if (callback_) callback_(result);
}

std::vector<FrameResult> AnalysisConsumer::results() const {
  std::lock_guard lock(mutex_);
  return results_;
}

std::size_t AnalysisConsumer::acceptedCount() const {
  std::lock_guard lock(mutex_);
  return accepted_;
}

uint64_t AnalysisConsumer::failures() const {
  std::lock_guard lock(mutex_);
  return failures_;
}

std::string AnalysisConsumer::firstError() const {
  std::lock_guard lock(mutex_);
  return firstError_;
}

}  // namespace flame::curation
