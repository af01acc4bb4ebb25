// SufficientStats: the expected moments an E-step produces, and the ML M-step that turns them into an ARP.
#pragma once

#include <Eigen/Dense>

#include "capture/Result.h"
#include "core/learning/ArProcess.h"
#include "core/learning/Learner.h"
#include "core/learning/Regularisation.h"

namespace flame::learning {

/// Expected autocorrelation moments of the hidden states given the observations, over the whole
/// sequence (t = K+1…T for the dynamics, t = 1…T for the observation noise). φ_t = [x_{t−1}; …;
/// x_{t−K}; 1] is the regressor of x_t. The E-steps (Kalman/RTS or particles) fill these; the
/// M-step is the same for both.
struct SufficientStats {
  SufficientStats() = default;
  SufficientStats(int order, int dim);
  void clear();

  int order = 0;
  int dim = 0;
  double transitions = 0.0;   ///< N = T − K
  double observations = 0.0;  ///< T
  Eigen::MatrixXd xx;         ///< Σ E[x_t x_tᵀ]          n × n
  Eigen::MatrixXd xphi;       ///< Σ E[x_t φ_tᵀ]        n × (nK+1)
  Eigen::MatrixXd phiphi;     ///< Σ E[φ_t φ_tᵀ]      (nK+1) × (nK+1)
  Eigen::MatrixXd residual;   ///< Σ E[(y_t − x_t)(y_t − x_t)ᵀ]   n × n

  /// Maximum-likelihood A_k, d, BBᵀ and diagonal R from these moments (ridge and variance floors
  /// from `options`), written into `process` (whose order/dim must match). With an active `prior`
  /// the coefficients are its penalised (MAP) estimate and BBᵀ is shrunk toward its diagonal (see
  /// Prior). Fails only on non-finite moments.
  Status maximise(const LearnOptions& options, ArProcess& process, const Prior* prior = nullptr) const;
};

/// Least-squares [A d] and residual covariance for regressing x on φ given the moments; the ridge
/// is ridge·N on the A part. Shared by the M-step and the least-squares learner.
void solveRegression(const SufficientStats& stats, double ridge, double minVariance, Eigen::MatrixXd& coefficients,
                     Eigen::MatrixXd& covariance);
/// The same under an active prior: per-row penalised coefficients, BBᵀ shrunk by prior.covarianceShrinkage.
void solvePenalisedRegression(const SufficientStats& stats, const Prior& prior, double minVariance,
                              Eigen::MatrixXd& coefficients, Eigen::MatrixXd& covariance);

}  // namespace flame::learning
