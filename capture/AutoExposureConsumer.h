// AutoExposureConsumer: runs an AutoExposure on an Acquisition's frames and applies its proposals on the control
// thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "capture/Acquisition.h"
#include "capture/AutoExposure.h"

namespace flame::capture {

/// The controller's options for `source`: its exposure and gain ranges (capabilities()), the
/// exposure at most one frame period (1/fps, when the source knows its rate: a longer one would
/// slow the stream), the rest from `base`. An Error naming the source when it has no exposure
/// control, or when base.target is out of range.
Result<AutoExposureOptions> autoExposureOptionsFor(const CaptureSource& source, AutoExposureOptions base = {});

/// Threading: a QueuedConsumer of depth 4: offer() runs on the source's thread and only queues the
/// frame (more are skipped, and still numbered, so latency is counted in frames the camera sent);
/// its worker thread feeds the controller. A proposal waits until applyPending() is called
/// on the source's control thread (the CaptureSource contract), which sets it, reads back what the
/// source applied and tells the controller. report() from any thread.
class AutoExposureConsumer : public QueuedConsumer {
 public:
  explicit AutoExposureConsumer(AutoExposureOptions options, cv::Mat hotMask = {});
  ~AutoExposureConsumer() override;
  AutoExposureConsumer(const AutoExposureConsumer&) = delete;
  AutoExposureConsumer& operator=(const AutoExposureConsumer&) = delete;

  std::string name() const override { return "auto-exposure"; }

  /// Control thread, before the consumer joins the acquisition: starts the controller from the
  /// setting `source` streams with, and the worker.
  void start(const CaptureSource& source);
  /// Joins the worker (frames still queued are dropped). The consumer must have left the acquisition.
  void stop();
  /// Called on the worker thread when a proposal waits or the state changed (the studio posts
  /// applyPending() to its control thread from it). Set before start().
  void setNotify(std::function<void()> notify) { notify_ = std::move(notify); }

  /// Control thread: applies the waiting proposal, if any, to `source` (exposure, then gain when the
  /// source has a gain range) and reports what it read back. True when something was applied; an
  /// Error (the source's refusal) leaves the controller waiting no more.
  Result<bool> applyPending(CaptureSource& source);
  /// Control thread: applies proposals until `done(report())` holds, `timeoutS` passes or `cancel`
  /// is set; returns the last report (an Error when the controller failed or the source refused).
  /// Waits on the worker's news, not on a clock.
  Result<AutoExposureReport> runUntil(CaptureSource& source, const std::function<bool(const AutoExposureReport&)>& done,
                                      double timeoutS, const std::atomic<bool>* cancel = nullptr);

  AutoExposureReport report() const;

 protected:
  void process(const Frame& frame) override;

 private:
  AutoExposure controller_;
  std::function<void()> notify_;
  mutable std::mutex mutex_;        // the controller, `pending_`, `news_`
  std::condition_variable newsCv_;  // a proposal or a state change, for runUntil()
  std::optional<ExposureSetting> pending_;
  uint64_t news_ = 0;
};

}  // namespace flame::capture
