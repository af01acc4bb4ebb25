// Plots: the realism report as pictures — spectra, std ratio, total light, EM log-likelihood and a contact sheet —
// drawn with OpenCV into PNG files.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "core/synthesis/RealismReport.h"

namespace flame::synthesis {

/// What the plots show, gathered by evaluate(): the fitted and synthesized parameter series, the
/// total light of both, the learned process's EM history, and frames for the contact sheet (already
/// colour-mapped CV_8UC3 RGB, through the export's display range). The PNGs (writePlots) and the
/// studio's Preview page draw from it, through the curve functions below.
struct EvaluationSeries {
  double fps = 40;
  int welchSegment = 64;
  std::vector<std::string> names;
  Eigen::MatrixXd fitted, synthesized;  ///< T × n
  std::vector<double> inputLight, synthesizedLight;
  std::string method;     ///< the learner of the process (ARP.json's method)
  int keptIteration = 0;  ///< the EM iteration whose parameters the process holds (0: unknown)
  std::vector<double> trainingLogLikelihood, heldOutLogLikelihood;  ///< per EM iteration (may be empty)
  std::vector<cv::Mat> inputFrames, synthesizedFrames;              ///< 8 each for the contact sheet
  std::vector<uint64_t> inputFrameIds, synthesizedFrameIds;
};

/// Points of one curve as the plots draw it (x and y of the same length, every y finite).
struct PlotCurve {
  std::vector<double> x, y;
};

/// Parameter `i`'s power spectra as spectra.png draws them: log10 of the Welch power
/// (series.welchSegment samples a segment) against Hz, the DC bin left out (it holds only the mean
/// each segment removes); [0] the fitted input, [1] the synthesized.
std::array<PlotCurve, 2> spectrumCurves(const EvaluationSeries& series, int i);

/// Per parameter of the report, synthesized std / fitted std (0 where the fitted std is 0), as
/// std_ratio.png draws them against the band [kStdBandLow, kStdBandHigh].
std::vector<double> stdRatios(const RealismReport& report);

/// Total light against seconds as total_light.png draws it: [0] the input's frames, [1] the
/// synthesized frames cut to as many as the input has (the same span of time).
std::array<PlotCurve, 2> totalLightCurves(const EvaluationSeries& series);

/// Log-likelihood against the 1-based EM iteration as em_log_likelihood.png draws it: [0] training,
/// [1] held-out (iterations without a held-out figure left out).
std::array<PlotCurve, 2> emCurves(const EvaluationSeries& series);

/// Whether the process was learned by EM (em-kalman, em-condensation) and so has an EM history to
/// plot; least squares reports one log-likelihood, not a history.
bool hasEmHistory(const EvaluationSeries& series);

/// The PNGs writePlots() makes, in order, with their sizes (width × height in pixels; the contact
/// sheet's depends on the frames: 8 cells of at most 200 px a side, two rows, under a label column).
struct PlotFile {
  const char* name;
  int width, height;
};
inline constexpr std::array<PlotFile, 5> kPlotFiles = {{{"spectra.png", 1600, 1000},
                                                        {"std_ratio.png", 1200, 500},
                                                        {"total_light.png", 1200, 450},
                                                        {"em_log_likelihood.png", 900, 500},
                                                        {"contact_sheet.png", 0, 0}}};

/// Writes every plot of kPlotFiles into the existing folder `dir`; errors name the file.
Status writePlots(const EvaluationSeries& series, const RealismReport& report, const std::string& dir);

}  // namespace flame::synthesis
