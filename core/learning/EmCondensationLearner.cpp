// EmCondensationLearner: fully adapted particle filter + backward-simulation (or genealogy) smoother as the EM E-step.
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

// Forward-filtering backward-simulation (Godsill, Doucet & West 2004) on the augmented state.
// zs[t] (nK × Np) and ws[t] are the filter's particles and weights at t = K−1…T−1; zs[K−1] holds
// [x_{K−1}; …; x_0]. Each of the `paths` trajectories is drawn backwards: x_{T−1} from the final
// weights, then x_t from p(x_t | x*_{t+1:T−1}, y_{1:t}) ∝ Σ_i w_t^i δ(x_t − x_t^i) ∏_{k=1..K}
// N(x*_{t+k}; Σ_l A_l x_{t+k−l} + d, BBᵀ), where lags at or before t come from particle i's own
// history. Only x_t is kept of the chosen particle (its older blocks are drawn at the next steps),
// except at t = K−1, whose particle also gives x_{K−2}…x_0. The Gaussian terms are evaluated for
// all (trajectory, particle) pairs at once as whitened squared distances (one matrix product).
void backwardSimulation(const ArProcess& p, const std::vector<Eigen::MatrixXd>& zs,
                        const std::vector<Eigen::VectorXd>& ws, int paths, GaussianRng& rng,
                        std::vector<Eigen::MatrixXd>& path) {
  const int K = p.order(), n = p.dim();
  const int T = static_cast<int>(zs.size());
  const int np = static_cast<int>(zs[static_cast<size_t>(T - 1)].cols());
  const Eigen::MatrixXd lq = choleskyL(p.innovationCovariance());
  const auto lqv = lq.triangularView<Eigen::Lower>();
  path.assign(static_cast<size_t>(T), Eigen::MatrixXd(n, paths));
  std::vector<int> choice(static_cast<size_t>(paths));
  auto draw = [&](const Eigen::VectorXd& logw, int j) {
    const double mx = logw.maxCoeff();
    const Eigen::ArrayXd pw = (logw.array() - mx).exp();
    const double target = rng.uniform() * pw.sum();
    double cum = 0.0;
    int i = 0;
    for (; i < np - 1; ++i) {
      cum += pw(i);
      if (cum >= target) break;
    }
    choice[static_cast<size_t>(j)] = i;
  };
  {
    const Eigen::VectorXd logw = ws[static_cast<size_t>(T - 1)].array().max(1e-300).log();
    for (int j = 0; j < paths; ++j) draw(logw, j);
    for (int j = 0; j < paths; ++j)
      path[static_cast<size_t>(T - 1)].col(j) =
          zs[static_cast<size_t>(T - 1)].col(choice[static_cast<size_t>(j)]).head(n);
  }
  Eigen::MatrixXd g(n, np), target(n, paths), logw(paths, np);
  for (int t = T - 2; t >= K - 1; --t) {
    const Eigen::MatrixXd& zt = zs[static_cast<size_t>(t)];
    logw.setZero();
    for (int k = 1; k <= K && t + k <= T - 1; ++k) {
      // Mean of x_{t+k}: the lags l = k…K reach particle i's blocks (block l − k is x_{t+k−l}),
      // the lags l < k the trajectory's own x*_{t+k−l}.
      g.setZero();
      for (int l = k; l <= K; ++l) g.noalias() += p.A(l) * zt.middleRows((l - k) * n, n);
      target = path[static_cast<size_t>(t + k)];
      target.colwise() -= p.d;
      for (int l = 1; l < k; ++l) target.noalias() -= p.A(l) * path[static_cast<size_t>(t + k - l)];
      lqv.solveInPlace(g);
      lqv.solveInPlace(target);
      // −½‖target_j − g_i‖² = target_j·g_i − ½‖g_i‖² − ½‖target_j‖²; the last term is constant in i.
      logw.noalias() += target.transpose() * g;
      logw.rowwise() -= 0.5 * g.colwise().squaredNorm();
    }
    const Eigen::RowVectorXd logFilter = ws[static_cast<size_t>(t)].array().max(1e-300).log().transpose();
    for (int j = 0; j < paths; ++j) {
      const Eigen::VectorXd lw = (logw.row(j) + logFilter).transpose();
      draw(lw, j);
    }
    for (int j = 0; j < paths; ++j)
      path[static_cast<size_t>(t)].col(j) = zt.col(choice[static_cast<size_t>(j)]).head(n);
    if (t == K - 1)
      for (int b = 1; b < K; ++b)
        for (int j = 0; j < paths; ++j)
          path[static_cast<size_t>(K - 1 - b)].col(j) = zt.col(choice[static_cast<size_t>(j)]).segment(b * n, n);
  }
}

}  // namespace

double EmCondensationLearner::expectation(const ArProcess& p, const Eigen::MatrixXd& series, int np, uint64_t seed,
                                          SufficientStats& st, ParticleSmoother smoother, int backwardPaths) {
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
  const bool backward = smoother == ParticleSmoother::BackwardSimulation;
  // Backward simulation needs every filter distribution: the augmented particles and their weights.
  std::vector<Eigen::MatrixXd> zs(backward ? static_cast<size_t>(T) : 0);
  std::vector<Eigen::VectorXd> ws(backward ? static_cast<size_t>(T) : 0);
  Eigen::MatrixXd z(m, np), znew(m, np), f(n, np), e(n, np), eps(std::max(n, m), np);
  for (int i = 0; i < np; ++i) {
    Eigen::VectorXd w0(m);
    for (int j = 0; j < m; ++j) w0(j) = rng.normal();
    z.col(i) = mu0 + l0 * w0;
  }
  for (int t = 0; t < K; ++t) xs[static_cast<size_t>(t)] = z.middleRows((K - 1 - t) * n, n);

  Eigen::VectorXd w = Eigen::VectorXd::Constant(np, 1.0 / np), logLam(np), lam(np);
  if (backward) {
    zs[static_cast<size_t>(K - 1)] = z;
    ws[static_cast<size_t>(K - 1)] = w;
  }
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
    if (backward) {
      zs[static_cast<size_t>(t)] = z;
      ws[static_cast<size_t>(t)] = w;
    }
  }

  // path[t] (n × P) holds P smoothed trajectories, each weighted by pathWeight.
  std::vector<Eigen::MatrixXd> path;
  Eigen::VectorXd pathWeight;
  if (backward) {
    const int paths = backwardPaths > 0 ? backwardPaths : np;
    backwardSimulation(p, zs, ws, paths, rng, path);
    pathWeight = Eigen::VectorXd::Constant(paths, 1.0 / paths);
  } else {
    // Genealogy smoothing: trace every final particle's ancestry back and average with the final weights.
    path.assign(static_cast<size_t>(T), Eigen::MatrixXd(n, np));
    std::vector<int> cur(static_cast<size_t>(np));
    for (int i = 0; i < np; ++i) cur[static_cast<size_t>(i)] = i;
    for (int t = T - 1; t >= 0; --t) {
      for (int i = 0; i < np; ++i)
        path[static_cast<size_t>(t)].col(i) = xs[static_cast<size_t>(t)].col(cur[static_cast<size_t>(i)]);
      if (t >= K)
        for (int i = 0; i < np; ++i)
          cur[static_cast<size_t>(i)] =
              parent[static_cast<size_t>(t)][static_cast<size_t>(cur[static_cast<size_t>(i)])];
    }
    pathWeight = w;
  }
  const Eigen::VectorXd sw = pathWeight.cwiseSqrt();
  const Eigen::Index cols = pathWeight.size();
  Eigen::MatrixXd stacked(n + m + 1, cols);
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
  Eigen::MatrixXd res(n, cols);
  for (int t = 0; t < T; ++t) {
    res = ((-path[static_cast<size_t>(t)]).colwise() + yt.col(t)) * sw.asDiagonal();
    st.residual.noalias() += res * res.transpose();
  }
  st.observations += T;
  return ll;
}

Result<LearnResult> EmCondensationLearner::learn(const Eigen::MatrixXd& series, const LearnOptions& requested,
                                                 const std::vector<std::string>& columns) const {
  auto w = EmDriver::prepare(series, requested, columns);
  if (!w) return std::move(w).takeError();
  const LearnOptions& options = w->options;  // the order chosen, when it was to be
  const Eigen::MatrixXd& z = w->z;
  uint64_t iteration = 0;
  auto estep = [&](const ArProcess& p, SufficientStats& stats) {
    ++iteration;
    const uint64_t seed = options.seed * 0x9E3779B97F4A7C15ull + iteration;
    return expectation(p, z, options.particles, seed, stats, options.smoother, options.backwardPaths);
  };
  auto run = EmDriver::run(*w, EmDriver::initialProcess(*w, options), options, estep, false, kParticlePatience);
  if (!run) return std::move(run).takeError();
  ArProcess working = run->process;
  return EmDriver::finish(std::move(working), *w, series, options, name(), columns, std::move(*run));
}

}  // namespace flame::learning
