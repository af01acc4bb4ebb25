// Synthesizer: samples the learned process and renders each state through the flame model — new flames of any length.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "capture/Result.h"
#include "core/learning/ArProcess.h"
#include "core/learning/GaussianRng.h"
#include "core/model/FlameModel.h"
#include "core/synthesis/Manipulation.h"

namespace flame::synthesis {

/// The dynamics learned for a model (LearnSession); an error naming the model when it has none.
Result<learning::ArProcess> processOf(const model::FlameModel& model, const std::string& modelPath);

/// Draws x_t = Σ A_k x_{t−k} + d + B w_t from a seeded generator (the same seed gives the same
/// flame), applies the current Manipulation and renders. The state starts at the process's
/// stationary mean and is run `burnIn` steps before the first frame. Sampling allocates nothing per
/// frame. Threading: one thread calls step()/next()/run(); setManipulation() may be called from any
/// thread and takes effect at the next frame.
class Synthesizer {
 public:
  Synthesizer(const model::FlameModel& model, const learning::ArProcess& process, uint64_t seed, int burnIn = 100);

  /// Checks that the process fits the model (dimension, finite, stable).
  static Status check(const model::FlameModel& model, const learning::ArProcess& process);

  void setManipulation(const Manipulation& m);
  Manipulation manipulation() const;

  /// Advances the process one step; returns x_t before manipulation.
  const Eigen::VectorXd& step();
  /// Advances one step and renders the manipulated state into `out` (CV_16UC1 at the model's bit
  /// depth, or CV_32FC1 when `out` has that type). `params` receives the manipulated x. Fails if
  /// the state is no longer finite (never for a stable process; guarded all the same).
  Status next(cv::Mat& out, Eigen::VectorXd* params = nullptr);

  /// Renders `frames` frames (0: until cancelled) into `sink`, paced at `fps` when > 0 (else as fast
  /// as possible). The sink's error stops the run and is returned.
  using Sink = std::function<Status(const cv::Mat& frame, const Eigen::VectorXd& x, uint64_t index)>;
  Status run(uint64_t frames, double fps, const Sink& sink, const std::atomic<bool>* cancel = nullptr);

  uint64_t produced() const { return produced_; }
  const model::FlameModel& model() const { return model_; }
  const learning::ArProcess& process() const { return process_; }

 private:
  const model::FlameModel& model_;
  learning::ArProcess process_;
  learning::GaussianRng rng_;
  std::vector<Eigen::VectorXd> history_;  // x_{t−1} … x_{t−K}, ring by index
  size_t head_ = 0;
  Eigen::VectorXd x_, noise_, manipulated_;
  cv::Mat scratch_;
  mutable std::mutex manipMutex_;
  Manipulation manip_;
  uint64_t produced_ = 0;
};

}  // namespace flame::synthesis
