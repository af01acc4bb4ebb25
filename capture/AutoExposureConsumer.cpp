// AutoExposureConsumer: the frame queue, the worker that feeds the controller, and the control-thread apply.
#include "capture/AutoExposureConsumer.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "capture/BackendSupport.h"

namespace flame::capture {

namespace {
constexpr std::size_t kQueueDepth = 4;
}

Result<AutoExposureOptions> autoExposureOptionsFor(const CaptureSource& source, AutoExposureOptions base) {
  const SourceInfo info = source.info();
  const SourceCapabilities caps = source.capabilities();
  if (!(caps.exposureUs.max > caps.exposureUs.min && caps.exposureUs.max > 0))
    return fail(info.uri + ": has no exposure control; auto exposure needs one");
  base.exposureUs = caps.exposureUs;
  base.exposureUs.min = std::max(base.exposureUs.min, 1e-3);
  if (info.fps > 0) base.exposureUs.max = std::max(base.exposureUs.min, std::min(base.exposureUs.max, 1e6 / info.fps));
  base.gainDb = caps.gainDb;
  if (Status st = base.check(); !st) return fail(info.uri + ": auto exposure: " + st.error());
  return base;
}

AutoExposureConsumer::AutoExposureConsumer(AutoExposureOptions options, cv::Mat hotMask)
    : QueuedConsumer(kQueueDepth), controller_(std::move(options)) {
  controller_.setHotPixelMask(std::move(hotMask));
}

AutoExposureConsumer::~AutoExposureConsumer() { stop(); }

void AutoExposureConsumer::start(const CaptureSource& source) {
  stop();
  const SourceInfo info = source.info();
  {
    std::lock_guard lock(mutex_);
    controller_.start({info.exposureUs, info.gainDb}, offered());
    pending_.reset();
  }
  startWorker();
}

// The frames still queued go back to their pool now, not when the consumer goes.
void AutoExposureConsumer::stop() { discard(); }

void AutoExposureConsumer::process(const Frame& frame) {
  {
    std::lock_guard lock(mutex_);
    const AutoExposureState before = controller_.report().state;
    std::optional<ExposureSetting> next = controller_.feed(frame, sequence());
    const bool news = next.has_value() || controller_.report().state != before;
    if (next) pending_ = next;
    if (!news) return;
    ++news_;
    newsCv_.notify_all();
  }
  if (notify_) notify_();
}

Result<bool> AutoExposureConsumer::applyPending(CaptureSource& source) {
  std::optional<ExposureSetting> next;
  {
    std::lock_guard lock(mutex_);
    next = pending_;
    pending_.reset();
  }
  if (!next) return false;
  const SourceCapabilities caps = source.capabilities();
  const SourceInfo before = source.info();
  const bool hasGain = caps.gainDb.max > caps.gainDb.min;
  Status st;
  double exposure = next->exposureUs;
  if (hasGain && std::abs(next->gainDb - before.gainDb) > 1e-6) {
    // Gain first: a camera may round it (whole dB). Rounded down, the next step up is tried, and the
    // exposure then makes up the difference, so that the brightness asked for is met.
    st = source.setGainDb(next->gainDb);
    double got = source.info().gainDb;
    if (st && got < next->gainDb - 1e-6 && next->gainDb < caps.gainDb.max) {
      const double up = std::min(caps.gainDb.max, next->gainDb + (next->gainDb - got));
      if (source.setGainDb(up).ok() && source.info().gainDb >= next->gainDb - 1e-6)
        got = source.info().gainDb;
      else
        st = source.setGainDb(got);
    }
    if (st) {
      exposure = next->brightness() / std::pow(10.0, got / 20.0);
      exposure = std::clamp(exposure, caps.exposureUs.min, caps.exposureUs.max);
      exposure =
          std::min(exposure, std::max(next->exposureUs, caps.exposureUs.min));  // never past the controller's limit
    }
  }
  if (st && std::abs(exposure - before.exposureUs) > 1e-6 * std::max(1.0, before.exposureUs))
    st = source.setExposureUs(exposure);
  const SourceInfo after = source.info();
  // Frames offered up to now may have been exposed before the change; the controller skips them
  // and `latencyFrames` more.
  const uint64_t seq = offered();
  std::lock_guard lock(mutex_);
  controller_.applied({after.exposureUs, after.gainDb}, seq);
  ++news_;
  newsCv_.notify_all();
  if (!st) return Error{st.error()};
  return true;
}

Result<AutoExposureReport> AutoExposureConsumer::runUntil(CaptureSource& source,
                                                          const std::function<bool(const AutoExposureReport&)>& done,
                                                          double timeoutS, const std::atomic<bool>* cancel) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeoutS));
  for (;;) {
    auto applied = applyPending(source);
    if (!applied) return std::move(applied).takeError();
    AutoExposureReport r = report();
    if (r.state == AutoExposureState::Failed) return fail(source.info().uri + ": auto exposure: " + r.error);
    if (done(r) || (cancel && cancel->load()) || Clock::now() >= deadline) return r;
    std::unique_lock lock(mutex_);
    const uint64_t seen = news_;
    // A short bound as well, for `cancel` and a source that stopped delivering.
    newsCv_.wait_until(lock, std::min<Clock::time_point>(deadline, Clock::now() + std::chrono::milliseconds(100)),
                       [&] { return news_ != seen || pending_.has_value(); });
  }
}

AutoExposureReport AutoExposureConsumer::report() const {
  std::lock_guard lock(mutex_);
  return controller_.report();
}

}  // namespace flame::capture
