// GaussianRng: a seeded, portable N(0,1) generator (same draws on every standard library).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace flame::learning {

/// std::normal_distribution's algorithm differs between standard libraries; this Box–Muller on
/// mt19937_64's raw bits makes sampling and the particle filter reproducible everywhere.
class GaussianRng {
 public:
  explicit GaussianRng(uint64_t seed) : engine_(seed) {}

  /// Uniform in (0, 1).
  double uniform() { return (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53; }

  double normal() {
    if (haveSpare_) {
      haveSpare_ = false;
      return spare_;
    }
    const double u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 6.283185307179586476925 * u2;
    spare_ = r * std::sin(a);
    haveSpare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool haveSpare_ = false;
};

}  // namespace flame::learning
