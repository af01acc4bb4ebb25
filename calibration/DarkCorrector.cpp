// DarkCorrector: the per-frame subtraction (vectorisable inner loops) and every matching check.
#include "calibration/DarkCorrector.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <filesystem>

#include "calibration/DarkFile.h"

namespace flame::calibration {

namespace {

std::string fmt(double v, int decimals = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string roiText(const capture::Roi& r) { return r.empty() ? std::string("full frame") : r.toString(); }

template <typename T>
T medianOf(T* v, int n) {
  std::nth_element(v, v + n / 2, v + n);
  T upper = v[n / 2];
  if (n % 2) return upper;
  T lower = *std::max_element(v, v + n / 2);
  return static_cast<T>((lower + upper) / 2);
}

}  // namespace

DarkCorrector::DarkCorrector(MasterDark dark, ApplyOptions options, std::string name)
    : dark_(std::move(dark)), options_(options), name_(std::move(name)) {
  if (name_.empty()) name_ = "the dark";
  assert(dark_.level.type() == CV_32FC1 && dark_.hotMask.type() == CV_8UC1);
  level_ = std::make_shared<const cv::Mat>(dark_.level);
  const int w = dark_.level.cols, h = dark_.level.rows;
  for (int y = 0; y < h; ++y) {
    const uint8_t* m = dark_.hotMask.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      if (m[x] != kHotPixel) continue;
      HotPixel p{y * w + x, 0, {}};
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          int nx = x + dx, ny = y + dy;
          if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
          if (dark_.hotMask.at<uint8_t>(ny, nx) == kHotPixel) continue;
          p.neighbours[p.count++] = ny * w + nx;
        }
      }
      hot_.push_back(p);
    }
  }
}

Result<std::unique_ptr<DarkCorrector>> DarkCorrector::open(const std::string& path, ApplyOptions options) {
  auto dark = loadDark(path);
  if (!dark) return std::move(dark).takeError();
  return std::make_unique<DarkCorrector>(std::move(*dark), options, path);
}

Result<std::unique_ptr<DarkCorrector>> DarkCorrector::forRecording(const capture::RecordingInfo& info,
                                                                   const std::string& recordingDir,
                                                                   ApplyOptions options) {
  if (info.calibration.empty())
    return fail(recordingDir + ": the recording names no dark calibration (pass one with --dark)");
  std::filesystem::path p(info.calibration);
  if (p.is_relative()) p = std::filesystem::path(recordingDir).lexically_normal().parent_path() / p;
  auto corrector = open(p.string(), options);
  if (!corrector) return fail(recordingDir + ": calibration " + corrector.error());
  FLAME_TRY((*corrector)->matchRecording(info));
  return corrector;
}

Status DarkCorrector::matchCamera(const std::string& model, const std::string& serial, const capture::Roi& roi,
                                  int width, int height, int bitDepth, const std::string& what) const {
  const DarkHeader& h = dark_.header;
  if (!h.cameraModel.empty() && !model.empty() && h.cameraModel != model)
    return fail(name_ + ": the dark is from a " + h.cameraModel + ", " + what + " from a " + model);
  if (!h.cameraSerial.empty() && !serial.empty() && h.cameraSerial != serial)
    return fail(name_ + ": the dark is from camera serial " + h.cameraSerial + ", " + what + " from serial " + serial);
  if (width != h.width || height != h.height)
    return fail(name_ + ": the dark is " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", " + what +
                " " + std::to_string(width) + "x" + std::to_string(height));
  if (bitDepth != h.bitDepth)
    return fail(name_ + ": the dark is " + std::to_string(h.bitDepth) + "-bit, " + what + " " +
                std::to_string(bitDepth) + "-bit");
  if (!(effectiveRoi(h.roi, h.width, h.height) == effectiveRoi(roi, width, height)))
    return fail(name_ + ": the dark covers ROI " + roiText(h.roi) + ", " + what + " ROI " + roiText(roi));
  return {};
}

Status DarkCorrector::matchSource(const capture::SourceInfo& info) const {
  FLAME_TRY(matchCamera(info.model, info.serial, info.roi, info.width, info.height, info.bitDepth,
                        "the source " + info.uri + " is"));
  if (info.exposureUs > 0.0 || info.gainDb != 0.0) {
    capture::FrameInfo f;
    f.exposureUs = info.exposureUs;
    f.gainDb = info.gainDb;
    f.bitDepth = info.bitDepth;
    FLAME_TRY(matchFrame(f, info.width, info.height));
  }
  return {};
}

Status DarkCorrector::matchRecording(const capture::RecordingInfo& info) const {
  return matchCamera(info.model, info.serial, info.roi, info.width, info.height, info.bitDepth, "the recording is");
}

Status DarkCorrector::matchFrame(const capture::FrameInfo& info, int width, int height) const {
  const DarkHeader& h = dark_.header;
  if (width != h.width || height != h.height)
    return fail(name_ + ": the dark is " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", the frame " +
                std::to_string(width) + "x" + std::to_string(height));
  if (info.bitDepth != h.bitDepth)
    return fail(name_ + ": the dark is " + std::to_string(h.bitDepth) + "-bit, the frame " +
                std::to_string(info.bitDepth) + "-bit");
  if (std::fabs(info.gainDb - h.gainDb) > options_.gainToleranceDb)
    return fail(name_ + ": the dark was taken at gain " + fmt(h.gainDb, 2) + " dB, the frame at " +
                fmt(info.gainDb, 2) + " dB (bias and dark current change with gain: take a dark at this gain)");
  double tol = std::max(1.0, options_.exposureTolerance * std::max(info.exposureUs, h.exposureUs));
  if (std::fabs(info.exposureUs - h.exposureUs) > tol) {
    std::string what = name_ + ": the dark was taken at exposure " + fmt(h.exposureUs) + " us, the frame at " +
                       fmt(info.exposureUs) + " us";
    if (!options_.scaleExposure)
      return fail(what + (h.hasBias ? " (allow exposure scaling to scale the dark current with its bias)"
                                    : " (take a dark at this exposure)"));
    if (!h.hasBias) return fail(what + " and it cannot be scaled: it was built without a bias");
    if (info.exposureUs < h.biasExposureUs)
      return fail(what + ", shorter than its bias's " + fmt(h.biasExposureUs) + " us: cannot scale below the bias");
    if (!(h.exposureUs > h.biasExposureUs))
      return fail(what + " and it cannot be scaled: its bias has the same exposure");
  }
  return {};
}

std::shared_ptr<const cv::Mat> DarkCorrector::levelFor(double exposureUs) const {
  const DarkHeader& h = dark_.header;
  double tol = std::max(1.0, options_.exposureTolerance * std::max(exposureUs, h.exposureUs));
  if (std::fabs(exposureUs - h.exposureUs) <= tol) return level_;
  std::lock_guard lock(cacheMutex_);
  if (cachedLevel_ && cachedExposureUs_ == exposureUs) return cachedLevel_;
  // Dark current grows linearly with exposure beyond the bias's own (t − t_bias)/(t_dark − t_bias),
  // which is t/t_dark for a zero-length bias.
  const float scale = static_cast<float>((exposureUs - h.biasExposureUs) / (h.exposureUs - h.biasExposureUs));
  auto m = std::make_shared<cv::Mat>(dark_.level.rows, dark_.level.cols, CV_32FC1);
  for (int y = 0; y < m->rows; ++y) {
    const float* d = dark_.level.ptr<float>(y);
    const float* b = dark_.bias.ptr<float>(y);
    float* o = m->ptr<float>(y);
    for (int x = 0; x < m->cols; ++x) o[x] = std::max(0.0f, b[x] + (d[x] - b[x]) * scale);
  }
  cachedExposureUs_ = exposureUs;
  cachedLevel_ = m;
  return m;
}

template <typename T>
void DarkCorrector::repair(cv::Mat& image) const {
  // Neighbours are never hot, so their values are final when a hot pixel reads them.
  const int w = image.cols;
  auto at = [&](int index) -> T& { return image.ptr<T>(index / w)[index % w]; };
  T v[8];
  for (const HotPixel& p : hot_) {
    for (int i = 0; i < p.count; ++i) v[i] = at(p.neighbours[i]);
    at(p.index) = p.count ? medianOf(v, p.count) : T(0);
  }
}

Result<cv::Mat> DarkCorrector::apply(const capture::Frame& frame) const {
  cv::Mat out;
  FLAME_TRY(apply(frame, out));
  return out;
}

Status DarkCorrector::apply(const capture::Frame& frame, cv::Mat& out) const {
  if (frame.image.type() != CV_16UC1) return fail(name_ + ": the frame is not a 16-bit single-channel image");
  FLAME_TRY(matchFrame(frame.info, frame.width(), frame.height()));
  std::shared_ptr<const cv::Mat> level = levelFor(frame.info.exposureUs);
  out.create(frame.height(), frame.width(), CV_32FC1);
  const int w = frame.width();
  for (int y = 0; y < frame.height(); ++y) {
    const uint16_t* __restrict raw = frame.image.ptr<uint16_t>(y);
    const float* __restrict l = level->ptr<float>(y);
    float* __restrict o = out.ptr<float>(y);
    for (int x = 0; x < w; ++x) o[x] = std::max(0.0f, static_cast<float>(raw[x]) - l[x]);
  }
  if (options_.repairHotPixels) repair<float>(out);
  return {};
}

Status DarkCorrector::applyInPlace(capture::Frame& frame) const {
  if (frame.image.type() != CV_16UC1) return fail(name_ + ": the frame is not a 16-bit single-channel image");
  FLAME_TRY(matchFrame(frame.info, frame.width(), frame.height()));
  std::shared_ptr<const cv::Mat> level = levelFor(frame.info.exposureUs);
  const int w = frame.width();
  for (int y = 0; y < frame.height(); ++y) {
    uint16_t* __restrict raw = frame.image.ptr<uint16_t>(y);
    const float* __restrict l = level->ptr<float>(y);
    // Levels are never negative (the loader and the scaling guarantee it), so raw − level + 0.5 never
    // exceeds 65535.5 and only the lower clamp is needed.
    for (int x = 0; x < w; ++x)
      raw[x] = static_cast<uint16_t>(static_cast<int>(std::max(0.0f, static_cast<float>(raw[x]) - l[x] + 0.5f)));
  }
  if (options_.repairHotPixels) repair<uint16_t>(frame.image);
  return {};
}

}  // namespace flame::calibration
