// Learner: the interface every ARP learner implements, its options, and makeLearner() by name.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "capture/Result.h"
#include "core/learning/ArProcess.h"

namespace flame::learning {

/// One EM iteration as reported to the progress callback (the GUI plots it; the CLI prints it).
struct Iteration {
  int index = 0;  ///< 1-based
  double logLikelihood = 0.0;  ///< of the training series under the parameters entering this
                               ///< iteration, series units (exact for em-kalman, particle estimate
                               ///< for em-condensation)
};

/// Options shared by all learners. Units of the regularisers are the learners' working units
/// (series centred and scaled to unit standard deviation, §4.2).
struct LearnOptions {
  int order = 2;  ///< K
  int particles = 200;  ///< Nc (em-condensation)
  int maxIterations = 100;
  uint64_t seed = 1;  ///< em-condensation's particle filter
  /// em-kalman stops when the log-likelihood grew by less than tolerance · |LL| in one iteration.
  double tolerance = 1e-6;
  /// Stop once the likelihood has not exceeded its best for this many consecutive iterations (§4.1).
  int patience = 3;
  /// Ridge added to the regressor moments: Σφφᵀ + ridge·N·I (never to the constant term). Keeps
  /// the M-step and least squares defined for ill-conditioned or collinear data.
  double ridge = 1e-6;
  /// Floor of the observation-noise variances and of the innovation covariance's eigenvalues;
  /// EM for noisy AR models otherwise may drive a variance to 0 (a degenerate likelihood peak).
  double minVariance = 1e-6;
  /// Initial observation-noise variance (working units). §4.2 starts from "no" noise; a small
  /// non-zero value lets EM move it.
  double initialObservationNoise = 0.1;
  /// Ceiling of the observation-noise variances (working units, i.e. a fraction of each
  /// parameter's variance). The noisy observation models the errors of fitting (§4): without a
  /// ceiling, maximum likelihood may explain a fast oscillation (a flame's 10–15 Hz flicker,
  /// 3 frames a period at 40 fps) as white measurement noise and learn a smooth process that
  /// never flickers. The default, 1, sets no ceiling: held-out rows (below) already keep EM from
  /// that on the fixtures, and a ceiling biases R where the noise is genuinely large.
  double maxObservationNoise = 1.0;
  /// Results with spectral radius ≥ 1 are scaled to this radius (ArProcess::stabilise).
  double maxSpectralRadius = 0.99;
  bool stabilise = true;

  /// Held-out rows of the same series (same columns), when there are any (≥ K + 1 rows). EM then
  /// scores every iteration's process on them by the exact likelihood, keeps the best, and stops
  /// after `patience` iterations without a better one: with hundreds of parameters learned from
  /// a few hundred frames, EM's later iterations fit the training frames ever closer and predict
  /// new ones ever worse (tested in Learners.ValidationStopsEmBeforeItOverfits).
  const Eigen::MatrixXd* validation = nullptr;

  /// Called after every iteration (on the learning thread).
  std::function<void(const Iteration&)> progress;
  /// When set and true, learning stops at the next iteration with an error "cancelled".
  const std::atomic<bool>* cancel = nullptr;

  Status check() const;
};

/// What a learner returns: the process (series units) and how it got there.
struct LearnResult {
  ArProcess process;
  int iterations = 0;
  bool converged = false;  ///< stopped by tolerance/patience rather than maxIterations
  int bestIteration = 0;   ///< the iteration whose process is returned (the best by the criterion)
  /// Exact Kalman log-likelihood of the training series under the returned process.
  double finalLogLikelihood = 0.0;
};

/// A learner of ArProcess from one multivariate series (T × n, rows are time steps).
class Learner {
 public:
  virtual ~Learner() = default;
  virtual std::string name() const = 0;
  /// `columns` name the dimensions in error messages (may be empty).
  virtual Result<LearnResult> learn(const Eigen::MatrixXd& series, const LearnOptions& options,
                                    const std::vector<std::string>& columns = {}) const = 0;
};

/// "em-kalman", "em-condensation" or "least-squares"; an unknown name is an error naming it.
Result<std::unique_ptr<Learner>> makeLearner(const std::string& name);
std::vector<std::string> learnerNames();

}  // namespace flame::learning
