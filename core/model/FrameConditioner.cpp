// FrameConditioner: dark subtraction, ROI crop and conversion to float of raw frames.
#include "core/model/FrameConditioner.h"

namespace flame::model {

FrameConditioner::FrameConditioner(capture::Roi roi, cv::Mat dark) : roi_(roi) {
  if (!dark.empty()) dark.convertTo(dark_, CV_32F);
}

FrameConditioner::FrameConditioner(capture::Roi roi, std::shared_ptr<const calibration::DarkCorrector> corrector)
    : roi_(roi), corrector_(std::move(corrector)) {}

Status FrameConditioner::check(int width, int height, const std::string& what) const {
  if (!roi_.empty() && (roi_.x + roi_.width > width || roi_.y + roi_.height > height))
    return fail("roi: " + roi_.toString() + " does not fit the " + std::to_string(width) + "x" +
                std::to_string(height) + " frames of " + what);
  if (!dark_.empty() && (dark_.cols != width || dark_.rows != height))
    return fail("dark: the dark is " + std::to_string(dark_.cols) + "x" + std::to_string(dark_.rows) + " but " + what +
                " has " + std::to_string(width) + "x" + std::to_string(height) + " frames");
  if (!mask_.empty() && (mask_.cols != width || mask_.rows != height))
    return fail("mask: the mask is " + std::to_string(mask_.cols) + "x" + std::to_string(mask_.rows) + " but " + what +
                " has " + std::to_string(width) + "x" + std::to_string(height) + " frames");
  if (corrector_) {
    const auto& h = corrector_->dark().header;
    if (h.width != width || h.height != height)
      return fail("dark: " + corrector_->name() + " is " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                  " but " + what + " has " + std::to_string(width) + "x" + std::to_string(height) + " frames");
  }
  return {};
}

cv::Size FrameConditioner::outputSize(int width, int height) const {
  if (roi_.empty()) return {width, height};
  return {roi_.width, roi_.height};
}

Status FrameConditioner::apply(const capture::Frame& raw, cv::Mat& out) const {
  if (raw.image.empty()) return fail("the frame is empty (no pixels)");
  if (raw.image.channels() != 1)
    return fail("the frame has " + std::to_string(raw.image.channels()) + " channels, expected 1");
  cv::Mat sub;
  if (corrector_) {
    FLAME_TRY(corrector_->apply(raw, sub));
  } else {
    raw.image.convertTo(sub, CV_32F);
    if (!dark_.empty()) {
      if (dark_.size() != sub.size()) return fail("dark: the dark does not match the frame geometry");
      cv::subtract(sub, dark_, sub);
    }
  }
  if (!mask_.empty()) {
    if (mask_.size() != sub.size()) return fail("mask: the mask does not match the frame geometry");
    sub.setTo(0, mask_ == 0);
  }
  if (roi_.empty()) {
    out = sub;
    return {};
  }
  const cv::Rect r(roi_.x, roi_.y, roi_.width, roi_.height);
  if ((r & cv::Rect(0, 0, sub.cols, sub.rows)) != r) return fail("roi: " + roi_.toString() + " does not fit the frame");
  sub(r).copyTo(out);
  return {};
}

}  // namespace flame::model
