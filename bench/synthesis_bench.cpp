// Synthesis speed: sample + render frames/s at 1000×1000 and 256×256 on one core (next to a plain frame copy), MP4
// export time, and a 10^6-frame stability run.
//
// usage: synthesis_bench [--frames N] [--long STEPS] [--no-export]
// Each size: a model is fitted to a synthetic teardrop flame and its dynamics learned by least
// squares, then N frames are synthesized and rendered to 16-bit; the median per-frame time is
// printed with the median time of cv::Mat::copyTo of a frame of the same size, and their ratio.
// Goals: ≥ 200 frames/s at 1000×1000, ≥ 1000 frames/s at 256×256, MP4 of 400 frames at
// 1000×1000 ≤ 10 s, 10^6 steps without NaN or divergence.
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "bench/BenchSupport.h"
#include "core/learning/Learner.h"
#include "core/model/FlameModel.h"
#include "core/model/FrameStream.h"
#include "core/synthesis/FrameOutput.h"
#include "core/synthesis/Synthesizer.h"
#include "tests/core/model/SyntheticFlame.h"

using namespace flame;
using Clock = std::chrono::steady_clock;

namespace {

using flame::bench::median;

struct Learned {
  model::FlameModel model;
  learning::ArProcess process;
};

Learned learn(int w, int h) {
  test::SyntheticFlame flame;  // the model tests' procedural flame, at this size
  flame.width = w;
  flame.height = h;
  model::MatFrameStream stream(flame.frames(0, 100), 12, "teardrop");
  auto m = model::FlameModel::fit(stream, model::ModelOptions{});
  if (!m) {
    std::fprintf(stderr, "fit failed: %s\n", m.error().c_str());
    std::exit(1);
  }
  auto r = (*learning::makeLearner("least-squares"))->learn(m->params(), learning::LearnOptions{});
  if (!r) {
    std::fprintf(stderr, "learn failed: %s\n", r.error().c_str());
    std::exit(1);
  }
  m->source().fps = 40;
  return {std::move(m).value(), r->process};
}

bool speed(int w, int h, int frames, double goalFps) {
  Learned l = learn(w, h);
  synthesis::Synthesizer s(l.model, l.process, 1);
  cv::Mat out(h, w, CV_16UC1), src(h, w, CV_16UC1, cv::Scalar(100)), dst(h, w, CV_16UC1);
  std::vector<double> synthMs, copyMs;
  double checksum = 0;
  for (int i = 0; i < frames; ++i) {
    auto t0 = Clock::now();
    if (!s.next(out).ok()) return false;
    auto t1 = Clock::now();
    src.copyTo(dst);
    auto t2 = Clock::now();
    synthMs.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    copyMs.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    checksum += out.at<uint16_t>(h / 2, w / 2);
  }
  const double ms = median(synthMs), copy = median(copyMs);
  std::printf(
      "synthesis+render %dx%d: median %.3f ms/frame = %.0f frames/s (goal >= %.0f); plain copy %.3f ms; ratio %.1f; "
      "mean centre value %.0f\n",
      w, h, ms, 1000.0 / ms, goalFps, copy, ms / copy, checksum / frames);
  return 1000.0 / ms >= goalFps && checksum > 0;
}

bool exportMp4() {
  Learned l = learn(1000, 1000);
  auto cm = synthesis::Colormap::named("flame");
  synthesis::OutputOptions oo;
  oo.width = 1000;
  oo.height = 1000;
  oo.fps = 40;
  oo.overwrite = true;
  std::filesystem::create_directories("build/bench-tmp");
  synthesis::FrameOutput out;
  synthesis::Synthesizer s(l.model, l.process, 2);
  auto t0 = Clock::now();
  if (!out.open("build/bench-tmp/synth.mp4", oo, *cm).ok()) return false;
  cv::Mat f(1000, 1000, CV_16UC1);
  for (int i = 0; i < 400; ++i)
    if (!s.next(f).ok() || !out.write(f).ok()) return false;
  Status st = out.close();
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("MP4 export of 400 frames 1000x1000: %.2f s (goal <= 10 s)%s\n", secs,
              st ? "" : (" FAILED: " + st.error()).c_str());
  return st.ok() && secs <= 10.0;
}

bool longRun(long steps) {
  Learned l = learn(256, 256);
  synthesis::Synthesizer s(l.model, l.process, 9);
  Eigen::VectorXd lo = l.model.params().colwise().minCoeff(), hi = l.model.params().colwise().maxCoeff();
  double worst = 0;
  cv::Mat f(256, 256, CV_16UC1);
  auto t0 = Clock::now();
  for (long i = 0; i < steps; ++i) {
    const Eigen::VectorXd& x = s.step();
    if (!x.allFinite()) {
      std::printf("long run: NaN at step %ld\n", i);
      return false;
    }
    for (int k = 0; k < x.size(); ++k)
      worst = std::max(worst, std::max(x[k] - hi[k], lo[k] - x[k]) / std::max(hi[k] - lo[k], 1e-9));
    if (i % 100000 == 0 && !s.next(f).ok()) return false;
  }
  std::printf(
      "long run: %ld steps in %.1f s, finite throughout, furthest excursion beyond the fitted range %.2f ranges\n",
      steps, std::chrono::duration<double>(Clock::now() - t0).count(), worst);
  return worst < 10;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 300;
  long steps = 1000000;
  bool doExport = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--long") && i + 1 < argc)
      steps = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-export"))
      doExport = false;
  }
  cv::setNumThreads(1);  // one core, as the goals say
  bool ok = speed(1000, 1000, frames, 200);
  ok = speed(256, 256, frames * 3, 1000) && ok;
  if (doExport) ok = exportMp4() && ok;
  ok = longRun(steps) && ok;
  return ok ? 0 : 2;
}
