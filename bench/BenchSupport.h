// BenchSupport: what the benchmarks share: the CPU time of the calling thread, and the median of runs.
#pragma once

#include <algorithm>
#include <ctime>
#include <vector>

namespace flame::bench {

/// CPU time of this thread in ms: what one core spends, even when the machine is shared and wall
/// time is not.
inline double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

/// The median of `v` (the upper one of an even count); 0 for none.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace flame::bench
