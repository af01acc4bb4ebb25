// ArProcess: the learned auto-regressive process x_t = Σ A_k x_{t−k} + d + B w_t seen through noise.
#pragma once

#include <complex>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "capture/Result.h"

namespace flame::learning {

/// How an unstable fit was made stable (see ArProcess::stabilise).
struct Stabilisation {
  bool applied = false;
  double radiusBefore = 0.0;  ///< spectral radius of the companion matrix before
  double radiusAfter = 0.0;
  double factor = 1.0;  ///< s: A_k was replaced by s^k A_k
};

/// How the M-step was regularised (see core/learning/Regularisation.h), as stored in ARP.json.
struct RegularisationRecord {
  std::string mode = "none";          ///< none, auto or fixed
  double coupling = 0.0;              ///< λ_c
  double withinGroup = 0.0;           ///< λ_g
  double covarianceShrinkage = 0.0;   ///< ρ
  std::string target = "parameters";  ///< what A_k was shrunk toward: parameters or light
  /// With the order chosen (--order auto): each order tried and its cross-validation error; empty otherwise.
  std::vector<int> orders;
  std::vector<double> orderErrors;
};

/// A K-th order vector auto-regressive process with Gaussian observation noise (paper §4, eq. 2):
///   x_t = Σ_{k=1..K} A_k x_{t−k} + d + B w_t,   w_t ~ N(0, I)
///   y_t = x_t + v_t,                             v_t ~ N(0, R)   (R = observation_noise)
/// All parameters are in the series' own units. `mean`/`stdev` are the per-dimension scaling of the
/// series the process was learned from; they also fix the prior of the first K states used by
/// logLikelihood() and predict(): N([y_K;…;y_1], diag(stdev²)), so every learner is scored alike.
///
/// Called by the learners (which build it), `flamectl learn` (which saves, scores and predicts with
/// it) and synthesis (which samples it).
class ArProcess {
 public:
  ArProcess() = default;
  /// A process of order `order` over `dim` dimensions with A = 0, d = 0, B = I, R = 0, unit scaling.
  ArProcess(int order, int dim);

  int order() const { return order_; }
  int dim() const { return dim_; }

  /// A_k for k = 1..K.
  const Eigen::MatrixXd& A(int k) const { return a_[static_cast<size_t>(k - 1)]; }
  Eigen::MatrixXd& A(int k) { return a_[static_cast<size_t>(k - 1)]; }
  /// [A_1 A_2 … A_K], n × nK.
  Eigen::MatrixXd stackedA() const;
  void setStackedA(const Eigen::MatrixXd& stacked);

  Eigen::VectorXd d;
  Eigen::MatrixXd B;                 ///< lower-triangular Cholesky factor of the innovation covariance
  Eigen::MatrixXd observationNoise;  ///< R, symmetric positive semi-definite
  Eigen::VectorXd mean;              ///< per-dimension scaling of the training series
  Eigen::VectorXd stdev;
  /// Standard deviation of every row the process describes, its held-out rows included (set by
  /// model::LearnSession; ARP.json scaling.spread): the spread synthesis reproduces. Empty: stdev.
  Eigen::VectorXd spread;

  // Learning record (stored in ARP.json).
  std::string method;
  std::vector<double> logLikelihoodHistory;  ///< per EM iteration, series units
  /// Per EM iteration, the held-out rows' exact log-likelihood (empty without held-out rows).
  std::vector<double> heldOutLogLikelihoodHistory;
  int keptIteration = 0;  ///< 1-based index of the iteration whose parameters these are (0: unknown)
  RegularisationRecord regularisation;
  std::vector<std::string> columns;  ///< names of the dimensions (CSV header), may be empty
  Stabilisation stabilisation;

  /// BBᵀ, the innovation covariance.
  Eigen::MatrixXd innovationCovariance() const { return B * B.transpose(); }
  /// Sets B from a covariance (Cholesky; a semi-definite Q is factored through its eigenvalues).
  void setInnovationCovariance(const Eigen::MatrixXd& q);

  /// The nK × nK companion matrix [A_1 … A_K; I 0].
  Eigen::MatrixXd companion() const;
  std::vector<std::complex<double>> eigenvalues() const;
  double spectralRadius() const;
  bool isStable() const { return spectralRadius() < 1.0; }
  /// Oscillation frequency (Hz at `fps`) of each eigenvalue: |arg λ| · fps / 2π, same order as eigenvalues().
  std::vector<double> frequencies(double fps) const;
  /// Frequency of the complex eigenvalue pair with the largest modulus (the slowest-decaying
  /// oscillation); 0 when every eigenvalue is real.
  double dominantFrequency(double fps) const;
  /// (I − Σ A_k)⁻¹ d, the stationary mean (for a stable process).
  Eigen::VectorXd stationaryMean() const;

  /// If the spectral radius ρ exceeds `maxRadius`, replaces A_k by s^k A_k with s = maxRadius/ρ.
  /// This scales every companion eigenvalue by s (so the oscillation frequencies are unchanged and
  /// ρ becomes exactly maxRadius); d is kept. Records what was done in `stabilisation`.
  void stabilise(double maxRadius = 0.99);

  /// Stationary covariance of x_t (n × n) of a stable process: the top-left block of the solution
  /// of Σ = F Σ Fᵀ + diag(BBᵀ, 0) (doubling algorithm). Empty when the process is not stable.
  Eigen::MatrixXd stationaryCovariance() const;
  /// Changes the units of each dimension about the stationary mean (x' = m + D(x − m), D diagonal:
  /// A_k' = D A_k D⁻¹, B' = D B, R' = D R D, d' = (I − Σ A_k') m) so that the stationary variances
  /// equal `variances` exactly. Eigenvalues, the stationary mean, each dimension's normalised
  /// spectrum and all correlations stay. Returns false (and changes nothing) when not stable.
  bool matchStationaryVariance(const Eigen::VectorXd& variances);
  /// The process synthesis samples: this one in units in which each stationary
  /// variance equals the series' variance (spread², or stdev² without it) less the observation noise (at least
  /// 5 % of it). The learned B is the likelihood's; but with 80 rows of a strongly periodic
  /// flicker EM's roots sit at |λ| ≈ 1 where the stationary variance hangs on the third decimal of
  /// the radius, and stabilisation to 0.99 then shrinks it (the steady fixture's 100 frames
  /// synthesized 0.2–0.75× the fitted std without this). Unchanged when not stable.
  ArProcess forSynthesis() const;

  /// Draws `steps` states (T × n) after `burnIn` steps from the stationary mean; adds observation
  /// noise when `observed`. Deterministic for a given seed (own Gaussian generator, portable).
  Eigen::MatrixXd sample(int steps, uint64_t seed, bool observed = false, int burnIn = 200) const;

  /// One-step predictions E[y_t | y_1…y_{t−1}] for t = K+1…T (Kalman filter; reduces to
  /// Σ A_k y_{t−k} + d when R = 0). Row t of the result predicts row t of `series`; the first K
  /// rows are NaN (no prediction). Needs T ≥ K + 1.
  Result<Eigen::MatrixXd> predict(const Eigen::MatrixXd& series) const;
  /// Exact log p(y_1…y_T) by the Kalman filter (series units, natural log). Needs T ≥ K.
  Result<double> logLikelihood(const Eigen::MatrixXd& series) const;

  /// The process with its parameters mapped through x' = diag(s) x + m (used to undo the scaling of
  /// the learners' working units); sets mean/stdev to the given ones.
  ArProcess rescaled(const Eigen::VectorXd& m, const Eigen::VectorXd& s) const;

  /// Checks shapes and finiteness; the loader and learners call it. `origin` prefixes messages.
  Status validate(const std::string& origin) const;

  /// ARP.json text (keys: order, dim, A, d, B, observation_noise, log_likelihood,
  /// held_out_log_likelihood, kept_iteration, regularisation, method, scaling, columns,
  /// stabilisation, spectral_radius).
  std::string toJson(int indent = 2) const;
  /// Parses and validates ARP.json text; errors are one line prefixed with `origin`.
  static Result<ArProcess> fromJson(const std::string& text, const std::string& origin);
  /// Writes ARP.json atomically; an existing `path` is replaced only when it is a JSON file.
  Status save(const std::string& path) const;
  /// Reads through capture::readBoundedFile: a regular file of at most kMaxFileBytes.
  static Result<ArProcess> load(const std::string& path);
  static constexpr std::size_t kMaxFileBytes = std::size_t{64} << 20;

 private:
  int order_ = 0;
  int dim_ = 0;
  std::vector<Eigen::MatrixXd> a_;
};

}  // namespace flame::learning
