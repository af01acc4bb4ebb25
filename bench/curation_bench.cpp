// Curation benchmark: per-frame analysis time on 1000x1000 frames (the live budget is 3 ms on one core).
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <vector>

#include "bench/BenchSupport.h"
#include "core/curation/FrameAnalyzer.h"
#include "core/curation/Verdict.h"
#include "tests/core/curation/SyntheticFlames.h"

using namespace flame;
using flame::bench::threadCpuMs;

namespace {

template <typename F>
double medianMs(F&& run, int repeats) {
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    const double t0 = threadCpuMs();
    run();
    ms.push_back(threadCpuMs() - t0);
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

int main() {
  cv::setNumThreads(1);  // the budget is for one core
  constexpr int kSize = 1000;
  constexpr int kRepeats = 200;
  test::Scene scene = test::twoPlumes(kSize, kSize);
  for (int i = 0; i < 200; ++i) scene.hotPixels.push_back({(i * 7919) % kSize, (i * 104729) % kSize});
  const capture::Frame frame = test::renderScene(scene, 42);
  const auto region = curation::AnalysisRegion::whole(kSize, kSize);
  const curation::CurationOptions options;

  bool ok = true;
  auto expectTwo = [&](const char* what, const Result<curation::FrameAnalysis>& a) {
    if (!a.ok() || a->plumes != 2 || !a->flamePresent) {
      std::printf("FAIL %s: %s\n", what, a.ok() ? ("plumes " + std::to_string(a->plumes)).c_str() : a.error().c_str());
      ok = false;
    }
  };

  auto plain = curation::FrameAnalyzer::create(options, region);
  cv::Mat level(kSize, kSize, CV_32F, cv::Scalar(scene.bias));
  cv::Mat noise(kSize, kSize, CV_32F, cv::Scalar(scene.noise));
  auto withDark = curation::FrameAnalyzer::create(options, region, noise, level);
  auto signalPath = curation::FrameAnalyzer::create(options, region, noise);
  curation::CurationOptions full = options;
  full.downsample = 1;
  auto fullRes = curation::FrameAnalyzer::create(full, region);
  if (!plain || !withDark || !signalPath || !fullRes) {
    std::printf("FAIL: cannot create the analyzers\n");
    return 1;
  }
  cv::Mat signal;
  frame.image.convertTo(signal, CV_32F);
  signal -= level;

  expectTwo("no dark", plain->analyze(frame));
  expectTwo("dark maps", withDark->analyze(frame));
  expectTwo("signal", signalPath->analyzeSignal(signal, frame.image, 12));
  expectTwo("full resolution", fullRes->analyze(frame));

  const double tPlain = medianMs([&] { (void)plain->analyze(frame); }, kRepeats);
  const double tDark = medianMs([&] { (void)withDark->analyze(frame); }, kRepeats);
  const double tSignal = medianMs([&] { (void)signalPath->analyzeSignal(signal, frame.image, 12); }, kRepeats);
  const double tFull = medianMs([&] { (void)fullRes->analyze(frame); }, kRepeats / 4);
  const double tCopy = medianMs([&] { cv::Mat copy = frame.image.clone(); }, kRepeats);

  std::printf(
      "curation analyze 1000x1000 (one core, thread CPU time): median %.2f ms without dark, %.2f ms with dark maps, "
      "%.2f ms on a dark-subtracted float image, %.2f ms at full resolution (copy of the frame %.2f ms); "
      "live budget 3 ms: %s\n",
      tPlain, tDark, tSignal, tFull, tCopy, std::max(tPlain, tDark) <= 3.0 ? "met" : "NOT met");
  return ok ? 0 : 1;
}
