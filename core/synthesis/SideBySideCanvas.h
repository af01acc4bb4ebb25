// SideBySideCanvas: one labelled side-by-side frame — input | reconstruction | synthesized under a title strip with
// the frame number and the reconstruction's PSNR.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace flame::synthesis {

/// Three panels of the model's size side by side under a black strip of two white text lines
/// each: the panel's title ("input", "reconstruction", "synthesized"), then "frame N" under the
/// input and the synthesized panel and "PSNR 31.2 dB" (the reconstruction's flame PSNR) under the
/// reconstruction. The text is OpenCV's FONT_HERSHEY_SIMPLEX, thickness 1, at fontScale(): the
/// largest of at most 0.6 at which "reconstruction" fits its panel. flamectl sidebyside and the
/// studio's export both draw through this class. The canvas is padded to even sizes (H.264).
class SideBySideCanvas {
 public:
  static constexpr std::array<const char*, 3> kTitles = {"input", "reconstruction", "synthesized"};
  static constexpr int kFont = 0;  ///< cv::FONT_HERSHEY_SIMPLEX

  SideBySideCanvas(int panelWidth, int panelHeight);
  int width() const { return canvas_.cols; }
  int height() const { return canvas_.rows; }
  double fontScale() const { return scale_; }
  /// The strip above panel i (both text lines).
  cv::Rect titleArea(int i) const { return {i * w_, 0, w_, strip_}; }
  /// Panel i's picture.
  cv::Rect panel(int i) const { return {i * w_, strip_, w_, h_}; }

  /// Fills the canvas: the three CV_8UC3 panels (each panelWidth × panelHeight) and their labels.
  /// `frame` is the input's frame index; `psnrDb` the reconstruction's flame PSNR.
  const cv::Mat& compose(const cv::Mat& input, const cv::Mat& reconstruction, const cv::Mat& synthesized,
                         uint64_t frame, double psnrDb);
  const cv::Mat& rgb() const { return canvas_; }

  /// The second line under panel i for a frame and PSNR ("frame 12", "PSNR 31.2 dB").
  static std::string subtitle(int i, uint64_t frame, double psnrDb);

 private:
  void text(const std::string& s, int x, int baseline);
  int w_, h_, strip_ = 0, line_ = 0, ascent_ = 0;
  double scale_ = 0.5;
  cv::Mat canvas_;
};

}  // namespace flame::synthesis
