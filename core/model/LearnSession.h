// LearnSession: the learn step flamectl learn and the studio's Fit & learn page both run — hold rows out, learn, score
// them, store the process in the model.
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "capture/Result.h"
#include "core/learning/Learner.h"
#include "core/model/FlameModel.h"

namespace flame::model {

struct LearnRequest {
  /// What flamectl learn and the studio learn with unless told otherwise (issue #14): LearnOptions' own, with the
  /// order K chosen among 2, 3 and 4 by the prior's cross-validation and the light target (which needs a model:
  /// learning a bare series, the per-parameter processes alone). At K = 2 and the parameters' target the steady
  /// fixture's synthesized spectra stood 0.20 from the input's and the gusty one's flicker 79 % off
  /// (docs/learning.md); with these, every goal is met.
  static learning::LearnOptions defaultOptions();

  std::string method = "em-kalman";                   ///< a learning::learnerNames() entry
  learning::LearnOptions options = defaultOptions();  ///< progress and cancel are set by the session
  /// Fraction of rows at the end kept out of learning: EM keeps the iteration that predicts them
  /// best, and they are scored afterwards. 0: none. In [0, 0.9).
  double holdout = 0.2;

  /// Messages name the field ("holdout: ...", the learners' own for their options).
  Status check() const;
};

/// How well the process predicts the held-out rows.
struct HeldOutScore {
  int rows = 0;
  double rmse = 0.0;            ///< one-step prediction error, series units, over all cells
  double normalisedRmse = 0.0;  ///< each column divided by the process's stdev
  double logLikelihood = 0.0;   ///< exact, series units
};

/// One point of the likelihood curve the studio draws (and flamectl prints).
struct LearnPoint {
  int iteration = 0;              ///< 1-based
  double training = 0.0;          ///< log-likelihood of the training rows entering it
  std::optional<double> heldOut;  ///< of the held-out rows, when the learner reports it
};

struct LearnOutcome {
  learning::LearnResult result;  ///< the process (series units) and how EM got there
  int trainingRows = 0;
  int heldOutRows = 0;
  std::optional<HeldOutScore> heldOut;
  std::vector<LearnPoint> curve;  ///< one point per iteration, as reported
};

/// Called after each iteration on the learning thread, with the curve so far.
using LearnCallback = std::function<void(const LearnPoint&)>;

/// COLMAP's controller for learning. flamectl runs it in its thread; the studio on a worker,
/// drawing the curve from the callback. Cancel stops at the next iteration ("cancelled").
class LearnSession {
 public:
  explicit LearnSession(LearnRequest request) : request_(std::move(request)) {}

  /// Learns from `series` (T × n); `name` names the series in messages. `lightGradient` (empty, or one value per
  /// column): ∂(total light)/∂x_i, for the prior's light target (LearnOptions::lightGradient).
  Result<LearnOutcome> learn(const Eigen::MatrixXd& series, const std::vector<std::string>& columns,
                             const std::string& name, const LearnCallback& progress = {},
                             const std::atomic<bool>* cancel = nullptr,
                             const Eigen::VectorXd& lightGradient = {}) const;
  /// Learns the dynamics of a model's parameters and stores the process in model.dynamics()
  /// (save it with ModelFile::save). `name` names the model in messages. With the light target (the default)
  /// the light gradient is the model renderer's (central differences at training rows).
  Result<LearnOutcome> learn(FlameModel& model, const std::string& name, const LearnCallback& progress = {},
                             const std::atomic<bool>* cancel = nullptr) const;

  /// One-step prediction error and exact likelihood of rows the process never saw.
  static Result<HeldOutScore> score(const learning::ArProcess& process, const Eigen::MatrixXd& rows);

  const LearnRequest& request() const { return request_; }

 private:
  LearnRequest request_;
};

}  // namespace flame::model
