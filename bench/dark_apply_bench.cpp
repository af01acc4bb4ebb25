// Dark subtraction speed: a 1000x1000 12-bit frame through DarkCorrector (float and 16-bit), one core.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "bench/BenchSupport.h"
#include "calibration/DarkCorrector.h"

using namespace flame;
using flame::bench::threadCpuMs;

namespace {

struct Timing {
  double cpuMs;   // median thread CPU time: the cost on one core, whatever else the machine runs
  double wallMs;  // median wall-clock time
};

template <typename Fn>
Timing median(Fn&& fn, int repeats) {
  std::vector<double> cpu, wall;
  for (int i = 0; i < repeats; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    double c0 = threadCpuMs();
    fn();
    cpu.push_back(threadCpuMs() - c0);
    wall.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(cpu.begin(), cpu.begin() + cpu.size() / 2, cpu.end());
  std::nth_element(wall.begin(), wall.begin() + wall.size() / 2, wall.end());
  return {cpu[cpu.size() / 2], wall[wall.size() / 2]};
}

}  // namespace

int main() {
  cv::setNumThreads(1);  // the figure is for one core; the corrector itself never spawns threads
  const int w = 1000, h = 1000;
  std::mt19937 rng(1);
  std::normal_distribution<float> fpn(100.0f, 8.0f);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  calibration::MasterDark dark;
  dark.header.width = w;
  dark.header.height = h;
  dark.header.exposureUs = 10000.0;
  dark.header.frameCount = 32;
  dark.level.create(h, w, CV_32FC1);
  dark.noise = cv::Mat(h, w, CV_32FC1, cv::Scalar(2.5f));
  dark.hotMask = cv::Mat::zeros(h, w, CV_8UC1);
  int hot = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      dark.level.at<float>(y, x) = fpn(rng);
      if (u(rng) < 1e-3f) {  // 0.1 % hot pixels, about 1000
        dark.level.at<float>(y, x) = 900.0f;
        dark.hotMask.at<uint8_t>(y, x) = calibration::kHotPixel;
        ++hot;
      }
    }
  dark.header.hotPixelCount = hot;
  if (Status s = dark.validate("bench dark"); !s) {
    std::fprintf(stderr, "%s\n", s.error().c_str());
    return 1;
  }
  calibration::DarkCorrector corrector(dark);

  capture::Frame frame;
  frame.info.exposureUs = 10000.0;
  frame.image.create(h, w, CV_16UC1);
  std::normal_distribution<float> signal(400.0f, 300.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      frame.image.at<uint16_t>(y, x) = static_cast<uint16_t>(std::clamp(signal(rng), 0.0f, 4095.0f));

  cv::Mat out;
  if (Status s = corrector.apply(frame, out); !s) {
    std::fprintf(stderr, "%s\n", s.error().c_str());
    return 1;
  }
  // Check the output against a direct computation before timing it.
  int wrong = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (dark.hotMask.at<uint8_t>(y, x)) continue;
      float want = std::max(0.0f, frame.image.at<uint16_t>(y, x) - dark.level.at<float>(y, x));
      if (out.at<float>(y, x) != want) ++wrong;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (dark.hotMask.at<uint8_t>(y, x) && out.at<float>(y, x) > 4095.0f) ++wrong;
  if (wrong) {
    std::fprintf(stderr, "dark apply: %d wrong pixels\n", wrong);
    return 1;
  }

  const int repeats = 200;
  Timing applyT = median([&] { (void)corrector.apply(frame, out); }, repeats);
  capture::Frame copy = frame;
  copy.image = frame.image.clone();
  // The in-place variant overwrites its input, so each run starts from a fresh copy (timed apart).
  Timing inPlaceT = median(
      [&] {
        frame.image.copyTo(copy.image);
        (void)corrector.applyInPlace(copy);
      },
      repeats);
  Timing copyT = median([&] { frame.image.copyTo(copy.image); }, repeats);
  Timing convertT = median([&] { frame.image.convertTo(out, CV_32FC1); }, repeats);
  std::printf(
      "dark apply 1000x1000 float (%d hot pixels): median %.3f ms on one core (wall %.3f ms); "
      "plain u16->f32 convert %.3f ms, ratio %.2f\n",
      hot, applyT.cpuMs, applyT.wallMs, convertT.cpuMs, applyT.cpuMs / convertT.cpuMs);
  std::printf(
      "dark apply 1000x1000 16-bit in place: median %.3f ms on one core (wall %.3f ms), incl. %.3f ms frame copy\n",
      inPlaceT.cpuMs, inPlaceT.wallMs, copyT.cpuMs);
  std::printf("target <= 1 ms per 1000x1000 frame on one core (float): %s\n", applyT.cpuMs <= 1.0 ? "met" : "NOT met");
  return 0;
}
