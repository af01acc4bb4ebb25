// AnalysisRegion: building the analysed region from the whole frame, an ROI or a mask image.
#include "core/curation/AnalysisRegion.h"

#include <opencv2/imgproc.hpp>

#include "capture/PngFile.h"

namespace flame::curation {

AnalysisRegion AnalysisRegion::whole(int width, int height) {
  AnalysisRegion r;
  r.mask_ = cv::Mat(height, width, CV_8UC1, cv::Scalar(255));
  r.bounds_ = cv::Rect(0, 0, width, height);
  r.rectangular_ = true;
  r.pixels_ = width * height;
  r.description_ = "whole frame";
  return r;
}

Result<AnalysisRegion> AnalysisRegion::fromRoi(const capture::Roi& roi, int width, int height,
                                               const std::string& what) {
  if (roi.empty()) return whole(width, height);
  if (roi.x < 0 || roi.y < 0 || roi.width <= 0 || roi.height <= 0 || roi.x + roi.width > width ||
      roi.y + roi.height > height)
    return fail(what + ": " + roi.toString() + " does not lie inside the " + std::to_string(width) + "x" +
                std::to_string(height) + " frame");
  AnalysisRegion r;
  r.mask_ = cv::Mat(height, width, CV_8UC1, cv::Scalar(0));
  r.bounds_ = cv::Rect(roi.x, roi.y, roi.width, roi.height);
  r.mask_(r.bounds_).setTo(255);
  r.rectangular_ = true;
  r.pixels_ = roi.width * roi.height;
  r.description_ = "roi " + roi.toString();
  return r;
}

Result<AnalysisRegion> AnalysisRegion::fromMask(const cv::Mat& mask, int width, int height, const std::string& what) {
  if (mask.empty()) return fail(what + ": the mask image is empty");
  if (mask.cols != width || mask.rows != height)
    return fail(what + ": the mask is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                " but the frames are " + std::to_string(width) + "x" + std::to_string(height));
  cv::Mat single;
  if (mask.channels() == 1) {
    single = mask;
  } else {
    std::vector<cv::Mat> planes;
    cv::split(mask, planes);
    single = cv::Mat::zeros(mask.size(), planes[0].type());
    for (const auto& p : planes) cv::max(single, p, single);
  }
  AnalysisRegion r;
  r.mask_ = cv::Mat(height, width, CV_8UC1);
  cv::compare(single, 0, r.mask_, cv::CMP_NE);
  r.pixels_ = cv::countNonZero(r.mask_);
  if (r.pixels_ == 0) return fail(what + ": the mask selects no pixel (every pixel is zero)");
  r.bounds_ = cv::boundingRect(r.mask_);
  r.rectangular_ = r.pixels_ == r.bounds_.area();
  r.description_ = "mask " + what;
  return r;
}

Result<AnalysisRegion> AnalysisRegion::loadMask(const std::string& path, int width, int height) {
  if (!capture::isPngPath(path))
    return fail(path + ": a mask is read as PNG (8- or 16-bit, grey or colour; nonzero = analysed): save it as .png");
  auto image = capture::readPng(path);
  if (!image) return fail(image.error());
  return fromMask(*image, width, height, path);
}

capture::Roi AnalysisRegion::roi() const {
  if (!rectangular_) return {};
  return {bounds_.x, bounds_.y, bounds_.width, bounds_.height};
}

}  // namespace flame::curation
