// EmDriver: series checks, §4.2 initialisation, the EM iteration with its stopping rules, rescaling.
#include "core/learning/EmDriver.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/learning/AugmentedKalman.h"

namespace flame::learning {

Result<WorkingSeries> EmDriver::prepare(const Eigen::MatrixXd& y, const LearnOptions& o,
                                        const std::vector<std::string>& columns) {
  FLAME_TRY(o.check());
  const int T = static_cast<int>(y.rows());
  const int n = static_cast<int>(y.cols());
  if (n < 1) return fail("learn: the series has no columns");
  // Plain ML needs as many equations as unknowns per row of [A d] (fewer leaves A determined by the ridge alone);
  // under a prior the penalised regression is defined with fewer, and the cross-validation needs 2 blocks of 8 rows.
  const bool plain = o.regularisation == Regularisation::None;
  // Plain ML has no cross-validation to choose by: it learns at `order`.
  std::vector<int> orders = plain ? std::vector<int>{} : o.orderChoices;
  if (orders.empty()) orders.push_back(o.order);
  auto rowsNeeded = [&](int k) { return plain ? k + n * k + 1 : k + 16; };
  const int smallest = *std::min_element(orders.begin(), orders.end());
  if (T < rowsNeeded(smallest))
    return fail("learn: the series has " + std::to_string(T) + " rows; order " + std::to_string(smallest) + " over " +
                std::to_string(n) + " columns needs at least " +
                (plain ? "K + nK + 1 = " : "K + 16 (under the prior) = ") + std::to_string(rowsNeeded(smallest)));
  auto name = [&](int i) {
    return i < static_cast<int>(columns.size()) ? "'" + columns[static_cast<size_t>(i)] + "'" : std::to_string(i + 1);
  };
  WorkingSeries w;
  w.mean = y.colwise().mean().transpose();
  w.stdev.resize(n);
  for (int i = 0; i < n; ++i) {
    if (!y.col(i).allFinite()) return fail("learn: column " + name(i) + " has non-finite values");
    const double sd = std::sqrt((y.col(i).array() - w.mean(i)).square().sum() / std::max(1, T - 1));
    if (!(sd > 1e-12 * std::max(1.0, std::abs(w.mean(i)))))
      return fail("learn: column " + name(i) + " is constant (a process cannot be learned for it; drop the column)");
    w.stdev(i) = sd;
  }
  w.z = (y.rowwise() - w.mean.transpose()).array().rowwise() / w.stdev.transpose().array();
  w.unitsCorrection = -static_cast<double>(T) * w.stdev.array().log().sum();
  const std::vector<int> groups = parameterGroups(columns, n);
  // The light's combination in working units: x_i = m_i + s_i z_i, so ∂light/∂z_i = s_i ∂light/∂x_i.
  Eigen::VectorXd combination;
  if (o.lightGradient.size() > 0) {
    if (o.lightGradient.size() != n)
      return fail("learn: the light gradient has " + std::to_string(o.lightGradient.size()) + " values for " +
                  std::to_string(n) + " columns");
    combination = o.lightGradient.cwiseProduct(w.stdev);
  }
  // One order, or the one whose prior predicts the held-out blocks of its cross-validation best.
  std::vector<double> errors;
  double bestError = std::numeric_limits<double>::infinity();
  for (int k : orders) {
    LearnOptions ok = o;
    ok.order = k;
    ok.orderChoices.clear();
    if (T < rowsNeeded(k)) {
      errors.push_back(std::numeric_limits<double>::infinity());
      continue;
    }
    auto prior = choosePrior(w.z, ok, groups, combination);
    if (!prior) return std::move(prior).takeError();
    const double e = orders.size() > 1 ? prior->bestCvError() : 0.0;
    errors.push_back(e);
    if (w.order == 0 || e < bestError) {
      bestError = e;
      w.order = k;
      w.prior = std::move(*prior);
      w.options = ok;
    }
  }
  if (orders.size() > 1) {
    w.prior.orders = orders;
    w.prior.orderErrors = errors;
  }
  return w;
}

ArProcess EmDriver::initialProcess(const WorkingSeries& w, const LearnOptions& o) {
  const int K = w.order > 0 ? w.order : o.order;
  const int n = static_cast<int>(w.z.cols());
  const int T = static_cast<int>(w.z.rows());
  ArProcess p(K, n);
  // Per dimension: z_i(t) = Σ a_ik z_i(t−k), least squares with the same ridge as the M-step.
  for (int i = 0; i < n; ++i) {
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(K, K);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(K);
    for (int t = K; t < T; ++t) {
      Eigen::VectorXd phi(K);
      for (int k = 0; k < K; ++k) phi(k) = w.z(t - k - 1, i);
      g.noalias() += phi * phi.transpose();
      b += phi * w.z(t, i);
    }
    g.diagonal().array() += o.ridge * (T - K) + 1e-12;
    const Eigen::VectorXd a = g.llt().solve(b);
    for (int k = 0; k < K; ++k) p.A(k + 1)(i, i) = a(k);
  }
  p.observationNoise = Eigen::MatrixXd::Identity(n, n) * std::min(o.initialObservationNoise, o.maxObservationNoise);
  if (w.prior.active && w.prior.startCoefficients.size() > 0) {
    // MAP-EM starts from the penalised regression on the observations (the prior's own fit), with
    // its innovations reduced by the assumed observation noise.
    p.setStackedA(w.prior.startCoefficients.leftCols(n * K));
    p.d = w.prior.startCoefficients.col(n * K);
    Eigen::MatrixXd q = w.prior.startCovariance;
    q.diagonal() = (q.diagonal().array() - p.observationNoise.diagonal().array()).max(0.1 * q.diagonal().array());
    p.setInnovationCovariance(q);
  }
  return p;
}

Result<LearnResult> EmDriver::run(const WorkingSeries& w, ArProcess p, const LearnOptions& o, const EStep& estep,
                                  bool useTolerance, int patience) {
  const int K = p.order();
  const int n = p.dim();
  SufficientStats stats(K, n);
  LearnResult result;
  ArProcess best = p;
  std::vector<double> history;
  double bestLl = -std::numeric_limits<double>::infinity();
  double prevLl = bestLl;
  int stall = 0;
  // Held-out rows in working units, scored after each E-step (see LearnOptions::validation).
  Eigen::MatrixXd zv;
  if (o.validation != nullptr && o.validation->rows() >= K + 1 && o.validation->cols() == n)
    zv = (o.validation->rowwise() - w.mean.transpose()).array().rowwise() / w.stdev.transpose().array();
  const bool validating = zv.rows() > 0 && zv.allFinite();
  const double heldOutCorrection = -static_cast<double>(zv.rows()) * w.stdev.array().log().sum();
  for (int it = 1; it <= o.maxIterations; ++it) {
    if (o.cancel && o.cancel->load()) return fail("learn: cancelled at iteration " + std::to_string(it));
    stats.clear();
    const double ll = estep(p, stats);
    if (!std::isfinite(ll)) {
      if (it == 1) return fail("learn: the initial process gives a non-finite likelihood");
      break;  // keep the best finite parameters
    }
    history.push_back(ll + w.unitsCorrection);
    result.iterations = it;
    Iteration record{it, ll + w.unitsCorrection};
    // The criterion: the training likelihood, or the held-out one when there are held-out rows.
    double score = ll;
    if (validating) {
      AugmentedKalman kalman(p);
      score = kalman.filter(zv);
      if (!std::isfinite(score))
        score = -std::numeric_limits<double>::infinity();
      else
        record.heldOutLogLikelihood = score + heldOutCorrection;
    }
    result.trace.push_back(record);
    if (o.progress) o.progress(record);
    const double margin = validating ? o.heldOutTolerance * static_cast<double>(zv.rows()) : 0.0;
    const bool gain = !std::isfinite(bestLl) || score > bestLl + margin;
    if (score > bestLl) {
      bestLl = score;
      best = p;
      result.bestIteration = it;
    }
    if (gain) {
      stall = 0;
    } else if (++stall >= (o.patience > 0 ? o.patience : patience)) {
      result.converged = true;
      break;
    }
    if (useTolerance && it > 1 && ll >= prevLl && ll - prevLl <= o.tolerance * std::abs(ll)) {
      result.converged = true;
      break;
    }
    prevLl = ll;
    if (it == o.maxIterations) break;
    FLAME_TRY(stats.maximise(o, p, &w.prior));
  }
  result.process = std::move(best);
  result.process.logLikelihoodHistory = std::move(history);
  result.prior = w.prior;
  return result;
}

Result<LearnResult> EmDriver::finish(ArProcess working, const WorkingSeries& w, const Eigen::MatrixXd& series,
                                     const LearnOptions& o, const std::string& method,
                                     const std::vector<std::string>& columns, LearnResult partial) {
  if (o.stabilise)
    working.stabilise(o.maxSpectralRadius);
  else
    working.stabilisation.radiusBefore = working.stabilisation.radiusAfter = working.spectralRadius();
  ArProcess p = working.rescaled(w.mean, w.stdev);
  p.method = method;
  if (static_cast<int>(columns.size()) == p.dim()) p.columns = columns;
  p.keptIteration = partial.bestIteration;
  p.heldOutLogLikelihoodHistory.clear();
  if (o.validation != nullptr)
    for (const auto& it : partial.trace) p.heldOutLogLikelihoodHistory.push_back(it.heldOutLogLikelihood);
  p.regularisation.mode = regularisationName(o.regularisation);
  p.regularisation.coupling = w.prior.coupling;
  p.regularisation.withinGroup = w.prior.withinGroup;
  p.regularisation.covarianceShrinkage = w.prior.covarianceShrinkage;
  p.regularisation.target = w.prior.active ? w.prior.targetName : "parameters";
  p.regularisation.orders = w.prior.orders;
  p.regularisation.orderErrors = w.prior.orderErrors;
  FLAME_TRY(p.validate("learn (" + method + ")"));
  auto ll = p.logLikelihood(series);
  if (!ll) return std::move(ll).takeError();
  partial.finalLogLikelihood = *ll;
  partial.process = std::move(p);
  return partial;
}

}  // namespace flame::learning
