// Synthesizer: the sampling loop of §4.3 and the render of each state.
#include "core/synthesis/Synthesizer.h"

#include <chrono>
#include <thread>

namespace flame::synthesis {

Result<learning::ArProcess> processOf(const model::FlameModel& model, const std::string& modelPath) {
  if (!model.dynamics()) return fail(modelPath + ": the model has no learned dynamics (learn them first)");
  return *model.dynamics();
}

Status Synthesizer::check(const model::FlameModel& model, const learning::ArProcess& process) {
  if (process.dim() != model.paramCount())
    return fail("the process has " + std::to_string(process.dim()) + " dimensions but the model " +
                std::to_string(model.paramCount()) + " parameters");
  FLAME_TRY(process.validate("process"));
  if (!process.isStable())
    return fail("the process is unstable (spectral radius " + std::to_string(process.spectralRadius()) +
                "); learn it again, which stabilises it");
  return {};
}

Synthesizer::Synthesizer(const model::FlameModel& model, const learning::ArProcess& process, uint64_t seed, int burnIn)
    // The innovation scale that reproduces the training variance (ArProcess::forSynthesis, docs/learning.md).
    : model_(model), process_(process.forSynthesis()), rng_(seed) {
  const int n = process_.dim(), k = process_.order();
  Eigen::VectorXd start = process_.stationaryMean();
  if (!start.allFinite()) start = process_.mean;
  history_.assign(static_cast<size_t>(k), start);
  x_ = start;
  noise_.resize(n);
  manipulated_.resize(n);
  for (int i = 0; i < burnIn; ++i) step();
  produced_ = 0;
}

void Synthesizer::setManipulation(const Manipulation& m) {
  std::lock_guard lock(manipMutex_);
  manip_ = m;
}

Manipulation Synthesizer::manipulation() const {
  std::lock_guard lock(manipMutex_);
  return manip_;
}

const Eigen::VectorXd& Synthesizer::step() {
  const int k = process_.order();
  for (int i = 0; i < noise_.size(); ++i) noise_[i] = rng_.normal();
  x_.noalias() = process_.B * noise_;
  x_ += process_.d;
  // history_[(head_ + j) % K] holds x_{t−1−j}.
  for (int j = 0; j < k; ++j)
    x_.noalias() += process_.A(j + 1) * history_[(head_ + static_cast<size_t>(j)) % static_cast<size_t>(k)];
  head_ = (head_ + static_cast<size_t>(k) - 1) % static_cast<size_t>(k);
  history_[head_] = x_;
  return x_;
}

Status Synthesizer::next(cv::Mat& out, Eigen::VectorXd* params) {
  step();
  if (!x_.allFinite()) return fail("synthesis: the sampled state is not finite at frame " + std::to_string(produced_));
  const Manipulation m = manipulation();
  manipulated_ = x_;
  m.apply(manipulated_, model_.options());
  if (m.intensityScale == 1.0) {
    if (out.type() != CV_32FC1 && out.type() != CV_16UC1) out.create(model_.height(), model_.width(), CV_16UC1);
    model_.render(manipulated_, out);
  } else {
    scratch_.create(model_.height(), model_.width(), CV_32FC1);
    model_.render(manipulated_, scratch_);
    if (out.type() == CV_32FC1) {
      scratch_.convertTo(out, CV_32F, m.intensityScale);
    } else {
      scratch_.convertTo(out, CV_16U, m.intensityScale);
      cv::min(out, (1 << model_.bitDepth()) - 1, out);
    }
  }
  if (params) *params = manipulated_;
  ++produced_;
  return {};
}

Status Synthesizer::run(uint64_t frames, double fps, const Sink& sink, const std::atomic<bool>* cancel) {
  using Clock = std::chrono::steady_clock;
  cv::Mat frame(model_.height(), model_.width(), CV_16UC1);
  Eigen::VectorXd x;
  const auto t0 = Clock::now();
  for (uint64_t i = 0; frames == 0 || i < frames; ++i) {
    if (cancel && cancel->load()) break;
    FLAME_TRY(next(frame, &x));
    if (fps > 0)
      std::this_thread::sleep_until(
          t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(i / fps)));
    FLAME_TRY(sink(frame, x, i));
  }
  return {};
}

}  // namespace flame::synthesis
