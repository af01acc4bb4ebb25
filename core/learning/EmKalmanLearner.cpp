// EmKalmanLearner: EM whose E-step is the exact augmented-state Kalman/RTS smoother.
#include "core/learning/EmKalmanLearner.h"

#include "core/learning/AugmentedKalman.h"
#include "core/learning/EmDriver.h"

namespace flame::learning {

Result<LearnResult> EmKalmanLearner::learn(const Eigen::MatrixXd& series, const LearnOptions& requested,
                                           const std::vector<std::string>& columns) const {
  auto w = EmDriver::prepare(series, requested, columns);
  if (!w) return std::move(w).takeError();
  const LearnOptions& options = w->options;  // the order chosen, when it was to be
  const Eigen::MatrixXd& z = w->z;
  auto estep = [&z](const ArProcess& p, SufficientStats& stats) { return AugmentedKalman(p).smooth(z, stats); };
  auto run = EmDriver::run(*w, EmDriver::initialProcess(*w, options), options, estep, true, kEmPatience);
  if (!run) return std::move(run).takeError();
  ArProcess working = run->process;
  return EmDriver::finish(std::move(working), *w, series, options, name(), columns, std::move(*run));
}

}  // namespace flame::learning
