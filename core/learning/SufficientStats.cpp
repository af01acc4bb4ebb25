// SufficientStats: the ML M-step for A_k, d, BBᵀ and the observation noise from expected moments.
#include "core/learning/SufficientStats.h"

#include <algorithm>
#include <cmath>

namespace flame::learning {

SufficientStats::SufficientStats(int order_, int dim_) : order(order_), dim(dim_) { clear(); }

void SufficientStats::clear() {
  const int m = order * dim;
  transitions = 0.0;
  observations = 0.0;
  xx.setZero(dim, dim);
  xphi.setZero(dim, m + 1);
  phiphi.setZero(m + 1, m + 1);
  residual.setZero(dim, dim);
}

namespace {

// Clamps the eigenvalues of a symmetric matrix from below so that it is a usable covariance.
Eigen::MatrixXd floorCovariance(const Eigen::MatrixXd& c, double floor) {
  const Eigen::MatrixXd sym = 0.5 * (c + c.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(sym);
  if (es.info() != Eigen::Success) return Eigen::MatrixXd::Identity(c.rows(), c.cols()) * floor;
  if (es.eigenvalues().minCoeff() >= floor) return sym;
  const Eigen::VectorXd ev = es.eigenvalues().cwiseMax(floor);
  return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

void solveRegression(const SufficientStats& s, double ridge, double minVariance, Eigen::MatrixXd& coef,
                     Eigen::MatrixXd& cov) {
  const int m = s.order * s.dim;
  Eigen::MatrixXd g = s.phiphi;
  g.diagonal().head(m).array() += ridge * std::max(1.0, s.transitions);
  // Coefficients C solve C G = Σxφ; G is symmetric positive definite thanks to the ridge.
  Eigen::LLT<Eigen::MatrixXd> llt(g);
  if (llt.info() != Eigen::Success) {
    g.diagonal().array() += 1e-9 * std::max(1.0, g.diagonal().cwiseAbs().maxCoeff());
    llt.compute(g);
  }
  coef = llt.solve(s.xphi.transpose()).transpose();
  // The full expansion keeps Q positive semi-definite even when the ridge moved C off the exact ML.
  Eigen::MatrixXd q = s.xx - coef * s.xphi.transpose() - s.xphi * coef.transpose() + coef * s.phiphi * coef.transpose();
  q /= std::max(1.0, s.transitions);
  cov = floorCovariance(q, minVariance);
}

void solvePenalisedRegression(const SufficientStats& s, const Prior& prior, double minVariance, Eigen::MatrixXd& coef,
                              Eigen::MatrixXd& cov) {
  coef = penalisedCoefficients(s.xphi, s.phiphi, s.transitions, prior.penalty,
                               prior.target.size() > 0 ? &prior.target : nullptr);
  Eigen::MatrixXd q = s.xx - coef * s.xphi.transpose() - s.xphi * coef.transpose() + coef * s.phiphi * coef.transpose();
  q /= std::max(1.0, s.transitions);
  // Shrink the correlations toward 0, keep the variances.
  const double rho = std::clamp(prior.covarianceShrinkage, 0.0, 1.0);
  const Eigen::VectorXd diag = q.diagonal();
  q *= 1.0 - rho;
  q.diagonal() = diag;
  cov = floorCovariance(q, minVariance);
}

Status SufficientStats::maximise(const LearnOptions& options, ArProcess& p, const Prior* prior) const {
  if (!xx.allFinite() || !xphi.allFinite() || !phiphi.allFinite() || !residual.allFinite())
    return fail("learn: the E-step produced non-finite moments");
  const int m = order * dim;
  Eigen::MatrixXd coef, q;
  if (prior != nullptr && prior->active)
    solvePenalisedRegression(*this, *prior, options.minVariance, coef, q);
  else
    solveRegression(*this, options.ridge, options.minVariance, coef, q);
  p.setStackedA(coef.leftCols(m));
  p.d = coef.col(m);
  p.setInnovationCovariance(q);
  // Diagonal observation noise: independent measurement errors per fitted parameter.
  Eigen::VectorXd r = residual.diagonal() / std::max(1.0, observations);
  p.observationNoise = r.cwiseMax(options.minVariance).cwiseMin(options.maxObservationNoise).asDiagonal();
  return {};
}

}  // namespace flame::learning
