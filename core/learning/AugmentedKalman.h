// AugmentedKalman: Kalman filter and RTS smoother for an ArProcess on the state [x_t; …; x_{t−K+1}].
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "core/learning/ArProcess.h"
#include "core/learning/SufficientStats.h"

namespace flame::learning {

/// The exact E-step and likelihood for the linear-Gaussian ARP. The augmented state
/// z_t = [x_t; …; x_{t−K+1}] (m = nK) follows z_t = F z_{t−1} + [d; 0] + [B w_t; 0] with the
/// companion matrix F, and y_t = [I 0 … 0] z_t + v_t. The first state z_K has the prior
/// N([y_K; …; y_1], diag(stdev²) per block) and is updated with y_1…y_K at once.
///
/// Once the filter covariance has converged (the Riccati recursion reaches its fixed point, which
/// for these models takes a few tens of steps) gains and covariances are reused instead of
/// recomputed; the backward pass does the same for the smoother gain. This is what makes EM on
/// n = 26, K = 2 fast; the reuse threshold (1e-10 relative) is far below the EM's tolerance.
class AugmentedKalman {
 public:
  explicit AugmentedKalman(const ArProcess& process);

  /// log p(y_1…y_T); fills `predictions` (T × n, first K rows NaN) with E[y_t | y_<t] when given.
  /// `series` is T × n with T ≥ K.
  double filter(const Eigen::MatrixXd& series, Eigen::MatrixXd* predictions = nullptr);
  /// Filter + RTS smoother; accumulates the exact expected moments (incl. the lag-one cross
  /// covariances Cov(z_t, z_{t−1} | Y) = P_{t|T} J_{t−1}ᵀ) into `stats`. Returns log p(Y).
  double smooth(const Eigen::MatrixXd& series, SufficientStats& stats);

  /// Exact posterior of the first state z_K given y_1…y_K (used by the particle filter to start).
  void initialPosterior(const Eigen::MatrixXd& series, Eigen::VectorXd& mean, Eigen::MatrixXd& cov,
                        double& logLikelihood) const;

 private:
  double forward(const Eigen::MatrixXd& yt, bool store, Eigen::MatrixXd* predictions);
  // F·M for an m × c matrix M, using F's companion structure.
  void applyF(const Eigen::MatrixXd& in, Eigen::MatrixXd& out) const;

  int k_, n_, m_;
  Eigen::MatrixXd a_;  // n × m
  Eigen::VectorXd d_;
  Eigen::MatrixXd q_, r_;
  Eigen::VectorXd priorVar_;  // n
  // Per-step storage (state index s = t − K + 1 for 0-based time t ≥ K − 1).
  std::vector<Eigen::VectorXd> mf_, mp_;
  std::vector<Eigen::MatrixXd> pf_, pp_;
  int steadyFrom_ = -1;  // first state index whose filter covariances equal the fixed point
};

}  // namespace flame::learning
