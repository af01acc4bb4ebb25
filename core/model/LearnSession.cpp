// LearnSession: the held-out split, the learner, the held-out score and the typed hand-over into the model.
#include "core/model/LearnSession.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

namespace flame::model {

namespace {

/// The held-out log-likelihood of an iteration, when the learner's Iteration carries one (a field
/// `heldOutLogLikelihood`, finite when computed); the chart then draws the second curve.
template <typename It>
std::optional<double> heldOutOf(const It& it) {
  if constexpr (requires { it.heldOutLogLikelihood; }) {
    const double v = static_cast<double>(it.heldOutLogLikelihood);
    if (std::isfinite(v)) return v;
  }
  return std::nullopt;
}

}  // namespace

learning::LearnOptions LearnRequest::defaultOptions() {
  learning::LearnOptions o;
  o.orderChoices = {2, 3, 4};
  o.target = learning::PriorTarget::Light;
  return o;
}

Status LearnRequest::check() const {
  if (!(holdout >= 0.0 && holdout < 0.9)) return fail("holdout: must be in [0, 0.9)");
  FLAME_TRY(options.check());
  auto learner = learning::makeLearner(method);
  if (!learner) return Error{learner.error()};
  return {};
}

Result<HeldOutScore> LearnSession::score(const learning::ArProcess& p, const Eigen::MatrixXd& test) {
  HeldOutScore h;
  h.rows = static_cast<int>(test.rows());
  auto pred = p.predict(test);
  if (!pred) return std::move(pred).takeError();
  const int k = p.order();
  const Eigen::MatrixXd err = test.bottomRows(h.rows - k) - pred->bottomRows(h.rows - k);
  h.rmse = std::sqrt(err.array().square().mean());
  h.normalisedRmse = std::sqrt((err.array().rowwise() / p.stdev.transpose().array()).square().mean());
  auto ll = p.logLikelihood(test);
  if (!ll) return std::move(ll).takeError();
  h.logLikelihood = *ll;
  return h;
}

Result<LearnOutcome> LearnSession::learn(const Eigen::MatrixXd& series, const std::vector<std::string>& columns,
                                         const std::string& name, const LearnCallback& progress,
                                         const std::atomic<bool>* cancel, const Eigen::VectorXd& lightGradient) const {
  FLAME_TRY(request_.check());
  auto learner = learning::makeLearner(request_.method);
  if (!learner) return std::move(learner).takeError();
  learning::LearnOptions options = request_.options;
  const int total = static_cast<int>(series.rows());
  const int test = request_.holdout > 0 ? static_cast<int>(std::lround(request_.holdout * total)) : 0;
  const int train = total - test;
  const int order = options.orderChoices.empty() || options.regularisation == learning::Regularisation::None
                        ? options.order
                        : *std::max_element(options.orderChoices.begin(), options.orderChoices.end());
  if (test > 0 && test < order + 1)
    return fail("holdout: " + std::to_string(test) + " held-out rows of " + name + " cannot be scored at order " +
                std::to_string(order) + " (need ≥ order + 1); hold out more rows or none");
  if (lightGradient.size() > 0) options.lightGradient = lightGradient;
  const Eigen::MatrixXd trainRows = series.topRows(train);
  const Eigen::MatrixXd heldOutRows = series.bottomRows(test);
  if (test > 0) options.validation = &heldOutRows;  // EM keeps the iteration that predicts them best
  LearnOutcome out;
  out.trainingRows = train;
  out.heldOutRows = test;
  options.cancel = cancel;
  options.progress = [&out, &progress](const learning::Iteration& it) {
    LearnPoint p{it.index, it.logLikelihood, heldOutOf(it)};
    out.curve.push_back(p);
    if (progress) progress(p);
  };
  auto result = (*learner)->learn(trainRows, options, columns);
  if (!result) return fail(name + ": " + result.error());
  out.result = std::move(*result);
  // The held-out rows only choose EM's iteration and score it: they are frames of the same flame,
  // and synthesis reproduces the spread of all of them (in a 100-frame selection the last 20 may
  // vary twice as much as the first 80).
  if (total >= 2) {
    const Eigen::RowVectorXd mean = series.colwise().mean();
    const Eigen::VectorXd sd =
        ((series.rowwise() - mean).array().square().colwise().sum() / (total - 1)).sqrt().transpose();
    if ((sd.array() > 0.0).all() && sd.allFinite()) out.result.process.spread = sd;
  }
  if (test > 0) {
    auto h = score(out.result.process, heldOutRows);
    if (!h) return fail(name + ": held-out rows: " + h.error());
    out.heldOut = *h;
  }
  return out;
}

Result<LearnOutcome> LearnSession::learn(FlameModel& model, const std::string& name, const LearnCallback& progress,
                                         const std::atomic<bool>* cancel) const {
  // How the total light the model renders changes with each parameter: the prior's light target keeps the
  // combination that carries it (docs/learning.md, "The light's own process"). Central differences of ±¼ std at up
  // to 8 training rows, averaged: the renderer's own sensitivity, not a regression on the fitted rows (whose
  // parameters are collinear).
  Eigen::VectorXd gradient;
  const Eigen::MatrixXd& x = model.params();
  const Eigen::Index rows = x.rows(), n = x.cols();
  const Eigen::Index train =
      rows - (request_.holdout > 0 ? static_cast<Eigen::Index>(std::lround(request_.holdout * rows)) : 0);
  if (request_.options.target == learning::PriorTarget::Light &&
      request_.options.regularisation != learning::Regularisation::None && train >= 2 && n > 0) {
    const Eigen::RowVectorXd mean = x.topRows(train).colwise().mean();
    const Eigen::VectorXd sd =
        ((x.topRows(train).rowwise() - mean).array().square().colwise().sum() / (train - 1)).sqrt().transpose();
    const int points = static_cast<int>(std::min<Eigen::Index>(8, train));
    gradient = Eigen::VectorXd::Zero(n);
    for (int k = 0; k < points; ++k) {
      if (cancel && cancel->load()) return fail(name + ": cancelled");
      const Eigen::VectorXd at = x.row(points > 1 ? k * (train - 1) / (points - 1) : 0).transpose();
      for (Eigen::Index i = 0; i < n; ++i) {
        const double h = 0.25 * sd(i);
        if (!(h > 0)) continue;
        Eigen::VectorXd up = at, down = at;
        up(i) += h;
        down(i) -= h;
        gradient(i) += (cv::sum(model.render(up))[0] - cv::sum(model.render(down))[0]) / (2 * h * points);
      }
    }
    if (!gradient.allFinite()) gradient.resize(0);
  }
  auto out = learn(model.params(), model.paramNames(), name, progress, cancel, gradient);
  if (!out) return out;
  model.dynamics() = out->result.process;
  return out;
}

}  // namespace flame::model
