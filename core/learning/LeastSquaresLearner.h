// LeastSquaresLearner: the closed-form baseline — regress each observation on the K before it.
#pragma once

#include "core/learning/Learner.h"

namespace flame::learning {

/// "least-squares": treats the observations as the states (R = 0) and solves [A d] and BBᵀ in
/// closed form, as dynamic textures do. Biased towards weaker dynamics and larger innovations
/// when the observations are noisy; the baseline the EM learners are compared with.
class LeastSquaresLearner final : public Learner {
 public:
  std::string name() const override { return "least-squares"; }
  Result<LearnResult> learn(const Eigen::MatrixXd& series, const LearnOptions& options,
                            const std::vector<std::string>& columns = {}) const override;
};

}  // namespace flame::learning
