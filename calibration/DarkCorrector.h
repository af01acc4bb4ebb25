// DarkCorrector: applies a MasterDark to frames — matching, float subtraction, clamping, hot-pixel repair.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calibration/MasterDark.h"
#include "capture/CaptureSource.h"
#include "capture/Frame.h"
#include "capture/RecordingInfo.h"
#include "capture/Result.h"

namespace flame::calibration {

struct ApplyOptions {
  /// Allow frames of another exposure when the dark carries a bias: the dark current is scaled as
  /// bias + (dark − bias) · t / t_dark. Without a bias, a different exposure is refused regardless.
  bool scaleExposure = false;
  bool repairHotPixels = true;
  double exposureTolerance = 1e-3;  ///< relative (and at least 1 µs)
  double gainToleranceDb = 0.01;
};

/// Subtracts a dark from raw frames. Raw frames are never modified (apply() writes a new image;
/// applyInPlace() works on a copy the caller owns). Thread-safe: apply() may run on several threads
/// at once (the exposure-scaled level is cached behind a mutex).
///
/// Hot pixels are replaced by the median of their non-hot 8-neighbours inside the image (after
/// subtraction); a hot pixel with no such neighbour is set to 0.
class DarkCorrector {
 public:
  explicit DarkCorrector(MasterDark dark, ApplyOptions options = {}, std::string name = {});
  /// Loads NAME.fldark and makes a corrector; errors name the file.
  static Result<std::unique_ptr<DarkCorrector>> open(const std::string& path, ApplyOptions options = {});
  /// The calibration a recording names in recording.json (a relative path is taken from the folder
  /// that holds the recording), checked against the recording's camera, size, depth and ROI.
  static Result<std::unique_ptr<DarkCorrector>> forRecording(const capture::RecordingInfo& info,
                                                             const std::string& recordingDir,
                                                             ApplyOptions options = {});

  const MasterDark& dark() const { return dark_; }
  const std::string& name() const { return name_; }

  /// Refuses a camera other than the dark's (model, serial, ROI, size, bit depth) or, with exposure
  /// and gain reported, settings other than the dark's. One line naming the dark and what differs.
  Status matchSource(const capture::SourceInfo& info) const;
  Status matchRecording(const capture::RecordingInfo& info) const;
  /// Size, bit depth, gain and exposure of one frame (exposure may differ when scaling is possible).
  Status matchFrame(const capture::FrameInfo& info, int width, int height) const;

  /// Dark-subtracted frame as CV_32FC1 DN, clamped at 0, hot pixels repaired.
  Result<cv::Mat> apply(const capture::Frame& frame) const;
  /// The same into `out` (reallocated only when its size or type is wrong): the allocation-free path.
  Status apply(const capture::Frame& frame, cv::Mat& out) const;
  /// 16-bit variant on a frame the caller owns: rounded, clamped to [0, 65535].
  Status applyInPlace(capture::Frame& frame) const;

 private:
  struct HotPixel {
    int index;
    int count;
    int neighbours[8];
  };
  template <typename T>
  void repair(cv::Mat& image) const;
  std::shared_ptr<const cv::Mat> levelFor(double exposureUs) const;
  Status matchCamera(const std::string& model, const std::string& serial, const capture::Roi& roi, int width,
                     int height, int bitDepth, const std::string& what) const;

  MasterDark dark_;
  ApplyOptions options_;
  std::string name_;
  std::vector<HotPixel> hot_;
  std::shared_ptr<const cv::Mat> level_;
  mutable std::mutex cacheMutex_;
  mutable double cachedExposureUs_ = -1.0;
  mutable std::shared_ptr<const cv::Mat> cachedLevel_;
};

}  // namespace flame::calibration
