// Auto exposure's cost: measuring a frame's robust peak (AutoExposure::measure) at 128x128 and 1000x1000, one core,
// beside the time a plain pass over the pixels takes and the frame period it must keep up with.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "bench/BenchSupport.h"
#include "capture/AutoExposure.h"

using namespace flame;
using flame::bench::threadCpuMs;

namespace {

template <typename Fn>
double medianCpuMs(Fn&& fn, int repeats) {
  std::vector<double> cpu;
  for (int i = 0; i < repeats; ++i) {
    const double c0 = threadCpuMs();
    fn();
    cpu.push_back(threadCpuMs() - c0);
  }
  std::nth_element(cpu.begin(), cpu.begin() + cpu.size() / 2, cpu.end());
  return cpu[cpu.size() / 2];
}

// A flame-like frame: a smooth bright core over a noisy background, isolated hot pixels on the background.
capture::Frame flameFrame(int w, int h, double peakDn, int hot, std::mt19937& rng) {
  capture::Frame f;
  f.info.bitDepth = 12;
  f.image.create(h, w, CV_16UC1);
  std::normal_distribution<double> noise(100.0, 3.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = (x - w * 0.5) / (w * 0.08), dy = (y - h * 0.6) / (h * 0.2);
      const double v = noise(rng) + peakDn * std::exp(-0.5 * (dx * dx + dy * dy));
      f.image.at<uint16_t>(y, x) = static_cast<uint16_t>(std::clamp(v, 0.0, 4095.0));
    }
  // On the background: a hot pixel on the bright core cannot be told from the flame without the
  // dark's mask (it has bright neighbours).
  std::uniform_int_distribution<int> px(0, w - 1), py(0, h - 1);
  for (int i = 0; i < hot;) {
    const int x = px(rng), y = py(rng);
    if (f.image.at<uint16_t>(y, x) > 200) continue;
    // Alone: two side by side read as a bright spot, which only the dark's mask can call hot.
    if (x < 1 || y < 1 || x + 1 >= w || y + 1 >= h) continue;
    if (std::max({f.image.at<uint16_t>(y, x - 1), f.image.at<uint16_t>(y, x + 1), f.image.at<uint16_t>(y - 1, x),
                  f.image.at<uint16_t>(y + 1, x)}) > 200)
      continue;
    f.image.at<uint16_t>(y, x) = 4095;
    ++i;
  }
  return f;
}

}  // namespace

int main() {
  std::mt19937 rng(7);
  int failures = 0;
  for (const int size : {128, 1000}) {
    const int hot = size * size / 1000;  // 0.1 % isolated hot pixels, no mask
    const capture::Frame f = flameFrame(size, size, 3000.0, hot, rng);
    // Check first: the hot pixels are not the peak, nothing is saturated, the peak is the core's.
    const capture::PeakMeasure m = capture::AutoExposure::measure(f, {}, 1);
    if (m.saturated != 0 || m.peak > 3200.0 / 4095.0 || m.peak < 2900.0 / 4095.0) {
      std::fprintf(stderr, "auto exposure measure %dx%d: peak %.4f, %llu saturated: wrong\n", size, size, m.peak,
                   static_cast<unsigned long long>(m.saturated));
      ++failures;
    }
    const int repeats = size > 500 ? 60 : 400;
    const double measureMs = medianCpuMs([&] { (void)capture::AutoExposure::measure(f, {}, 1); }, repeats);
    const double sumMs = medianCpuMs([&] { (void)cv::sum(f.image); }, repeats);
    std::printf(
        "auto exposure measure %dx%d (%d hot pixels): median %.3f ms on one core; a plain pass (cv::sum) %.3f ms, "
        "ratio %.1f; frame period at 40 fps 25 ms, at 100 fps 10 ms: %s\n",
        size, size, hot, measureMs, sumMs, measureMs / std::max(sumMs, 1e-6),
        measureMs < 10.0 ? "keeps up at 100 fps" : "does NOT keep up at 100 fps");
  }
  return failures == 0 ? 0 : 1;
}
