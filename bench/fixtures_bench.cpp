// Fixture generator speed: 200 frames of 256×256 (steady, gusty, dark), split into solver and camera.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <vector>

#include "fixtures/generator/CameraModel.h"
#include "fixtures/generator/FixtureGenerator.h"
#include "fixtures/generator/FixtureRandom.h"

using namespace flame::fixtures;
using Clock = std::chrono::steady_clock;

namespace {

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

}  // namespace

int main() {
  int failures = 0;
  for (Kind kind : {Kind::Steady, Kind::Gusty, Kind::Dark}) {
    FixtureOptions o;
    o.kind = kind;
    o.width = 256;
    o.height = 256;
    o.frames = 200;
    const std::clock_t cpu0 = std::clock();
    const auto t0 = Clock::now();
    FixtureGenerator gen(o);
    const auto t1 = Clock::now();
    flame::capture::Frame f;
    FrameTruth t;
    int frames = 0, multi = 0;
    double peak = 0.0;
    while (gen.next(f, t)) {
      ++frames;
      multi += t.plumes >= 2;
      double hi = 0.0;
      cv::minMaxLoc(f.image, nullptr, &hi);
      peak = std::max(peak, hi);
    }
    const auto t2 = Clock::now();
    const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    // The camera alone on the last light field, to split the time.
    FixtureRandom noise(1);
    cv::Mat out;
    const auto c0 = Clock::now();
    for (int k = 0; k < 20; ++k) gen.camera().expose(gen.lightField(), o.exposureUs, o.gainDb, noise, out);
    const double cameraMs = seconds(c0, Clock::now()) / 20 * 1e3;
    const double total = seconds(t0, t2);
    std::printf(
        "fixtures %-6s 256x256 x200: %.2f s wall, %.2f s CPU (warm-up %.2f s, %.1f ms/frame, camera %.1f ms/frame), "
        "peak %.0f DN, multi-plume frames %d\n",
        std::string(toString(kind)).c_str(), total, cpu, seconds(t0, t1), seconds(t1, t2) / frames * 1e3, cameraMs,
        peak, multi);
    if (frames != 200 || peak > 4095.0 || (kind != Kind::Dark && peak < 1000.0)) {
      std::printf("FAILED: %s produced %d frames, peak %.0f\n", std::string(toString(kind)).c_str(), frames, peak);
      ++failures;
    }
  }
  return failures ? 1 : 0;
}
