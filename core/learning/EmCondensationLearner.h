// EmCondensationLearner: the paper's EM with a Condensation (particle filter) E-step (§4.1).
#pragma once

#include <cstdint>

#include "core/learning/ArProcess.h"
#include "core/learning/Learner.h"
#include "core/learning/SufficientStats.h"

namespace flame::learning {

/// "em-condensation": EM whose expectations come from Nc particles.
///
/// Filter: Condensation on the augmented state with the locally optimal importance density — the
/// linear-Gaussian model gives p(x_t | x_{t−1..t−K}, y_t) in closed form, so each particle is
/// first weighted by its predictive likelihood N(y_t; Σ A_k x_{t−k} + d, BBᵀ + R), resampled
/// (systematic, only when the effective sample size drops below Nc/2) and then propagated by that
/// density. Plain factored sampling (propagate by the dynamics, weight by y_t) collapses to a single
/// particle in 26 dimensions with small observation noise; this keeps the weights usable at
/// Nc = 50…300. The first K states are drawn from their exact posterior given y_1…y_K.
///
/// Smoother (LearnOptions::smoother): forward-filtering backward-simulation (FFBSi, Godsill, Doucet
/// & West 2004) by default — `backwardPaths` trajectories are drawn backwards through every filter
/// distribution, each step reweighting the particles at t by how well they explain the trajectory's
/// next K states; O(Nc·paths·T·n). Or ancestral-path (genealogy) smoothing, the first release's —
/// every particle at T carries its ancestry; early times are represented by few distinct ancestors
/// (path degeneracy). Tests measure both against the exact RTS moments.
///
/// Initialisation §4.2; stops when the (noisy) particle likelihood, or the exact held-out one when
/// rows are held out, has not exceeded its best for `patience` (kParticlePatience, 8) consecutive
/// iterations; returns the best-scoring parameters. Iteration i uses the
/// seed (seed, i), so a run is deterministic for a given seed.
class EmCondensationLearner final : public Learner {
 public:
  std::string name() const override { return "em-condensation"; }
  Result<LearnResult> learn(const Eigen::MatrixXd& series, const LearnOptions& options,
                            const std::vector<std::string>& columns = {}) const override;

  /// One particle E-step: fills `stats` and returns the particle estimate of log p(series)
  /// (working units). Exposed for the tests that compare it with the exact filter.
  static double expectation(const ArProcess& process, const Eigen::MatrixXd& series, int particles, uint64_t seed,
                            SufficientStats& stats, ParticleSmoother smoother = ParticleSmoother::BackwardSimulation,
                            int backwardPaths = 0);
};

}  // namespace flame::learning
