// Regularisation: the prior of MAP-EM (coupling shrinkage of A_k, Schäfer–Strimmer shrinkage of BBᵀ) and its choice by
// blocked cross-validation.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "capture/Result.h"

namespace flame::learning {

struct LearnOptions;

/// One candidate of the cross-validation: its penalties and the blocked-CV one-step error.
struct PenaltyCandidate {
  double coupling = 0.0;     ///< λ_c: penalty on coefficients between parameters of different groups
  double withinGroup = 0.0;  ///< λ_g: penalty on coefficients between parameters of the same group
  double cvError = 0.0;      ///< mean squared one-step error over the held-out blocks (working units)
};

/// The prior of the M-step, in working units (series centred and scaled to unit std).
///
/// A_k's coefficients are shrunk toward the per-parameter (diagonal) process: row i of
/// [A_1 … A_K d] is the ridge estimate with penalty N·λ on each coefficient coupling x_i to another
/// parameter — λ_g inside x_i's group (height, path_*, width_*, eigen_*: the name up to a trailing
/// "_digits"), λ_c across groups — and only the tiny `ridge` on x_i's own lags; d is not penalised.
/// λ → ∞ gives per-parameter AR(K) processes, λ → 0 the unrestricted one. This is a Gaussian prior
/// on the coefficients (MAP-EM), with the M-step solved row by row.
///
/// BBᵀ is shrunk toward its diagonal: BBᵀ = (1 − ρ) S + ρ diag(S) (S the M-step's expected residual
/// covariance), with ρ the Schäfer–Strimmer (2005) estimate — a Ledoit–Wolf-type analytic intensity —
/// computed once from the residuals of the cross-validated regression on the observations.
struct Prior {
  bool active = false;
  /// n × (nK + 1) penalty weights (multiplied by N in the M-step); column nK (d) is 0.
  Eigen::MatrixXd penalty;
  double coupling = 0.0;
  double withinGroup = 0.0;
  double covarianceShrinkage = 0.0;          ///< ρ ∈ [0, 1]
  std::vector<PenaltyCandidate> candidates;  ///< every candidate tried, in grid order (empty when fixed)
  std::vector<int> groups;                   ///< group index of every column
  /// What A_k is shrunk toward, n × (nK + 1) in working units; empty: 0 off the own lags (target "parameters").
  /// With target "light" (LearnOptions::PriorTarget::Light): the per-parameter AR(K) processes D_k with the
  /// light combination u given its own AR(K) φ, T_k = D_k (I − uuᵀ) + φ_k uuᵀ, and every coefficient penalised
  /// toward it (the own lags by λ_g).
  Eigen::MatrixXd target;
  std::string targetName = "parameters";
  Eigen::VectorXd combination;  ///< u (unit norm, working units) for target "light"; empty otherwise
  /// The order this prior is for; with LearnOptions::orderChoices, each order tried and its best CV error.
  int order = 0;
  std::vector<int> orders;
  std::vector<double> orderErrors;
  /// The penalised regression on the observations at the chosen strengths: [A d] (n × (nK+1)) and
  /// its shrunk residual covariance. EM starts from it (EmDriver::initialProcess).
  Eigen::MatrixXd startCoefficients, startCovariance;

  /// The penalty matrix for the given strengths (`ownLags` on the own lags: the ridge, or λ_g toward a target).
  static Eigen::MatrixXd penaltyMatrix(int order, const std::vector<int>& groups, double coupling, double withinGroup,
                                       double ownLags);
  /// The smallest cross-validation error among the candidates (infinity when there are none).
  double bestCvError() const;
};

/// Group index of each column from its name: the name without a trailing "_<digits>" (so path_0 …
/// path_9 form one group); every column is its own group when `columns` does not name them all.
std::vector<int> parameterGroups(const std::vector<std::string>& columns, int dim);

/// The prior for a working-units series `z` (T × n) by `options.regularisation`:
/// none — inactive (plain ML, the first release's learner);
/// fixed — options.couplingPenalty / groupPenalty / covarianceShrinkage as given;
/// auto — λ_c and λ_g chosen on a grid by blocked cross-validation over time (5 contiguous blocks of
/// the regression rows, each scored by one-step prediction from a fit without it and without K rows
/// either side of it — hv-block CV, Racine 2000), ρ by Schäfer–Strimmer on that fit's residuals.
/// With options.target Light and a `combination` (n weights in working units, e.g. the light's gradient; empty:
/// none), the prior's target is the light target (Prior::target) for u = combination / |combination|.
Result<Prior> choosePrior(const Eigen::MatrixXd& z, const LearnOptions& options, const std::vector<int>& groups,
                          const Eigen::VectorXd& combination = {});

/// The light target for the unit combination `u` (n) of the working series z: per-parameter AR(K) least squares
/// D_k, φ the AR(K) of z·u, T_k = D_k (I − uuᵀ) + φ_k uuᵀ; n × (nK + 1), the d column 0.
Eigen::MatrixXd lightTarget(const Eigen::MatrixXd& z, int order, const Eigen::VectorXd& u, double ridge);

/// Ridge regression of each row of x on φ = [x_{t−1}; …; x_{t−K}; 1] with the per-coefficient
/// penalties `penalty` (n × (nK+1)), times N, toward `target` (same shape; empty or null: 0): coefficients
/// n × (nK + 1). `xphi` = Σ x φᵀ, `phiphi` = Σ φ φᵀ over N rows.
Eigen::MatrixXd penalisedCoefficients(const Eigen::MatrixXd& xphi, const Eigen::MatrixXd& phiphi, double n,
                                      const Eigen::MatrixXd& penalty, const Eigen::MatrixXd* target = nullptr);

/// Schäfer–Strimmer shrinkage intensity toward the diagonal for the correlation of `residuals`
/// (N × n rows): Σ_{i≠j} Var(r_ij) / Σ_{i≠j} r_ij², clamped to [0, 1].
double diagonalShrinkageIntensity(const Eigen::MatrixXd& residuals);

}  // namespace flame::learning
