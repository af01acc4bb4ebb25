// RealismReport: how alike synthesized and real flames are — per parameter, in image space, and in novelty.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

namespace flame::synthesis {

/// The band a parameter's synthesized / fitted std must lie in (the spread goal counts them).
inline constexpr double kStdBandLow = 0.75, kStdBandHigh = 1.33;

struct SeriesStats {
  double mean = 0, stdev = 0, acf1 = 0, acf2 = 0, dominantHz = 0;
};

struct ParamComparison {
  std::string name;
  SeriesStats fitted, synthesized;
  double spectralDistance = 0;  ///< see spectralDistance() in Spectrum.h
};

/// One realism goal of the report: what is measured, its limit, and whether it is met.
struct RealismGoal {
  std::string key;          ///< JSON key, e.g. "flicker_within_5_percent"
  std::string description;  ///< one line with the measured figure and the limit
  bool met = false;
};

/// The report of `flamectl evaluate` (docs/synthesis.md defines every figure).
struct RealismReport {
  double fps = 0;
  std::vector<ParamComparison> params;
  double meanSpectralDistance = 0;    ///< over the parameters
  double medianSpectralDistance = 0;  ///< over the parameters; goal ≤ 0.2
  /// Fraction of the parameters whose synthesized std is within [0.75, 1.33]× the fitted one; goal ≥ 0.9.
  double stdWithinBand = 0;
  double flickerHzInput = 0;  ///< dominant frequency of the input's total light
  double flickerHzSynthesized = 0;
  double flickerRelativeError = 0;       ///< |synth − input| / input; goal ≤ 0.05
  double lightSpectralDistance = 0;      ///< between the two total-light spectra
  double pixelDistributionDistance = 0;  ///< total variation between flame-pixel intensity histograms
  int window = 10;                       ///< frames per compared sub-sequence
  int welchSegment = 64;                 ///< samples per Welch segment of every spectrum (welchSegmentFor)
  double nearestWindowDistance = 0;      ///< smallest RMS distance (in fitted σ) of a synthesized window to any other
  bool repeated = false;                 ///< a synthesized window copies another (distance < 1e-3)

  /// The goals, in a fixed order: flicker, spectral distance, spread, novelty.
  std::vector<RealismGoal> goals() const;
  /// "warning: realism goal missed: …" for every goal missed (empty when all are met).
  std::vector<std::string> warnings() const;

  nlohmann::json toJson() const;
  /// The per-parameter table, the summary figures and one line per goal (met or MISSED).
  std::string table() const;
};

/// Accumulates frames of both kinds, then compares. Frames are on the dark-subtracted scale
/// (CV_32FC1 or CV_16UC1, the model's geometry).
class RealismEvaluator {
 public:
  explicit RealismEvaluator(double fullScale) : fullScale_(fullScale) {}
  void addInputFrame(const cv::Mat& frame) { add(frame, inputLight_, inputHist_); }
  void addSynthesizedFrame(const cv::Mat& frame) { add(frame, synthLight_, synthHist_); }
  /// The total light of every frame added, in order.
  const std::vector<double>& inputLight() const { return inputLight_; }
  const std::vector<double>& synthesizedLight() const { return synthLight_; }
  /// `fitted` and `synthesized` are T × n parameter matrices with the given column names.
  RealismReport compare(const Eigen::MatrixXd& fitted, const Eigen::MatrixXd& synthesized,
                        const std::vector<std::string>& names, double fps, int window = 10) const;

 private:
  void add(const cv::Mat& frame, std::vector<double>& light, std::vector<double>& hist);
  double fullScale_;
  std::vector<double> inputLight_, synthLight_;
  std::vector<double> inputHist_ = std::vector<double>(64, 0.0), synthHist_ = std::vector<double>(64, 0.0);
};

}  // namespace flame::synthesis
