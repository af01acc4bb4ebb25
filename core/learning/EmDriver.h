// EmDriver: what the learners share — series preparation and §4.2 initialisation, the EM loop, rescaling.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "capture/Result.h"
#include "core/learning/ArProcess.h"
#include "core/learning/Learner.h"
#include "core/learning/SufficientStats.h"

namespace flame::learning {

/// The training series in working units: centred and scaled to unit standard deviation (§4.2).
struct WorkingSeries {
  Eigen::MatrixXd z;  ///< T × n
  Eigen::VectorXd mean, stdev;
  /// log p(y) = log p(z) + unitsCorrection, with unitsCorrection = −T Σ log stdev.
  double unitsCorrection = 0.0;
  /// The M-step's prior for this series (LearnOptions::regularisation), chosen on these rows only.
  Prior prior;
  /// K: LearnOptions::order, or the one chosen among LearnOptions::orderChoices.
  int order = 0;
  /// The options with `order` set to it (and no choices left): what the learner runs with.
  LearnOptions options;
};

/// Drives a learner: validates, scales, initialises, iterates and rescales.
class EmDriver {
 public:
  /// Checks `series` (finite, long enough for the order, no constant column), scales it and
  /// chooses the prior (choosePrior; groups from `columns`).
  static Result<WorkingSeries> prepare(const Eigen::MatrixXd& series, const LearnOptions& options,
                                       const std::vector<std::string>& columns);

  /// λ⁰ of §4.2 in working units: diagonal A_k from per-dimension AR(K) least squares (d = 0),
  /// B = I (the standard deviations, which are 1 after scaling), R = initialObservationNoise·I.
  static ArProcess initialProcess(const WorkingSeries& w, const LearnOptions& options);

  /// An E-step: fills `stats` with expected moments under `process` and returns log p(z).
  using EStep = std::function<double(const ArProcess& process, SufficientStats& stats)>;

  /// EM from `start`: each iteration runs the E-step (recording the likelihood of the parameters
  /// entering it) and the M-step. Stops at maxIterations, when the increase falls below
  /// tolerance·|LL| (if `useTolerance`), or when the likelihood has not exceeded its best for
  /// options.patience consecutive iterations (`patience` when that is 0: the learner's own). Returns
  /// the best-scoring parameters seen.
  static Result<LearnResult> run(const WorkingSeries& w, ArProcess start, const LearnOptions& options,
                                 const EStep& estep, bool useTolerance, int patience);

  /// Rescales a working-units process to series units, stabilises it if asked, names its columns and
  /// scores the series exactly.
  static Result<LearnResult> finish(ArProcess working, const WorkingSeries& w, const Eigen::MatrixXd& series,
                                    const LearnOptions& options, const std::string& method,
                                    const std::vector<std::string>& columns, LearnResult partial);
};

}  // namespace flame::learning
