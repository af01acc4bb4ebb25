// BenchSupport: what the benchmarks share: the CPU time of the calling thread.
#pragma once

#include <ctime>

namespace flame::bench {

/// CPU time of this thread in ms: what one core spends, even when the machine is shared and wall
/// time is not.
inline double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

}  // namespace flame::bench
