// Regularisation: coupling penalties by hv-block cross-validation over time, and the Schäfer–Strimmer intensity for
// BBᵀ.
#include "core/learning/Regularisation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>

#include "core/learning/Learner.h"

namespace flame::learning {

std::vector<int> parameterGroups(const std::vector<std::string>& columns, int dim) {
  std::vector<int> groups(static_cast<size_t>(dim));
  if (static_cast<int>(columns.size()) != dim) {
    for (int i = 0; i < dim; ++i) groups[static_cast<size_t>(i)] = i;
    return groups;
  }
  std::map<std::string, int> ids;
  for (int i = 0; i < dim; ++i) {
    std::string key = columns[static_cast<size_t>(i)];
    size_t end = key.size();
    while (end > 0 && std::isdigit(static_cast<unsigned char>(key[end - 1]))) --end;
    if (end < key.size() && end > 1 && key[end - 1] == '_') key = key.substr(0, end - 1);
    auto it = ids.emplace(key, static_cast<int>(ids.size())).first;
    groups[static_cast<size_t>(i)] = it->second;
  }
  return groups;
}

Eigen::MatrixXd Prior::penaltyMatrix(int order, const std::vector<int>& groups, double coupling, double withinGroup,
                                     double ownLags) {
  const int n = static_cast<int>(groups.size());
  Eigen::MatrixXd pen = Eigen::MatrixXd::Zero(n, n * order + 1);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < order; ++k)
      for (int j = 0; j < n; ++j)
        pen(i, k * n + j) = j == i                                                             ? ownLags
                            : groups[static_cast<size_t>(j)] == groups[static_cast<size_t>(i)] ? withinGroup
                                                                                               : coupling;
  return pen;
}

double Prior::bestCvError() const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : candidates) best = std::min(best, c.cvError);
  return best;
}

Eigen::MatrixXd penalisedCoefficients(const Eigen::MatrixXd& xphi, const Eigen::MatrixXd& phiphi, double n,
                                      const Eigen::MatrixXd& penalty, const Eigen::MatrixXd* target) {
  const bool toward = target != nullptr && target->rows() == xphi.rows() && target->cols() == xphi.cols();
  const Eigen::Index rows = xphi.rows(), p = phiphi.rows();
  Eigen::MatrixXd coef(rows, p);
  Eigen::MatrixXd g(p, p);
  Eigen::LLT<Eigen::MatrixXd> llt;
  const double scale = std::max(1.0, n);
  for (Eigen::Index i = 0; i < rows; ++i) {
    g = phiphi;
    g.diagonal() += scale * penalty.row(i).transpose();
    llt.compute(g);
    if (llt.info() != Eigen::Success) {
      g.diagonal().array() += 1e-9 * std::max(1.0, g.diagonal().cwiseAbs().maxCoeff());
      llt.compute(g);
    }
    if (toward)
      coef.row(i) = llt.solve(xphi.row(i).transpose() +
                              scale * penalty.row(i).transpose().cwiseProduct(target->row(i).transpose()))
                        .transpose();
    else
      coef.row(i) = llt.solve(xphi.row(i).transpose()).transpose();
  }
  return coef;
}

double diagonalShrinkageIntensity(const Eigen::MatrixXd& residuals) {
  const Eigen::Index N = residuals.rows(), n = residuals.cols();
  if (N < 3 || n < 2) return 0.0;
  Eigen::MatrixXd r = residuals.rowwise() - residuals.colwise().mean();
  for (Eigen::Index j = 0; j < n; ++j) {
    const double sd = std::sqrt(r.col(j).squaredNorm() / static_cast<double>(N - 1));
    if (sd > 0) r.col(j) /= sd;
  }
  const double nn = static_cast<double>(N);
  double num = 0.0, den = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const Eigen::ArrayXd w = r.col(i).array() * r.col(j).array();
      const double mean = w.mean();
      const double rij = nn / (nn - 1.0) * mean;
      const double var = nn / std::pow(nn - 1.0, 3) * (w - mean).square().sum();
      num += var;
      den += rij * rij;
    }
  if (!(den > 0)) return 1.0;
  return std::clamp(num / den, 0.0, 1.0);
}

namespace {

// The regression rows of a working series: x_t and φ_t = [x_{t−1}; …; x_{t−K}; 1] for t = K…T−1.
void regressionRows(const Eigen::MatrixXd& z, int order, Eigen::MatrixXd& x, Eigen::MatrixXd& phi) {
  const int T = static_cast<int>(z.rows()), n = static_cast<int>(z.cols()), m = n * order;
  const int N = T - order;
  x.resize(N, n);
  phi.resize(N, m + 1);
  for (int t = order; t < T; ++t) {
    x.row(t - order) = z.row(t);
    for (int k = 0; k < order; ++k) phi.row(t - order).segment(k * n, n) = z.row(t - 1 - k);
    phi(t - order, m) = 1.0;
  }
}

// Least-squares AR(K) coefficients of one working series s (T), with the ridge of the M-step.
Eigen::VectorXd ownAutoregression(const Eigen::VectorXd& s, int order, double ridge) {
  const int T = static_cast<int>(s.size());
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(order, order);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(order);
  Eigen::VectorXd phi(order);
  for (int t = order; t < T; ++t) {
    for (int k = 0; k < order; ++k) phi(k) = s(t - k - 1);
    g.noalias() += phi * phi.transpose();
    b += phi * s(t);
  }
  g.diagonal().array() += ridge * std::max(1, T - order) + 1e-12;
  return g.llt().solve(b);
}

}  // namespace

Eigen::MatrixXd lightTarget(const Eigen::MatrixXd& z, int order, const Eigen::VectorXd& u, double ridge) {
  const int n = static_cast<int>(z.cols());
  Eigen::MatrixXd target = Eigen::MatrixXd::Zero(n, n * order + 1);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, order);
  for (int i = 0; i < n; ++i) d.row(i) = ownAutoregression(z.col(i), order, ridge).transpose();
  const Eigen::VectorXd phi = ownAutoregression(z * u, order, ridge);
  const Eigen::MatrixXd p = u * u.transpose();
  const Eigen::MatrixXd rest = Eigen::MatrixXd::Identity(n, n) - p;
  for (int k = 0; k < order; ++k) target.block(0, k * n, n, n) = d.col(k).asDiagonal() * rest + phi(k) * p;
  return target;
}

Result<Prior> choosePrior(const Eigen::MatrixXd& z, const LearnOptions& o, const std::vector<int>& groups,
                          const Eigen::VectorXd& combination) {
  Prior prior;
  prior.groups = groups;
  if (o.regularisation == Regularisation::None) return prior;
  const int K = o.order;
  const int n = static_cast<int>(z.cols());
  prior.active = true;
  prior.order = K;
  if (o.target == PriorTarget::Light && combination.size() == n && combination.norm() > 0 && combination.allFinite()) {
    prior.combination = combination.normalized();
    prior.target = lightTarget(z, K, prior.combination, o.ridge);
    prior.targetName = "light";
  }
  const bool toward = prior.target.size() > 0;
  const Eigen::MatrixXd* target = toward ? &prior.target : nullptr;
  // Toward the light target every coefficient is shrunk (the own lags by λ_g); toward the per-parameter processes
  // the own lags are free.
  auto penaltyFor = [&](double coupling, double withinGroup) {
    return Prior::penaltyMatrix(K, groups, coupling, withinGroup, toward ? std::max(withinGroup, o.ridge) : o.ridge);
  };
  Eigen::MatrixXd x, phi;
  regressionRows(z, K, x, phi);
  const int N = static_cast<int>(x.rows());
  const Eigen::MatrixXd gAll = phi.transpose() * phi;
  const Eigen::MatrixXd bAll = x.transpose() * phi;
  // The penalised fit on all rows: its residuals give ρ, and it is EM's starting point.
  auto residualsOf = [&](const Eigen::MatrixXd& pen) {
    prior.startCoefficients = penalisedCoefficients(bAll, gAll, N, pen, target);
    return Eigen::MatrixXd(x - phi * prior.startCoefficients.transpose());
  };
  auto finishStart = [&](const Eigen::MatrixXd& residuals) {
    Eigen::MatrixXd q = residuals.transpose() * residuals / std::max(1, N);
    const Eigen::VectorXd diag = q.diagonal();
    q *= 1.0 - prior.covarianceShrinkage;
    q.diagonal() = diag;
    prior.startCovariance = q;
  };
  if (o.regularisation == Regularisation::Fixed) {
    prior.coupling = o.couplingPenalty;
    prior.withinGroup = o.groupPenalty;
    prior.penalty = penaltyFor(prior.coupling, prior.withinGroup);
    const Eigen::MatrixXd res = residualsOf(prior.penalty);
    prior.covarianceShrinkage = o.covarianceShrinkage >= 0.0 ? o.covarianceShrinkage : diagonalShrinkageIntensity(res);
    finishStart(res);
    return prior;
  }
  // Automatic: a log grid of λ_c, and λ_g = λ_c or λ_c/10 when some group has several members.
  bool sharedGroup = false;
  for (int i = 0; i < n && !sharedGroup; ++i)
    for (int j = i + 1; j < n; ++j)
      if (groups[static_cast<size_t>(i)] == groups[static_cast<size_t>(j)]) {
        sharedGroup = true;
        break;
      }
  std::vector<PenaltyCandidate> grid;
  if (n > 1)
    for (int e = 0; e <= 12; ++e) {
      const double lc = 1e-3 * std::pow(10.0, 0.5 * e);
      grid.push_back({lc, lc, 0.0});
      if (sharedGroup) grid.push_back({lc, 0.1 * lc, 0.0});
    }
  if (grid.empty()) grid.push_back({0.0, 0.0, 0.0});
  // hv-block cross-validation: F contiguous blocks; each is predicted one step ahead by the fit on the
  // rows that are neither in it nor within K rows of it (their regressors overlap the block's).
  const int folds = std::clamp(N / 8, 2, 5);
  std::vector<Eigen::MatrixXd> gTrain(static_cast<size_t>(folds)), bTrain(static_cast<size_t>(folds));
  std::vector<int> begin(static_cast<size_t>(folds)), end(static_cast<size_t>(folds)),
      trainRows(static_cast<size_t>(folds));
  for (int f = 0; f < folds; ++f) {
    const size_t fi = static_cast<size_t>(f);
    begin[fi] = f * N / folds;
    end[fi] = (f + 1) * N / folds;
    const int lo = std::max(0, begin[fi] - K), hi = std::min(N, end[fi] + K);
    const auto ex = phi.middleRows(lo, hi - lo);
    gTrain[fi] = gAll - ex.transpose() * ex;
    bTrain[fi] = bAll - x.middleRows(lo, hi - lo).transpose() * ex;
    trainRows[fi] = N - (hi - lo);
  }
  double best = std::numeric_limits<double>::infinity();
  size_t bestIndex = 0;
  for (size_t c = 0; c < grid.size(); ++c) {
    const Eigen::MatrixXd pen = penaltyFor(grid[c].coupling, grid[c].withinGroup);
    double sse = 0.0;
    for (int f = 0; f < folds; ++f) {
      const size_t fi = static_cast<size_t>(f);
      const Eigen::MatrixXd coef = penalisedCoefficients(bTrain[fi], gTrain[fi], trainRows[fi], pen, target);
      const int len = end[fi] - begin[fi];
      sse += (x.middleRows(begin[fi], len) - phi.middleRows(begin[fi], len) * coef.transpose()).squaredNorm();
    }
    grid[c].cvError = sse / (static_cast<double>(N) * n);
    if (!std::isfinite(grid[c].cvError)) return fail("learn: cross-validation of the regularisation is not finite");
    if (grid[c].cvError < best) {
      best = grid[c].cvError;
      bestIndex = c;
    }
  }
  prior.coupling = grid[bestIndex].coupling;
  prior.withinGroup = grid[bestIndex].withinGroup;
  prior.candidates = std::move(grid);
  prior.penalty = penaltyFor(prior.coupling, prior.withinGroup);
  const Eigen::MatrixXd res = residualsOf(prior.penalty);
  prior.covarianceShrinkage = diagonalShrinkageIntensity(res);
  finishStart(res);
  return prior;
}

}  // namespace flame::learning
