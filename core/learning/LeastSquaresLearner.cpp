// LeastSquaresLearner: moments of the observations themselves, one ridge-regularised solve.
#include "core/learning/LeastSquaresLearner.h"

#include "core/learning/EmDriver.h"
#include "core/learning/SufficientStats.h"

namespace flame::learning {

Result<LearnResult> LeastSquaresLearner::learn(const Eigen::MatrixXd& series, const LearnOptions& requested,
                                               const std::vector<std::string>& columns) const {
  auto w = EmDriver::prepare(series, requested, columns);
  if (!w) return std::move(w).takeError();
  const LearnOptions& options = w->options;  // the order chosen, when it was to be
  const int K = options.order;
  const int n = static_cast<int>(w->z.cols());
  const int T = static_cast<int>(w->z.rows());
  const int m = n * K;
  // Stack [x_t; x_{t−1}; …; x_{t−K}; 1] as columns and form all moments with one product.
  Eigen::MatrixXd stacked(n + m + 1, T - K);
  for (int t = K; t < T; ++t) {
    for (int k = 0; k <= K; ++k) stacked.col(t - K).segment(k * n, n) = w->z.row(t - k).transpose();
    stacked(n + m, t - K) = 1.0;
  }
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(n + m + 1, n + m + 1);
  gram.selfadjointView<Eigen::Lower>().rankUpdate(stacked);
  const Eigen::MatrixXd full = gram.selfadjointView<Eigen::Lower>();
  SufficientStats st(K, n);
  st.transitions = T - K;
  st.xx = full.topLeftCorner(n, n);
  st.xphi = full.block(0, n, n, m + 1);
  st.phiphi = full.bottomRightCorner(m + 1, m + 1);
  Eigen::MatrixXd coef, q;
  if (w->prior.active)
    solvePenalisedRegression(st, w->prior, options.minVariance, coef, q);
  else
    solveRegression(st, options.ridge, options.minVariance, coef, q);
  ArProcess p(K, n);
  p.setStackedA(coef.leftCols(m));
  p.d = coef.col(m);
  p.setInnovationCovariance(q);
  p.observationNoise.setZero();
  LearnResult r;
  r.iterations = 1;
  r.converged = true;
  r.bestIteration = 1;
  r.prior = w->prior;
  auto out = EmDriver::finish(std::move(p), *w, series, options, name(), columns, std::move(r));
  if (out) out->process.logLikelihoodHistory = {out->finalLogLikelihood};
  return out;
}

}  // namespace flame::learning
