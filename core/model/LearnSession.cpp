// LearnSession: the held-out split, the learner, the held-out score and the typed hand-over into the model.
#include "core/model/LearnSession.h"

#include <cmath>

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
                                         const std::atomic<bool>* cancel) const {
  FLAME_TRY(request_.check());
  auto learner = learning::makeLearner(request_.method);
  if (!learner) return std::move(learner).takeError();
  learning::LearnOptions options = request_.options;
  const int total = static_cast<int>(series.rows());
  const int test = request_.holdout > 0 ? static_cast<int>(std::lround(request_.holdout * total)) : 0;
  const int train = total - test;
  if (test > 0 && test < options.order + 1)
    return fail("holdout: " + std::to_string(test) + " held-out rows of " + name + " cannot be scored at order " +
                std::to_string(options.order) + " (need ≥ order + 1); hold out more rows or none");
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
  auto out = learn(model.params(), model.paramNames(), name, progress, cancel);
  if (!out) return out;
  model.dynamics() = out->result.process;
  return out;
}

}  // namespace flame::model
