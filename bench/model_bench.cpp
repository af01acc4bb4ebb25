// model_bench: fit time (100 frames of 1000x1000, 2 threads, with and without refinement), render time per 1000x1000
// frame against a plain copy, peak RSS fitting 1000 streamed frames.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "bench/BenchSupport.h"
#include "core/model/FlameModel.h"
#include "core/model/FrameStream.h"
#include "core/model/Quality.h"
#include "tests/core/model/SyntheticFlame.h"

using namespace flame::model;
using Clock = std::chrono::steady_clock;

namespace {

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// CPU time of this thread / process: on a shared, loaded machine wall time mostly measures the
// other processes, so both are printed.
double cpuMs(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

double peakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // Linux reports KiB
}

// A recording on disk stand-in: every read hands out a freshly allocated copy of one of a few
// distinct frames, so the fit cannot keep frames alive by accident and memory shows streaming.
class CyclingStream : public FrameStream {
 public:
  CyclingStream(std::vector<cv::Mat> distinct, std::size_t n) : distinct_(std::move(distinct)), n_(n) {}
  std::size_t size() const override { return n_; }
  int width() const override { return distinct_[0].cols; }
  int height() const override { return distinct_[0].rows; }
  int bitDepth() const override { return 12; }
  std::string name() const override { return "cycling"; }
  flame::Status read(std::size_t index, flame::capture::Frame& out) override {
    out.image = distinct_[index % distinct_.size()].clone();
    out.info = {};
    out.info.frameId = index;
    return {};
  }

 private:
  std::vector<cv::Mat> distinct_;
  std::size_t n_;
};

using flame::bench::median;

}  // namespace

int main() {
  flame::test::SyntheticFlame gen;
  gen.width = 1000;
  gen.height = 1000;
  int failures = 0;

  // 1. Peak memory fitting 1000 frames of 1000x1000 (first, so the other cases do not raise the peak).
  {
    const double before = peakRssMiB();
    CyclingStream stream(gen.frames(0, 16), 1000);
    const auto t0 = Clock::now();
    auto model = FlameModel::fit(stream, ModelOptions{});
    const double t = ms(Clock::now() - t0);
    if (!model) {
      std::printf("fit 1000 frames failed: %s\n", model.error().c_str());
      return 1;
    }
    const double peak = peakRssMiB();
    std::printf(
        "fit 1000 frames of 1000x1000 (streamed): peak RSS %.0f MiB (before %.0f MiB), %.1f s; limit 1024 MiB\n", peak,
        before, t / 1000.0);
    if (peak > 1024.0) ++failures;
  }

  // 2. Fit 100 frames of 1000x1000 on 2 threads.
  const auto frames = gen.frames(0, 100);
  MatFrameStream stream(frames, 12, "synthetic-1000");
  std::vector<double> fitMs, fitCpuMs;
  FlameModel model;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = Clock::now();
    const double c0 = cpuMs(CLOCK_PROCESS_CPUTIME_ID);
    auto m = FlameModel::fit(stream, ModelOptions{});
    fitMs.push_back(ms(Clock::now() - t0));
    fitCpuMs.push_back(cpuMs(CLOCK_PROCESS_CPUTIME_ID) - c0);
    if (!m) {
      std::printf("fit failed: %s\n", m.error().c_str());
      return 1;
    }
    model = std::move(*m);
  }
  const double fitMedian = median(fitMs);
  std::printf(
      "fit 100 frames of 1000x1000, 2 threads: median %.0f ms wall (best %.0f ms), %.0f ms CPU over both "
      "threads; limit 1500 ms wall; load average %.1f\n",
      fitMedian, *std::min_element(fitMs.begin(), fitMs.end()), median(fitCpuMs), [] {
        double l[1] = {0};
        return getloadavg(l, 1) == 1 ? l[0] : -1.0;
      }());
  if (fitMedian > 1500.0) ++failures;
  {
    // The paper's fit (shape from the moments, no refinement), for the cost of the refinement.
    ModelOptions paper;
    paper.refine = 0;
    std::vector<double> paperMs;
    for (int rep = 0; rep < 3; ++rep) {
      const auto t0 = Clock::now();
      auto m = FlameModel::fit(stream, paper);
      paperMs.push_back(ms(Clock::now() - t0));
      if (!m) {
        std::printf("fit (--refine 0) failed: %s\n", m.error().c_str());
        return 1;
      }
    }
    std::printf("  of which refinement: the same fit with --refine 0 takes %.0f ms wall\n", median(paperMs));
  }

  // 3. Render one 1000x1000 frame from x on one core, next to a plain copy of the same frame.
  cv::Mat out(model.height(), model.width(), CV_16U), copy;
  std::vector<double> renderMs, copyMs, renderCpuMs;
  for (int rep = 0; rep < 200; ++rep) {
    const Eigen::VectorXd x = model.params().row(rep % 100).transpose();
    auto t0 = Clock::now();
    const double c0 = cpuMs(CLOCK_THREAD_CPUTIME_ID);
    model.render(x, out);
    renderCpuMs.push_back(cpuMs(CLOCK_THREAD_CPUTIME_ID) - c0);
    renderMs.push_back(ms(Clock::now() - t0));
    t0 = Clock::now();
    frames[rep % 100].copyTo(copy);
    copyMs.push_back(ms(Clock::now() - t0));
  }
  const double r = median(renderMs), c = median(copyMs);
  std::printf("render 1000x1000: median %.2f ms wall, %.2f ms CPU (copy %.3f ms, ratio %.1f); limit 5 ms\n", r,
              median(renderCpuMs), c, r / c);
  if (r > 5.0) ++failures;

  // The output is checked too: the rendering must reproduce the frame it was fitted on.
  cv::Mat f32, o32;
  frames[10].convertTo(f32, CV_32F);
  o32 = model.render(Eigen::VectorXd(model.params().row(10).transpose()));
  const FrameQuality q = measureQuality(f32, o32, 12);
  std::printf("reconstruction of frame 10: flame-region PSNR %.1f dB, NCC %.4f\n", q.psnrFlame, q.ncc);
  if (q.psnrFlame < 30.0) ++failures;

  if (failures) std::printf("model_bench: %d figure(s) over their limit\n", failures);
  return failures ? 1 : 0;
}
