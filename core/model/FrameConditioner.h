// FrameConditioner: turns a raw frame into the float image the model sees (dark subtraction, ROI crop).
#pragma once

#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "calibration/DarkCorrector.h"
#include "capture/Frame.h"
#include "capture/Result.h"
#include "capture/Roi.h"

namespace flame::model {

/// Subtracts the dark (a calibration::DarkCorrector, or a plain level image), then crops to the
/// ROI and converts to CV_32F. The result is on the dark-subtracted scale: digital numbers above
/// the dark level. Thread-safe after construction (apply() is const; DarkCorrector is thread-safe).
class FrameConditioner {
 public:
  FrameConditioner() = default;
  /// `dark` is empty or a CV_32F/CV_16U level image of the full (uncropped) frame geometry.
  FrameConditioner(capture::Roi roi, cv::Mat dark);
  FrameConditioner(capture::Roi roi, std::shared_ptr<const calibration::DarkCorrector> corrector);

  /// Zeroes the pixels outside `mask` (CV_8U, full frame geometry, nonzero = kept) after the dark:
  /// a selection's mask leaves out a candle body or a reflection inside the ROI.
  void setMask(cv::Mat mask) { mask_ = std::move(mask); }
  const cv::Mat& mask() const { return mask_; }

  /// Checks the ROI and the dark against the stream geometry; `what` names the source.
  Status check(int width, int height, const std::string& what) const;
  /// Geometry of the conditioned frames for a raw geometry.
  cv::Size outputSize(int width, int height) const;
  Status apply(const capture::Frame& raw, cv::Mat& out) const;

  const capture::Roi& roi() const { return roi_; }
  bool hasDark() const { return !dark_.empty() || corrector_ != nullptr; }

 private:
  capture::Roi roi_;
  cv::Mat dark_;  // CV_32F, full geometry
  cv::Mat mask_;  // CV_8U, full geometry, or empty
  std::shared_ptr<const calibration::DarkCorrector> corrector_;
};

}  // namespace flame::model
