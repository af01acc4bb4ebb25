// EmCondensationLearner: fully adapted particle filter + genealogy smoother as the EM E-step.
#include "core/learning/EmCondensationLearner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/learning/AugmentedKalman.h"
#include "core/learning/EmDriver.h"
#include "core/learning/GaussianRng.h"

namespace flame::learning {

namespace {

constexpr double kLog2Pi = 1.8378770664093454836;

Eigen::MatrixXd choleskyL(const Eigen::MatrixXd& a) {
  Eigen::MatrixXd b = 0.5 * (a + a.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(b);
  double jitter = 1e-12 * std::max(1e-300, b.diagonal().cwiseAbs().maxCoeff());
  while (llt.info() != Eigen::Success && jitter < 1e300) {
    Eigen::MatrixXd c = b;
    c.diagonal().array() += jitter;
    llt.compute(c);
    jitter *= 100.0;
  }
  return llt.matrixL();
}

// Systematic resampling: one uniform, Nc evenly spaced pointers into the cumulative weights.
void systematicResample(const Eigen::VectorXd& w, double u, std::vector<int>& idx) {
  const int n = static_cast<int>(w.size());
  idx.resize(static_cast<size_t>(n));
  double cum = w(0);
  int j = 0;
  for (int i = 0; i < n; ++i) {
    const double target = (i + u) / n;
    while (target > cum && j < n - 1) cum += w(++j);
    idx[static_cast<size_t>(i)] = j;
  }
}

}  // namespace

double EmCondensationLearner::expectation(const ArProcess& p, const Eigen::MatrixXd& series, int np, uint64_t seed,
                                          SufficientStats& st) {
  const int K = p.order();
  const int n = p.dim();
  const int m = n * K;
  const int T = static_cast<int>(series.rows());
  GaussianRng rng(seed);
  const Eigen::MatrixXd yt = series.transpose();
  const Eigen::MatrixXd a = p.stackedA();
  const Eigen::MatrixXd q = p.innovationCovariance();
  const Eigen::MatrixXd& r = p.observationNoise;

  // Optimal proposal N(G f + H y, Σ) with Σ = (Q⁻¹ + R⁻¹)⁻¹ = Q − Q (Q + R)⁻¹ Q, G = R (Q+R)⁻¹, H = Q (Q+R)⁻¹.
  const Eigen::MatrixXd lPred = choleskyL(q + r);
  Eigen::LLT<Eigen::MatrixXd> predLlt;
  predLlt.compute(lPred * lPred.transpose());
  const Eigen::MatrixXd qsInv = predLlt.solve(Eigen::MatrixXd::Identity(n, n));
  const Eigen::MatrixXd gMat = r * qsInv;
  const Eigen::MatrixXd hMat = q * qsInv;
  const Eigen::MatrixXd lSigma = choleskyL(q - q * qsInv * q);
  const double logDetPred = 2.0 * lPred.diagonal().array().log().sum();

  // First state from its exact posterior.
  Eigen::VectorXd mu0;
  Eigen::MatrixXd p0;
  double ll = 0.0;
  AugmentedKalman(p).initialPosterior(yt, mu0, p0, ll);
  const Eigen::MatrixXd l0 = choleskyL(p0);

  std::vector<Eigen::MatrixXd> xs(static_cast<size_t>(T), Eigen::MatrixXd(n, np));
  std::vector<std::vector<int>> parent(static_cast<size_t>(T));
  Eigen::MatrixXd z(m, np), znew(m, np), f(n, np), e(n, np), eps(std::max(n, m), np);
  for (int i = 0; i < np; ++i) {
    Eigen::VectorXd w0(m);
    for (int j = 0; j < m; ++j) w0(j) = rng.normal();
    z.col(i) = mu0 + l0 * w0;
  }
  for (int t = 0; t < K; ++t) xs[static_cast<size_t>(t)] = z.middleRows((K - 1 - t) * n, n);

  Eigen::VectorXd w = Eigen::VectorXd::Constant(np, 1.0 / np), logLam(np), lam(np);
  std::vector<int> idx(static_cast<size_t>(np));
  for (int t = K; t < T; ++t) {
    f.noalias() = a * z;
    f.colwise() += p.d;
    e = (-f).colwise() + yt.col(t);
    lPred.triangularView<Eigen::Lower>().solveInPlace(e);
    const Eigen::VectorXd quad = e.colwise().squaredNorm().transpose();
    logLam = w.array().log() - 0.5 * quad.array();
    const double mx = logLam.maxCoeff();
    lam = (logLam.array() - mx).exp();
    const double sum = lam.sum();
    ll += mx + std::log(sum) - 0.5 * (n * kLog2Pi + logDetPred);
    lam /= sum;
    const double ess = 1.0 / lam.squaredNorm();
    if (ess < 0.5 * np) {
      systematicResample(lam, rng.uniform(), idx);
      w.setConstant(1.0 / np);
    } else {
      for (int i = 0; i < np; ++i) idx[static_cast<size_t>(i)] = i;
      w = lam;
    }
    for (int i = 0; i < np; ++i)
      for (int j = 0; j < n; ++j) eps(j, i) = rng.normal();
    const Eigen::VectorXd hy = hMat * yt.col(t);
    Eigen::MatrixXd& x = xs[static_cast<size_t>(t)];
    for (int i = 0; i < np; ++i) {
      const int src = idx[static_cast<size_t>(i)];
      x.col(i).noalias() = gMat * f.col(src);
      if (m > n) znew.col(i).tail(m - n) = z.col(src).head(m - n);
    }
    x.colwise() += hy;
    x.noalias() += lSigma * eps.topRows(n);
    znew.topRows(n) = x;
    z.swap(znew);
    parent[static_cast<size_t>(t)] = idx;
  }

  // Genealogy smoothing: trace every final particle's ancestry back and average with the final weights.
  std::vector<Eigen::MatrixXd> path(static_cast<size_t>(T), Eigen::MatrixXd(n, np));
  std::vector<int> cur(static_cast<size_t>(np));
  for (int i = 0; i < np; ++i) cur[static_cast<size_t>(i)] = i;
  for (int t = T - 1; t >= 0; --t) {
    for (int i = 0; i < np; ++i) path[static_cast<size_t>(t)].col(i) = xs[static_cast<size_t>(t)].col(cur[static_cast<size_t>(i)]);
    if (t >= K)
      for (int i = 0; i < np; ++i) cur[static_cast<size_t>(i)] = parent[static_cast<size_t>(t)][static_cast<size_t>(cur[static_cast<size_t>(i)])];
  }
  const Eigen::VectorXd sw = w.cwiseSqrt();
  Eigen::MatrixXd stacked(n + m + 1, np);
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(n + m + 1, n + m + 1);
  for (int t = K; t < T; ++t) {
    for (int k = 0; k <= K; ++k) stacked.middleRows(k * n, n) = path[static_cast<size_t>(t - k)];
    stacked.row(n + m).setOnes();
    stacked = stacked * sw.asDiagonal();
    gram.selfadjointView<Eigen::Lower>().rankUpdate(stacked);
  }
  const Eigen::MatrixXd full = gram.selfadjointView<Eigen::Lower>();
  st.xx += full.topLeftCorner(n, n);
  st.xphi += full.block(0, n, n, m + 1);
  st.phiphi += full.bottomRightCorner(m + 1, m + 1);
  st.transitions += T - K;
  Eigen::MatrixXd res(n, np);
  for (int t = 0; t < T; ++t) {
    res = ((-path[static_cast<size_t>(t)]).colwise() + yt.col(t)) * sw.asDiagonal();
    st.residual.noalias() += res * res.transpose();
  }
  st.observations += T;
  return ll;
}

Result<LearnResult> EmCondensationLearner::learn(const Eigen::MatrixXd& series, const LearnOptions& options,
                                                 const std::vector<std::string>& columns) const {
  auto w = EmDriver::prepare(series, options, columns);
  if (!w) return std::move(w).takeError();
  const Eigen::MatrixXd& z = w->z;
  uint64_t iteration = 0;
  auto estep = [&](const ArProcess& p, SufficientStats& stats) {
    ++iteration;
    const uint64_t seed = options.seed * 0x9E3779B97F4A7C15ull + iteration;
    return expectation(p, z, options.particles, seed, stats);
  };
  auto run = EmDriver::run(*w, EmDriver::initialProcess(*w, options), options, estep, false);
  if (!run) return std::move(run).takeError();
  ArProcess working = run->process;
  return EmDriver::finish(std::move(working), *w, series, options, name(), columns, std::move(*run));
}

}  // namespace flame::learning
