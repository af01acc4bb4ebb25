// Learner: the interface every ARP learner implements, its options, and makeLearner() by name.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "capture/Result.h"
#include "core/learning/ArProcess.h"
#include "core/learning/Regularisation.h"

namespace flame::learning {

/// How the M-step is regularised (docs/learning.md, "Regularisation").
enum class Regularisation {
  None,   ///< plain maximum likelihood (the first release's learner), kept for comparison
  Auto,   ///< MAP-EM with the strengths chosen by blocked cross-validation over time
  Fixed,  ///< MAP-EM with LearnOptions' couplingPenalty, groupPenalty and covarianceShrinkage
};
/// "none" or "auto" (the command line's values); an unknown name is an error naming --regularisation.
Result<Regularisation> parseRegularisation(const std::string& name);
std::string regularisationName(Regularisation r);

/// What the coupling prior shrinks A_k toward (docs/learning.md, "The light's own process").
enum class PriorTarget {
  Parameters,  ///< the per-parameter processes: own lags free, every coupling toward 0 (the previous release's)
  Light,       ///< the per-parameter processes with the combination that carries the total light
               ///< (LearnOptions::lightGradient) given its own AR(K); every coefficient shrunk toward it
};
/// "light" or "parameters"; an unknown name is an error naming --target.
Result<PriorTarget> parsePriorTarget(const std::string& name);
std::string priorTargetName(PriorTarget t);

/// em-condensation's smoother of the particle filter's output.
enum class ParticleSmoother {
  BackwardSimulation,  ///< forward-filtering backward-simulation (Godsill, Doucet & West 2004)
  Genealogy,           ///< the ancestral paths of the final particles (the first release's)
};
/// "ffbsi" or "genealogy"; an unknown name is an error naming --smoother.
Result<ParticleSmoother> parseSmoother(const std::string& name);
std::string smootherName(ParticleSmoother s);

/// One EM iteration as reported to the progress callback (the GUI plots it; the CLI prints it).
struct Iteration {
  int index = 0;               ///< 1-based
  double logLikelihood = 0.0;  ///< of the training series under the parameters entering this
                               ///< iteration, series units (exact for em-kalman, particle estimate
                               ///< for em-condensation)
  /// Exact log-likelihood of the held-out rows (LearnOptions::validation) under the same
  /// parameters, series units; NaN when there are no held-out rows.
  double heldOutLogLikelihood = std::numeric_limits<double>::quiet_NaN();
};

/// em-kalman's patience (LearnOptions::patience 0): its exact E-step's scores rise steadily.
inline constexpr int kEmPatience = 3;
/// em-condensation's: its particle E-step's first iterations score below the start on held-out rows
/// before they rise past it (the gusty window at K = 4, Nc = 200: 3 iterations below, then 30 more
/// to a better score than em-kalman's); with em-kalman's 3 it kept its start.
inline constexpr int kParticlePatience = 8;

/// Options shared by all learners. Units of the regularisers are the learners' working units
/// (series centred and scaled to unit standard deviation, §4.2).
struct LearnOptions {
  int order = 2;  ///< K (when orderChoices is empty)
  /// When not empty, K is chosen among these by the prior's hv-block cross-validation on the series given (each
  /// order with its own best penalties; the smallest mean one-step error wins). Ignored by plain ML
  /// (Regularisation::None, which has no cross-validation): it learns at `order`. LearnResult::process.order() is the
  /// one learned.
  std::vector<int> orderChoices;
  int particles = 200;  ///< Nc (em-condensation)
  int maxIterations = 100;
  uint64_t seed = 1;  ///< em-condensation's particle filter
  /// em-kalman stops when the log-likelihood grew by less than tolerance · |LL| in one iteration.
  double tolerance = 1e-6;
  /// Stop once the likelihood has not exceeded its best for this many consecutive iterations (§4.1).
  /// 0: the learner's own, kEmPatience for em-kalman and kParticlePatience for em-condensation.
  int patience = 0;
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
  /// With held-out rows: an iteration counts toward `patience` unless it raises the best held-out
  /// log-likelihood by more than this many nats per held-out row (MAP-EM creeps up for hundreds
  /// of iterations by hundredths of a nat).
  double heldOutTolerance = 0.01;
  /// Results with spectral radius ≥ 1 are scaled to this radius (ArProcess::stabilise).
  double maxSpectralRadius = 0.99;
  bool stabilise = true;

  /// Held-out rows of the same series (same columns), when there are any (≥ K + 1 rows). EM then
  /// scores every iteration's process on them by the exact likelihood, keeps the best, and stops
  /// after `patience` iterations without a better one: with hundreds of parameters learned from
  /// a few hundred frames, EM's later iterations fit the training frames ever closer and predict
  /// new ones ever worse (tested in Learners.ValidationStopsEmBeforeItOverfits).
  const Eigen::MatrixXd* validation = nullptr;

  /// MAP-EM (Auto, the default) or plain ML (None); Fixed uses the three strengths below.
  Regularisation regularisation = Regularisation::Auto;
  double couplingPenalty = 0.0;       ///< Fixed: λ_c, penalty (× N) on coefficients across parameter groups
  double groupPenalty = 0.0;          ///< Fixed: λ_g, penalty (× N) on coefficients within a group
  double covarianceShrinkage = -1.0;  ///< Fixed: ρ ∈ [0, 1] for BBᵀ; < 0: the Schäfer–Strimmer estimate
  /// The prior's target. Light needs `lightGradient`; without it (or with Regularisation::None) Parameters is used.
  PriorTarget target = PriorTarget::Parameters;
  /// ∂(total light)/∂x_i for each column, series units (flamectl learn --model and the studio take it from the
  /// model's renderer). Empty: none. The light target's combination is u ∝ gradient ∘ stdev in working units.
  Eigen::VectorXd lightGradient;

  /// em-condensation: the smoother, and its number of backward trajectories (0: as many as particles).
  ParticleSmoother smoother = ParticleSmoother::BackwardSimulation;
  int backwardPaths = 0;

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
  /// Every iteration's training and held-out log-likelihood, in order (trace[i].index == i + 1);
  /// trace[bestIteration − 1] is the kept one. What the studio charts.
  std::vector<Iteration> trace;
  /// The M-step's prior (inactive for --regularisation none) and how it was chosen.
  Prior prior;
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
