// EmKalmanLearner: exact EM for the noisy ARP — Kalman filter + RTS smoother E-step, ML M-step.
#pragma once

#include "core/learning/Learner.h"

namespace flame::learning {

/// "em-kalman": the linear-Gaussian model allows the E-step exactly (AugmentedKalman), so the
/// likelihood never decreases from one iteration to the next (up to rounding). Initialised as §4.2;
/// stops when the relative increase falls below `tolerance`, after `patience` (kEmPatience, 3)
/// non-increases, or at
/// maxIterations.
class EmKalmanLearner final : public Learner {
 public:
  std::string name() const override { return "em-kalman"; }
  Result<LearnResult> learn(const Eigen::MatrixXd& series, const LearnOptions& options,
                            const std::vector<std::string>& columns = {}) const override;
};

}  // namespace flame::learning
