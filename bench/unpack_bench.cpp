// unpack_bench: 12-bit packed (Mono12p, Mono12Packed, Y12P) → 16-bit at 1000x1000 on one core, in GB/s of output.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "capture/formats/PixelFormat.h"
#include "capture/formats/Unpackers.h"

using namespace flame::capture;

namespace {

constexpr int kWidth = 1000;
constexpr int kHeight = 1000;
constexpr int kRuns = 200;

using Kernel = void (*)(const uint8_t*, uint16_t*, std::size_t);

struct Case {
  const char* name;
  Kernel reference;
};

}  // namespace

int main() {
  std::mt19937 rng(7);
  bool ok = true;
  double worst = 1e30;
  for (Case c : {Case{"Mono12p", unpack::mono12pReference}, Case{"Mono12Packed", unpack::mono12PackedReference},
                 Case{"Y12P", unpack::mipi12Reference}}) {
    const PixelFormat& f = *findPixelFormat(c.name);
    std::vector<uint8_t> raw(f.frameBytes(kWidth, kHeight));
    for (auto& b : raw) b = static_cast<uint8_t>(rng());
    cv::Mat out(kHeight, kWidth, CV_16UC1);
    std::vector<double> ms;
    for (int i = 0; i < kRuns; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      auto r = unpackFrame(f, raw.data(), raw.size(), kWidth, kHeight, 0, out);
      const auto t1 = std::chrono::steady_clock::now();
      if (!r || !r->complete) {
        std::printf("%s: unpack failed\n", c.name);
        return 1;
      }
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    // The output must equal the one-pair-at-a-time reference, bit for bit.
    std::vector<uint16_t> expected(static_cast<std::size_t>(kWidth) * kHeight);
    c.reference(raw.data(), expected.data(), expected.size());
    const bool same = std::equal(expected.begin(), expected.end(), out.ptr<uint16_t>(0));
    ok = ok && same;
    std::sort(ms.begin(), ms.end());
    const double median = ms[ms.size() / 2];
    const double outBytes = 2.0 * kWidth * kHeight;
    const double gbps = outBytes / (median * 1e-3) / 1e9;
    const double inGbps = static_cast<double>(raw.size()) / (median * 1e-3) / 1e9;
    worst = std::min(worst, gbps);
    std::printf("unpack %s %dx%d: median %.3f ms, %.2f GB/s output (%.2f GB/s input), output %s\n", c.name, kWidth,
                kHeight, median, gbps, inGbps, same ? "matches reference" : "DIFFERS from reference");
  }
  std::printf("12-bit packed -> 16-bit, slowest layout: %.2f GB/s output on one core (goal >= 1.00): %s\n", worst,
              worst >= 1.0 ? "met" : "NOT met");
  return ok ? 0 : 1;
}
