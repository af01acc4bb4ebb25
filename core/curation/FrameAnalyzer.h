// FrameAnalyzer: finds the flame in one frame — noise-aware threshold, speck removal, plumes, clipping, edge contact.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/Frame.h"
#include "capture/Result.h"
#include "core/curation/AnalysisRegion.h"
#include "core/curation/CurationOptions.h"

namespace flame::curation {

/// What the analysis found in one frame (docs/curation.md defines each figure).
struct FrameAnalysis {
  bool flamePresent = false;
  /// Components holding at least plumeLightFraction of the flame's light; 0 when there is no flame.
  int plumes = 0;
  /// Components left after speck removal (plumes, smoke streaks and small fragments).
  int components = 0;
  /// Components that are smoke streaks (CurationOptions::smokePeakFraction): not plumes.
  int smokeStreaks = 0;
  /// Dark-subtracted light of the flame's pixels, in DN summed over full-resolution pixels.
  double light = 0.0;
  /// Flame pixels (full resolution).
  int area = 0;
  /// Clipped pixels (at 2^bitDepth − 1) inside the flame, and their share of the flame's pixels.
  int saturatedPixels = 0;
  double saturatedFraction = 0.0;
  /// Bounding box of the plumes in frame coordinates (empty without a flame).
  cv::Rect boundingBox;
  /// A plume reaches the edge of the analysed region.
  bool touchesEdge = false;
  /// The highest saddle, as a share of the smaller peak, at which two basins were kept apart (0: none).
  double splitSaddle = 0.0;
  /// The flame's peak (DN above background, single-pixel outliers ignored) and the threshold used
  /// against it; `noise` is the noise level of the analysed (downsampled) values: the estimate from
  /// the frame, or the median of the calibration's map.
  double peak = 0.0;
  double threshold = 0.0;
  double background = 0.0;
  double noise = 0.0;
};

/// Analyses frames of one geometry. Construct once (the region, noise and dark maps are
/// downsampled then), call analyze() per frame. Not thread-safe: it reuses scratch buffers, so
/// each thread needs its own analyzer. ~1 ms per 1000×1000 frame at downsample 2 (bench/curation_bench).
class FrameAnalyzer {
 public:
  /// `noise`: per-pixel noise σ in DN (CV_32FC1, frame-sized) from the dark calibration, or empty to
  /// estimate one noise level and the background from each frame. `darkLevel`: per-pixel dark
  /// level (CV_32FC1) that analyze(Frame) subtracts from raw frames; needs `noise`.
  static Result<FrameAnalyzer> create(const CurationOptions& options, const AnalysisRegion& region,
                                      const cv::Mat& noise = {}, const cv::Mat& darkLevel = {});

  /// Analyses a raw CV_16UC1 frame (the live path): subtracts the dark level given to create(), or
  /// the background estimated from the frame.
  /// Fails (naming the frame) when its size or type does not match the region.
  Result<FrameAnalysis> analyze(const capture::Frame& frame);
  /// Analyses an already dark-subtracted CV_32FC1 image (the calibration's apply()). `raw` is the
  /// CV_16UC1 frame it came from, for saturation (empty: nothing counts as clipped).
  Result<FrameAnalysis> analyzeSignal(const cv::Mat& signal, const cv::Mat& raw, int bitDepth);

  const AnalysisRegion& region() const { return region_; }
  const CurationOptions& options() const { return options_; }

 private:
  FrameAnalyzer() = default;
  void binRaw(const cv::Mat& raw, int bitDepth, bool subtractDark);
  void binSignal(const cv::Mat& signal, const cv::Mat& raw, int bitDepth);
  void estimateFromHistogram(int bitDepth, double& background, double& noise);
  void estimateFromSamples(double& background, double& noise);
  FrameAnalysis segment(double background, double noise);
  double flood(float background, double minDepth);

  // A basin of the flooding: peak and light in DN above the background, blocks, clipped pixels, box.
  struct Basin {
    double peak, light;
    int area, clipped;
    int x0, y0, x1, y1;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;  // block coordinates' sums, for the shape
    /// Ratio of the principal axes of the basin's blocks (1: round; a line of blocks: large).
    double elongation() const;
  };

  CurationOptions options_;
  AnalysisRegion region_;
  int f_ = 2;                 // downsampling factor
  cv::Rect rect_;             // analysed block rectangle in downsampled coordinates
  cv::Mat outside_;           // rect-sized CV_8U, 255 where a block is not analysed (masks only)
  cv::Mat blockMask_;         // rect-sized CV_8U, 255 where a block is analysed
  cv::Mat kNoise_;            // rect-sized CV_32F, noiseK × block noise (empty: estimate per frame)
  double medianNoise_ = 0.0;  // median block noise of the map
  cv::Mat dark_;              // rect-sized CV_32F block dark level (empty: none)
  std::vector<int> ring_;     // offsets of the region's edge blocks inside rect_
  int minComponentBlocks_ = 1;
  int minFlameBlocks_ = 1;

  // Scratch, reused frame to frame.
  cv::Mat signal_, saturated_, binary_, thresholds_, labels_;
  std::vector<int> order_, parent_;
  std::vector<Basin> sets_;
  std::vector<uint32_t> histogram_;
  std::vector<float> samples_;
};

}  // namespace flame::curation
