// DarkBuilder: stacking, per-pixel combination, hot-pixel detection and the light-leak checks.
#include "calibration/DarkBuilder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <mutex>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "calibration/RobustStats.h"
#include "capture/Acquisition.h"
#include "capture/RecordingInfo.h"
#include "capture/RecordingReader.h"

namespace flame::calibration {

namespace {

// Quantisation noise of integer samples (1/√12 DN): the least spread sigma clipping assumes, so
// that a pixel whose samples are mostly one integer does not lose every other sample.
constexpr float kClipFloor = 0.288675f;
// Least spatial spreads the hot-pixel test assumes, for sensors (or simulations) with almost no
// fixed-pattern noise: without them every pixel a fraction of a DN off would count as hot.
constexpr double kLevelSigmaFloor = 0.25;
constexpr double kNoiseSigmaFloor = 0.1;
constexpr int kRegionBlock = 16;

std::string fmt(double v, int decimals = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string isoTime(int64_t ns) {
  if (ns <= 0) return capture::isoTimeNow();
  std::time_t s = static_cast<std::time_t>(ns / 1000000000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[64];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>((ns / 1000000) % 1000));
  return out;
}

bool sameExposure(double a, double b) { return std::fabs(a - b) <= std::max(1.0, 1e-3 * std::max(a, b)); }
bool sameGain(double a, double b) { return std::fabs(a - b) <= 0.01; }

}  // namespace

Status DarkBuilderOptions::check() const {
  if (!(clipSigma >= 0.5 && clipSigma <= 100.0))
    return fail("--sigma: " + fmt(clipSigma, 2) + " is outside [0.5, 100]");
  if (!(hotSigma >= 0.5 && hotSigma <= 1000.0))
    return fail("--hot-sigma: " + fmt(hotSigma, 2) + " is outside [0.5, 1000]");
  if (minFrames < 2) return fail("dark builder: at least 2 frames are needed for a noise map");
  if (maxStackFrames < minFrames) return fail("dark builder: maxStackFrames is below minFrames");
  if (!(maxMedianFraction > 0.0 && maxMedianFraction <= 1.0) ||
      !(maxRegionFraction > 0.0 && maxRegionFraction <= 1.0) ||
      !(maxDarkCurrentFraction > 0.0 && maxDarkCurrentFraction <= 1.0))
    return fail("dark builder: light-leak limits must lie in (0, 1]");
  if (!(lightSigma >= 1.0 && lightSigma <= 1000.0)) return fail("dark builder: light sigma must lie in [1, 1000]");
  if (minLightCluster < 2) return fail("dark builder: a light cluster needs at least 2 pixels");
  if (bias && bias->header.imageType != ImageType::Bias)
    return fail("--bias: " + (biasPath.empty() ? std::string("the bias") : biasPath) +
                " is a dark, not a bias (IMAGETYP must be 'bias')");
  if (bias && imageType == ImageType::Bias) return fail("--bias: a bias is not built from another bias");
  return {};
}

DarkBuilder::DarkBuilder(DarkBuilderOptions options, CameraIdentity camera)
    : options_(std::move(options)), camera_(std::move(camera)) {}

std::string DarkBuilder::name() const { return camera_.source.empty() ? std::string("dark frames") : camera_.source; }

std::size_t DarkBuilder::memoryBytes(const DarkBuilderOptions& options, std::size_t frames, int width, int height) {
  std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (options.method == CombineMethod::Mean) return pixels * 2 * sizeof(double);
  return frames * pixels * sizeof(uint16_t);
}

Status DarkBuilder::add(const capture::Frame& frame) {
  if (finished_) return fail(name() + ": the dark was already combined");
  if (frame.image.empty() || frame.image.type() != CV_16UC1)
    return fail(name() + ": frame " + std::to_string(count_ + skipped_) + " is not a 16-bit single-channel image");
  if (frame.info.status != capture::FrameStatus::Complete) {
    ++skipped_;
    return {};
  }
  const capture::FrameInfo& info = frame.info;
  std::string which = name() + ": frame " + std::to_string(count_ + skipped_);
  if (count_ == 0) {
    FLAME_TRY(options_.check());
    if (!capture::isSupportedBitDepth(info.bitDepth))
      return fail(which + ": bit depth " + std::to_string(info.bitDepth) + " is not 8, 10, 12 or 16");
    first_ = info;
    width_ = frame.width();
    height_ = frame.height();
    if (options_.bias) FLAME_TRY(checkBias(*options_.bias));
    std::size_t pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    if (options_.method == CombineMethod::Mean) {
      mean_.assign(pixels, 0.0);
      m2_.assign(pixels, 0.0);
    }
  } else {
    if (frame.width() != width_ || frame.height() != height_)
      return fail(which + " is " + std::to_string(frame.width()) + "x" + std::to_string(frame.height()) +
                  ", the first was " + std::to_string(width_) + "x" + std::to_string(height_));
    if (info.bitDepth != first_.bitDepth)
      return fail(which + " has bit depth " + std::to_string(info.bitDepth) + ", the first had " +
                  std::to_string(first_.bitDepth));
    if (!sameExposure(info.exposureUs, first_.exposureUs))
      return fail(which + " has exposure " + fmt(info.exposureUs) + " us, the first had " + fmt(first_.exposureUs) +
                  " us: a dark combines frames of one exposure");
    if (!sameGain(info.gainDb, first_.gainDb))
      return fail(which + " has gain " + fmt(info.gainDb, 2) + " dB, the first had " + fmt(first_.gainDb, 2) + " dB");
  }

  if (options_.method == CombineMethod::Mean) {
    // Welford's update: numerically stable in one pass, so the memory does not grow with N.
    double n = static_cast<double>(count_ + 1);
    for (int y = 0; y < height_; ++y) {
      const uint16_t* row = frame.image.ptr<uint16_t>(y);
      double* mean = mean_.data() + static_cast<std::size_t>(y) * width_;
      double* m2 = m2_.data() + static_cast<std::size_t>(y) * width_;
      for (int x = 0; x < width_; ++x) {
        double v = row[x];
        double d = v - mean[x];
        mean[x] += d / n;
        m2[x] += d * (v - mean[x]);
      }
    }
  } else {
    if (stack_.size() >= options_.maxStackFrames)
      return fail(name() + ": " + std::string(toString(options_.method)) + " keeps every frame and is limited to " +
                  std::to_string(options_.maxStackFrames) + " frames (use --method mean for more)");
    if (memoryBytes(options_, stack_.size() + 1, width_, height_) > options_.maxStackBytes)
      return fail(name() + ": " + std::to_string(stack_.size() + 1) + " frames of " + std::to_string(width_) + "x" +
                  std::to_string(height_) + " exceed the " + std::to_string(options_.maxStackBytes >> 20) +
                  " MiB the " + std::string(toString(options_.method)) + " stack may use (use --method mean)");
    stack_.push_back(frame.image.clone());
  }
  ++count_;
  return {};
}

Status DarkBuilder::checkBias(const MasterDark& bias) const {
  const DarkHeader& b = bias.header;
  std::string what = "--bias: " + (options_.biasPath.empty() ? std::string("the bias") : options_.biasPath);
  if (b.width != width_ || b.height != height_)
    return fail(what + " is " + std::to_string(b.width) + "x" + std::to_string(b.height) + ", the frames are " +
                std::to_string(width_) + "x" + std::to_string(height_));
  if (b.bitDepth != first_.bitDepth)
    return fail(what + " is " + std::to_string(b.bitDepth) + "-bit, the frames are " + std::to_string(first_.bitDepth) +
                "-bit");
  if (!sameGain(b.gainDb, first_.gainDb))
    return fail(what + " was taken at gain " + fmt(b.gainDb, 2) + " dB, the frames at " + fmt(first_.gainDb, 2) +
                " dB");
  if (!(b.exposureUs < first_.exposureUs) && !sameExposure(b.exposureUs, first_.exposureUs))
    return fail(what + " has exposure " + fmt(b.exposureUs) + " us, longer than the dark's " + fmt(first_.exposureUs) +
                " us");
  if (!b.cameraModel.empty() && !camera_.model.empty() && b.cameraModel != camera_.model)
    return fail(what + " is from a " + b.cameraModel + ", the frames from a " + camera_.model);
  if (!b.cameraSerial.empty() && !camera_.serial.empty() && b.cameraSerial != camera_.serial)
    return fail(what + " is from camera " + b.cameraSerial + ", the frames from " + camera_.serial);
  if (!(effectiveRoi(b.roi, b.width, b.height) == effectiveRoi(camera_.roi, width_, height_))) {
    auto text = [](const capture::Roi& r) { return r.empty() ? std::string("full frame") : r.toString(); };
    return fail(what + " covers ROI " + text(b.roi) + ", the frames " + text(camera_.roi));
  }
  return {};
}

void DarkBuilder::combineStack(MasterDark& dark) {
  const std::size_t n = stack_.size();
  std::vector<float> values(n), scratch(n);
  std::vector<const uint16_t*> rows(n);
  const float clip = static_cast<float>(options_.clipSigma);
  uint64_t rejected = 0;
  for (int y = 0; y < height_; ++y) {
    for (std::size_t k = 0; k < n; ++k) rows[k] = stack_[k].ptr<uint16_t>(y);
    float* level = dark.level.ptr<float>(y);
    float* noise = dark.noise.ptr<float>(y);
    for (int x = 0; x < width_; ++x) {
      for (std::size_t k = 0; k < n; ++k) values[k] = rows[k][x];
      PixelEstimate e = options_.method == CombineMethod::Median
                            ? medianEstimate(values.data(), n, scratch.data())
                            : sigmaClipEstimate(values.data(), n, clip, kClipFloor, scratch.data());
      level[x] = e.level;
      noise[x] = e.noise;
      rejected += static_cast<uint64_t>(e.rejected);
    }
  }
  rejectedFraction_ = static_cast<double>(rejected) / (static_cast<double>(n) * width_ * height_);
}

Status DarkBuilder::checkLight(const MasterDark& dark) const {
  const DarkHeader& h = dark.header;
  const double full = h.fullScale();
  const std::string kind(toString(h.imageType));
  const std::string advice = "; is the lens covered and the flame out? (a " + kind + " is taken in darkness)";
  RobustSpread all = robustSpread(dark.level);
  if (all.median > options_.maxMedianFraction * full)
    return fail(name() + ": not a " + kind + ": the median level is " + fmt(all.median) + " DN, " +
                fmt(100.0 * all.median / full) + "% of full scale (limit " + fmt(100.0 * options_.maxMedianFraction) +
                "%)" + advice);
  // A fresh Mat: assigning an expression to a header that shares dark.level would write into it.
  cv::Mat signal;
  if (!h.hasBias) {
    signal = dark.level;
  } else {
    cv::subtract(dark.level, dark.bias, signal);
    double current = robustSpread(signal).median;
    if (current > options_.maxDarkCurrentFraction * full)
      return fail(name() + ": not a " + kind + ": the median level is " + fmt(current) + " DN above the bias, " +
                  fmt(100.0 * current / full) + "% of full scale (limit " +
                  fmt(100.0 * options_.maxDarkCurrentFraction) + "%)" + advice);
  }
  // Lit pixels in a cluster. Outliers in level (bright) or in temporal noise (flickering) against
  // the sensor's own spread: hot pixels are such outliers too, but isolated; a flame, however
  // narrow, is a connected streak of them. This catches what block medians cannot: a 2-px flame
  // moves no 16×16 block's median.
  {
    RobustSpread lv = robustSpread(signal);
    RobustSpread nz = robustSpread(dark.noise);
    const float levelLimit = static_cast<float>(lv.median + options_.lightSigma * std::max(lv.sigma, kLevelSigmaFloor));
    // The noise map of a median (MAD of integer samples) is coarsely quantised, its spread small
    // beside its steps: a flicker must also double the typical noise.
    const float noiseLimit = static_cast<float>(
        std::max(nz.median + options_.lightSigma * std::max(nz.sigma, kNoiseSigmaFloor), 2.0 * nz.median));
    cv::Mat lit = (signal > levelLimit) | (dark.noise > noiseLimit);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(lit, labels, stats, centroids, 8, CV_32S);
    int best = 0, bestArea = 0;
    for (int i = 1; i < n; ++i) {
      const int area = stats.at<int>(i, cv::CC_STAT_AREA);
      if (area > bestArea) {
        bestArea = area;
        best = i;
      }
    }
    if (bestArea >= options_.minLightCluster) {
      const int x = stats.at<int>(best, cv::CC_STAT_LEFT), y = stats.at<int>(best, cv::CC_STAT_TOP);
      const int cw = stats.at<int>(best, cv::CC_STAT_WIDTH), ch = stats.at<int>(best, cv::CC_STAT_HEIGHT);
      cv::Mat inside = labels(cv::Rect(x, y, cw, ch)) == best;
      const double excess = cv::mean(signal(cv::Rect(x, y, cw, ch)), inside)[0] - lv.median;
      return fail(name() + ": not a " + kind + ": " + std::to_string(bestArea) + " lit pixels together in the " +
                  std::to_string(cw) + "x" + std::to_string(ch) + " region at (" + std::to_string(x) + "," +
                  std::to_string(y) + "), " + fmt(excess) + " DN above the sensor's level on average or flickering " +
                  "(hot pixels stand alone; a cluster of " + std::to_string(options_.minLightCluster) +
                  " or more is light)" + advice);
    }
  }
  // Block medians ignore hot pixels and temporal noise; a bright region (a flame, light through a
  // gap) moves whole blocks.
  const int bw = std::min(kRegionBlock, signal.cols), bh = std::min(kRegionBlock, signal.rows);
  std::vector<float> block(static_cast<std::size_t>(bw) * bh);
  double lo = INFINITY, hi = -INFINITY;
  int hiX = 0, hiY = 0;
  for (int by = 0; by + bh <= signal.rows; by += bh) {
    for (int bx = 0; bx + bw <= signal.cols; bx += bw) {
      std::size_t i = 0;
      for (int y = by; y < by + bh; ++y) {
        const float* row = signal.ptr<float>(y);
        for (int x = bx; x < bx + bw; ++x) block[i++] = row[x];
      }
      double m = medianInPlace(block.data(), block.size());
      lo = std::min(lo, m);
      if (m > hi) {
        hi = m;
        hiX = bx;
        hiY = by;
      }
    }
  }
  if (hi - lo > options_.maxRegionFraction * full)
    return fail(name() + ": not a " + kind + ": the region at (" + std::to_string(hiX) + "," + std::to_string(hiY) +
                ") is " + fmt(hi - lo) + " DN brighter than the darkest region (limit " +
                fmt(options_.maxRegionFraction * full) + " DN)" + advice);
  return {};
}

Result<MasterDark> DarkBuilder::finish() {
  if (finished_) return fail(name() + ": the dark was already combined");
  if (count_ < options_.minFrames)
    return fail(name() + ": " + std::to_string(count_) + " complete frames (" + std::to_string(skipped_) +
                " incomplete skipped); at least " + std::to_string(options_.minFrames) + " are needed");
  finished_ = true;
  MasterDark dark;
  dark.level.create(height_, width_, CV_32FC1);
  dark.noise.create(height_, width_, CV_32FC1);
  if (options_.method == CombineMethod::Mean) {
    double n = static_cast<double>(count_);
    for (int y = 0; y < height_; ++y) {
      float* level = dark.level.ptr<float>(y);
      float* noise = dark.noise.ptr<float>(y);
      const std::size_t off = static_cast<std::size_t>(y) * width_;
      for (int x = 0; x < width_; ++x) {
        level[x] = static_cast<float>(mean_[off + x]);
        noise[x] = static_cast<float>(std::sqrt(m2_[off + x] / (n - 1.0)));
      }
    }
    rejectedFraction_ = 0.0;
    std::vector<double>().swap(mean_);
    std::vector<double>().swap(m2_);
  } else {
    combineStack(dark);
    std::vector<cv::Mat>().swap(stack_);
  }

  DarkHeader& h = dark.header;
  h.imageType = options_.imageType;
  h.exposureUs = first_.exposureUs;
  h.gainDb = first_.gainDb;
  h.bitDepth = first_.bitDepth;
  h.width = width_;
  h.height = height_;
  h.roi = camera_.roi;
  h.cameraModel = camera_.model;
  h.cameraSerial = camera_.serial;
  h.sensorTemperatureC = options_.sensorTemperatureC;
  h.frameCount = static_cast<int>(count_);
  h.method = options_.method;
  h.clipSigma = options_.clipSigma;
  h.clippedFraction = rejectedFraction_;
  h.hotSigma = options_.hotSigma;
  h.dateObs = isoTime(first_.hostTimestampNs);
  h.source = camera_.source;
  if (options_.bias) {
    h.hasBias = true;
    h.biasFile = options_.biasPath;
    h.biasExposureUs = options_.bias->header.exposureUs;
    dark.bias = options_.bias->level.clone();
  }

  // Hot pixels: far above the sensor's own distribution in level or in noise (telegraph and
  // high-dark-current pixels are noisy before they are bright).
  RobustSpread level = robustSpread(dark.level);
  RobustSpread noise = robustSpread(dark.noise);
  const float levelLimit =
      static_cast<float>(level.median + options_.hotSigma * std::max(level.sigma, kLevelSigmaFloor));
  const float noiseLimit =
      static_cast<float>(noise.median + options_.hotSigma * std::max(noise.sigma, kNoiseSigmaFloor));
  dark.hotMask = cv::Mat::zeros(height_, width_, CV_8UC1);
  int hot = 0;
  for (int y = 0; y < height_; ++y) {
    const float* l = dark.level.ptr<float>(y);
    const float* s = dark.noise.ptr<float>(y);
    uint8_t* m = dark.hotMask.ptr<uint8_t>(y);
    for (int x = 0; x < width_; ++x) {
      if (l[x] > levelLimit || s[x] > noiseLimit) {
        m[x] = kHotPixel;
        ++hot;
      }
    }
  }
  h.hotPixelCount = hot;

  if (options_.checkLight) FLAME_TRY(checkLight(dark));
  FLAME_TRY(dark.validate(name()));
  return dark;
}

Result<MasterDark> DarkBuilder::fromSequence(capture::FrameSequence& sequence, std::size_t frames,
                                             const DarkBuilderOptions& options, CameraIdentity camera,
                                             const ProgressFn& progress) {
  FLAME_TRY(options.check());
  if (camera.source.empty()) camera.source = sequence.path();
  if (auto* recording = dynamic_cast<capture::RecordingReader*>(&sequence)) {
    const capture::RecordingInfo& info = recording->info();
    if (camera.model.empty()) camera.model = info.model;
    if (camera.serial.empty()) camera.serial = info.serial;
    if (camera.roi.empty()) camera.roi = info.roi;
  }
  const std::size_t available = sequence.size();
  if (frames == 0) frames = available;
  if (frames > available)
    return fail(camera.source + ": holds " + std::to_string(available) + " frames, " + std::to_string(frames) +
                " were asked for");
  if (options.method != CombineMethod::Mean) {
    if (frames > options.maxStackFrames)
      return fail(camera.source + ": " + std::string(toString(options.method)) + " is limited to " +
                  std::to_string(options.maxStackFrames) + " frames, " + std::to_string(frames) +
                  " were asked for (use --method mean)");
    if (memoryBytes(options, frames, sequence.width(), sequence.height()) > options.maxStackBytes)
      return fail(camera.source + ": " + std::to_string(frames) + " frames of " + std::to_string(sequence.width()) +
                  "x" + std::to_string(sequence.height()) + " exceed the " +
                  std::to_string(options.maxStackBytes >> 20) + " MiB stack limit (use --method mean)");
  }
  DarkBuilder builder(options, camera);
  capture::Frame frame;
  for (std::size_t i = 0; i < frames; ++i) {
    FLAME_TRY(sequence.read(i, frame));
    FLAME_TRY(builder.add(frame));
    if (progress) progress(i + 1, frames);
  }
  return builder.finish();
}

namespace {

// Feeds the builder on a worker thread, so the source's thread only queues references. Stops
// taking frames once it has enough; the first error sticks.
class BuilderConsumer : public capture::QueuedConsumer {
 public:
  BuilderConsumer(DarkBuilder& builder, std::size_t wanted, std::size_t depth)
      : QueuedConsumer(depth), builder_(builder), wanted_(wanted) {}
  std::string name() const override { return "dark builder"; }
  Status status() const {
    std::lock_guard lock(mutex_);
    return status_;
  }
  bool done() const { return doneFlag_.load(); }

 protected:
  void process(const capture::Frame& frame) override {
    std::lock_guard lock(mutex_);
    if (!status_ || builder_.count() >= wanted_) return;
    status_ = builder_.add(frame);
    if (!status_ || builder_.count() >= wanted_) doneFlag_.store(true);
  }

 private:
  DarkBuilder& builder_;
  std::size_t wanted_;
  mutable std::mutex mutex_;
  Status status_;
  std::atomic<bool> doneFlag_{false};
};

}  // namespace

Result<MasterDark> DarkBuilder::fromSource(capture::CaptureSource& source, std::size_t frames,
                                           const DarkBuilderOptions& options, double timeoutS) {
  FLAME_TRY(options.check());
  if (frames < options.minFrames)
    return fail("--frames: at least " + std::to_string(options.minFrames) + " are needed");
  capture::SourceInfo info = source.info();
  CameraIdentity camera{info.model, info.serial, info.roi, info.uri};
  if (options.method != CombineMethod::Mean && frames > options.maxStackFrames)
    return fail(info.uri + ": " + std::string(toString(options.method)) + " is limited to " +
                std::to_string(options.maxStackFrames) + " frames, " + std::to_string(frames) + " were asked for");
  DarkBuilder builder(options, camera);
  // Deep enough to hold every buffer of a default pool: an unpaced replay then waits for the
  // builder instead of overflowing the queue.
  BuilderConsumer consumer(builder, frames, 64);
  capture::Acquisition acquisition(source);
  acquisition.addConsumer(consumer);
  consumer.startWorker();
  Status started = acquisition.start();
  if (!started) {
    consumer.finish();
    return fail(info.uri + ": " + started.error());
  }
  // No frame limit on the acquisition: frames lost on the way (a full queue, incomplete frames)
  // are made up by taking more, and the consumer ignores what comes after it has enough.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutS);
  Status ended;
  bool timedOut = false;
  while (!consumer.done()) {
    if (timeoutS > 0.0 && std::chrono::steady_clock::now() >= deadline) {
      timedOut = true;
      break;
    }
    ended = acquisition.wait(0, 0.05);
    if (!ended || !source.running()) break;  // lost, or a replay that ran out of frames
  }
  acquisition.stop();
  consumer.finish();
  FLAME_TRY(consumer.status());
  if (!ended) return fail(info.uri + ": " + ended.error());
  if (builder.count() < frames)
    return fail(info.uri + ": only " + std::to_string(builder.count()) + " of " + std::to_string(frames) +
                " complete frames arrived" +
                (builder.skipped() ? " (" + std::to_string(builder.skipped()) + " incomplete)" : "") +
                (consumer.drops() ? " (" + std::to_string(consumer.drops()) + " dropped by a full queue)" : "") +
                (timedOut ? " within --timeout " + fmt(timeoutS) + " s" : ""));
  return builder.finish();
}

}  // namespace flame::calibration
