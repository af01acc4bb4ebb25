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
/// colour-mapped CV_8UC3 RGB, through the export's display range).
struct EvaluationSeries {
  double fps = 40;
  int welchSegment = 64;
  std::vector<std::string> names;
  Eigen::MatrixXd fitted, synthesized;  ///< T × n
  std::vector<double> inputLight, synthesizedLight;
  std::vector<double> trainingLogLikelihood, heldOutLogLikelihood;  ///< per EM iteration (may be empty)
  std::vector<cv::Mat> inputFrames, synthesizedFrames;              ///< 8 each for the contact sheet
  std::vector<uint64_t> inputFrameIds, synthesizedFrameIds;
};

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
