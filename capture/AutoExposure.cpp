// AutoExposure: robust flame peak over a window of frames, exposure then gain, latency and hysteresis.
#include "capture/AutoExposure.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "capture/BackendSupport.h"

namespace flame::capture {

namespace {

// After a saturated flame pixel the peak is somewhere above full scale: step down by this much
// (the target, with a margin), then measure the real peak.
constexpr double kSaturatedStep = 0.6;

// Pixels at or above the threshold that are checked for being isolated outliers, beyond the rank.
constexpr uint64_t kCandidates = 64;

bool sameSetting(const ExposureSetting& a, const ExposureSetting& b) {
  return std::abs(a.exposureUs - b.exposureUs) <= 1e-3 * std::max(1.0, std::abs(b.exposureUs)) &&
         std::abs(a.gainDb - b.gainDb) <= 1e-3;
}

}  // namespace

std::string_view toString(AutoExposureState state) {
  switch (state) {
    case AutoExposureState::Converging:
      return "converging";
    case AutoExposureState::Converged:
      return "converged";
    case AutoExposureState::AtLimit:
      return "at-limit";
    case AutoExposureState::Failed:
      return "failed";
  }
  return "?";
}

double ExposureSetting::brightness() const { return exposureUs * std::pow(10.0, gainDb / 20.0); }

Status AutoExposureOptions::check() const {
  if (!(target > 0.0 && target < 1.0))
    return fail("target: must lie in (0, 1), a fraction of full scale; got " + formatNumber(target));
  if (!(tolerance > 0.0 && tolerance < 0.5))
    return fail("tolerance: must lie in (0, 0.5); got " + formatNumber(tolerance));
  if (!(holdBand >= tolerance && holdBand < 1.0))
    return fail("hold band: must lie in [tolerance, 1); got " + formatNumber(holdBand));
  if (window < 1 || window > 1000) return fail("window: must be 1 to 1000 frames; got " + std::to_string(window));
  if (stepFrames < 1 || stepFrames > window)
    return fail("step frames: must be 1 to the window (" + std::to_string(window) + "); got " +
                std::to_string(stepFrames));
  if (latencyFrames < 0 || latencyFrames > 1000)
    return fail("latency: must be 0 to 1000 frames; got " + std::to_string(latencyFrames));
  if (peakRank < 1) return fail("peak rank: must be at least 1; got " + std::to_string(peakRank));
  if (!(maxStepUp > 1.0 && std::isfinite(maxStepUp)))
    return fail("largest step up: must be greater than 1; got " + formatNumber(maxStepUp));
  if (!(exposureUs.min > 0.0 && exposureUs.max > exposureUs.min && std::isfinite(exposureUs.max)))
    return fail("exposure range: auto exposure needs an exposure control with a range, got [" +
                formatNumber(exposureUs.min) + ", " + formatNumber(exposureUs.max) + "] µs");
  if (gainDb.max > gainDb.min && !(std::isfinite(gainDb.min) && std::isfinite(gainDb.max)))
    return fail("gain range: must be finite");
  return {};
}

AutoExposure::AutoExposure(AutoExposureOptions options) : options_(std::move(options)) {
  report_.target = options_.target;
}

void AutoExposure::setHotPixelMask(cv::Mat mask) { mask_ = std::move(mask); }

void AutoExposure::start(const ExposureSetting& current, uint64_t seq) {
  report_ = {};
  report_.target = options_.target;
  report_.setting = current;
  window_.clear();
  sinceChange_ = 0;
  waiting_ = false;
  anyIgnore_ = false;
  disturbedAt_ = seq;
  started_ = true;
  lastDirection_ = 0;
}

ExposureSetting AutoExposure::allocate(double brightness, const Range& exposureUs, const Range& gainDb,
                                       double keepGain) {
  const bool hasGain = gainDb.max > gainDb.min;
  const double gMin = hasGain ? gainDb.min : keepGain;
  const double linMin = std::pow(10.0, gMin / 20.0);
  const double exposure = brightness / linMin;
  if (exposure <= exposureUs.max) return {std::max(exposureUs.min, exposure), gMin};
  if (!hasGain) return {exposureUs.max, gMin};
  const double g = 20.0 * std::log10(brightness / exposureUs.max);
  return {exposureUs.max, std::clamp(g, gainDb.min, gainDb.max)};
}

PeakMeasure AutoExposure::measure(const Frame& frame, const cv::Mat& hotMask, int peakRank) {
  PeakMeasure out;
  const cv::Mat& img = frame.image;
  if (img.empty() || img.type() != CV_16UC1) return out;
  const int bits = isSupportedBitDepth(frame.info.bitDepth) ? frame.info.bitDepth : 16;
  const uint32_t full = (1u << bits) - 1u;
  const bool masked = !hotMask.empty() && hotMask.size() == img.size() && hotMask.type() == CV_8UC1;
  thread_local std::vector<uint32_t> hist;
  hist.assign(full + 1, 0);
  uint64_t counted = 0;
  for (int y = 0; y < img.rows; ++y) {
    const auto* row = img.ptr<uint16_t>(y);
    const uint8_t* m = masked ? hotMask.ptr<uint8_t>(y) : nullptr;
    for (int x = 0; x < img.cols; ++x) {
      if (m != nullptr && m[x] != 0) continue;
      hist[std::min<uint32_t>(row[x], full)] += 1;
      ++counted;
    }
  }
  if (counted == 0) return out;
  // The pixels near the top are checked for being isolated: a hot pixel the mask does not list
  // stands alone, a flame's brightest pixels have bright neighbours (its core is smooth).
  const uint64_t rank = static_cast<uint64_t>(peakRank);
  uint32_t threshold = full;
  for (uint64_t above = hist[full]; threshold > 0 && above < rank + kCandidates; above += hist[threshold]) --threshold;
  threshold = std::max<uint32_t>(threshold, 1);
  for (int y = 0; y < img.rows; ++y) {
    const auto* row = img.ptr<uint16_t>(y);
    const uint8_t* m = masked ? hotMask.ptr<uint8_t>(y) : nullptr;
    for (int x = 0; x < img.cols; ++x) {
      const uint32_t v = std::min<uint32_t>(row[x], full);
      if (v < threshold || (m != nullptr && m[x] != 0)) continue;
      uint32_t neighbour = 0;
      if (x > 0) neighbour = std::max<uint32_t>(neighbour, row[x - 1]);
      if (x + 1 < img.cols) neighbour = std::max<uint32_t>(neighbour, row[x + 1]);
      if (y > 0) neighbour = std::max<uint32_t>(neighbour, img.ptr<uint16_t>(y - 1)[x]);
      if (y + 1 < img.rows) neighbour = std::max<uint32_t>(neighbour, img.ptr<uint16_t>(y + 1)[x]);
      const bool alone = img.rows * img.cols > 1 && 2 * neighbour < v;
      if (alone) hist[v] -= 1;
    }
  }
  out.saturated = hist[full];
  uint64_t seen = 0;
  for (int64_t v = full; v >= 0; --v) {
    seen += hist[static_cast<std::size_t>(v)];
    if (seen >= rank || v == 0) {
      out.peak = static_cast<double>(v) / full;
      break;
    }
  }
  return out;
}

std::optional<ExposureSetting> AutoExposure::feed(const Frame& frame, uint64_t seq) {
  if (!started_) start({frame.info.exposureUs, frame.info.gainDb}, seq > 0 ? seq - 1 : 0);
  if (report_.state == AutoExposureState::Failed) return std::nullopt;
  report_.framesSeen += 1;
  if (waiting_) return std::nullopt;
  if (anyIgnore_ && seq <= ignoreUpTo_) return std::nullopt;
  if (!mask_.empty() && (mask_.size() != frame.image.size() || mask_.type() != CV_8UC1)) {
    report_.state = AutoExposureState::Failed;
    report_.error = "hot-pixel mask: it is " + std::to_string(mask_.cols) + "x" + std::to_string(mask_.rows) +
                    " (8-bit expected), the frames are " + std::to_string(frame.image.cols) + "x" +
                    std::to_string(frame.image.rows);
    return std::nullopt;
  }
  const PeakMeasure m = measure(frame, mask_, options_.peakRank);
  const double brightness = std::max(report_.setting.brightness(), 1e-12);
  window_.push_back(m.peak / brightness);
  while (window_.size() > static_cast<std::size_t>(options_.window)) window_.pop_front();
  sinceChange_ += 1;
  const bool settledBefore = report_.settled();
  if (m.saturated > 0) {
    report_.saturatedFrames += 1;
    // Not one flame pixel may saturate: step down at once, whatever the state.
    if (settledBefore) disturbedAt_ = seq - 1;
    report_.state = AutoExposureState::Converging;
    lastDirection_ = -1;
    return propose(kSaturatedStep, seq);
  }
  if (!settledBefore && sinceChange_ < options_.stepFrames) return std::nullopt;
  double peak = 0.0;
  for (double w : window_) peak = std::max(peak, w * brightness);
  report_.peak = peak;
  const double rel = peak / options_.target;
  const double off = std::abs(rel - 1.0);
  if (off <= options_.tolerance) {
    if (report_.state != AutoExposureState::Converged) settle(AutoExposureState::Converged, seq);
    return std::nullopt;
  }
  if (settledBefore && off <= options_.holdBand) return std::nullopt;  // hold: flicker is not a reason to move
  if (settledBefore) disturbedAt_ = seq - 1;
  const double factor = peak > 0.0 ? std::min(options_.target / peak, options_.maxStepUp) : options_.maxStepUp;
  const int direction = factor > 1.0 ? 1 : -1;
  // Back the other way after an overshoot the camera's rounding caused (whole dB of gain), with the
  // peak inside the hold band: its steps are coarser than the tolerance, and asking again would hunt.
  if (!settledBefore && rounded_ && lastDirection_ == -direction && off <= options_.holdBand) {
    settle(AutoExposureState::Converged, seq);
    return std::nullopt;
  }
  lastDirection_ = direction;
  if (report_.state != AutoExposureState::AtLimit) report_.state = AutoExposureState::Converging;
  return propose(factor, seq);
}

std::optional<ExposureSetting> AutoExposure::propose(double factor, uint64_t seq) {
  const ExposureSetting next =
      allocate(report_.setting.brightness() * factor, options_.exposureUs, options_.gainDb, report_.setting.gainDb);
  if (sameSetting(next, report_.setting)) {
    // Nothing left to turn: the longest exposure at the highest gain, or the shortest at the lowest.
    if (report_.state != AutoExposureState::AtLimit) settle(AutoExposureState::AtLimit, seq);
    return std::nullopt;
  }
  if (report_.state == AutoExposureState::AtLimit) report_.state = AutoExposureState::Converging;
  waiting_ = true;
  proposed_ = next;
  return next;
}

void AutoExposure::applied(const ExposureSetting& setting, uint64_t seqAtApply) {
  const bool unchanged = sameSetting(setting, report_.setting);
  rounded_ = std::abs(setting.brightness() / std::max(proposed_.brightness(), 1e-12) - 1.0) > 0.01;
  if (!unchanged) report_.changes += 1;
  report_.setting = setting;
  waiting_ = false;
  sinceChange_ = 0;
  anyIgnore_ = true;
  ignoreUpTo_ = seqAtApply + static_cast<uint64_t>(options_.latencyFrames);
  // The source rounded the proposal back to what it had (a gain of whole dB): there is no finer
  // step to take, so hold where it is rather than ask again and again.
  if (unchanged) settle(AutoExposureState::AtLimit, seqAtApply);
}

void AutoExposure::settle(AutoExposureState state, uint64_t seq) {
  report_.state = state;
  lastDirection_ = 0;
  report_.framesNeeded = seq > disturbedAt_ ? seq - disturbedAt_ : 0;
}

}  // namespace flame::capture
