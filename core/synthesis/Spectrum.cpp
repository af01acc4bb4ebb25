// Spectrum: Welch's method with a direct DFT (segments are short), and the figures drawn from it.
#include "core/synthesis/Spectrum.h"

#include <algorithm>
#include <cmath>

namespace flame::synthesis {

Psd welch(const std::vector<double>& series, double fps, int segment) {
  Psd psd;
  const int n = static_cast<int>(series.size());
  if (n < 4 || fps <= 0) return psd;
  int L = std::min(segment, n);
  if (L % 2) --L;
  const int step = std::max(1, L / 2);
  const int bins = L / 2 + 1;
  psd.freqs.resize(static_cast<size_t>(bins));
  psd.power.assign(static_cast<size_t>(bins), 0.0);
  for (int k = 0; k < bins; ++k) psd.freqs[static_cast<size_t>(k)] = k * fps / L;
  std::vector<double> w(static_cast<size_t>(L)), seg(static_cast<size_t>(L));
  double wsum = 0;
  for (int i = 0; i < L; ++i) {
    w[static_cast<size_t>(i)] = 0.5 - 0.5 * std::cos(2 * M_PI * i / L);
    wsum += w[static_cast<size_t>(i)] * w[static_cast<size_t>(i)];
  }
  int count = 0;
  for (int start = 0; start + L <= n; start += step) {
    double mean = 0;
    for (int i = 0; i < L; ++i) mean += series[static_cast<size_t>(start + i)];
    mean /= L;
    for (int i = 0; i < L; ++i)
      seg[static_cast<size_t>(i)] = (series[static_cast<size_t>(start + i)] - mean) * w[static_cast<size_t>(i)];
    for (int k = 0; k < bins; ++k) {
      double re = 0, im = 0;
      for (int i = 0; i < L; ++i) {
        const double a = -2 * M_PI * k * i / L;
        re += seg[static_cast<size_t>(i)] * std::cos(a);
        im += seg[static_cast<size_t>(i)] * std::sin(a);
      }
      double p = (re * re + im * im) / (fps * wsum);
      if (k > 0 && k < L / 2) p *= 2;  // one-sided
      psd.power[static_cast<size_t>(k)] += p;
    }
    ++count;
  }
  for (double& p : psd.power) p /= std::max(count, 1);
  return psd;
}

int welchSegmentFor(int samples) {
  int segment = 16;
  while (segment < 64 && 2 * segment <= samples / 3) segment *= 2;
  return segment;
}

double dominantFrequency(const Psd& psd, double minHz) {
  size_t best = 0;
  double bestP = -1;
  for (size_t k = 1; k < psd.power.size(); ++k) {
    if (psd.freqs[k] < minHz) continue;
    if (psd.power[k] > bestP) {
      bestP = psd.power[k];
      best = k;
    }
  }
  if (best == 0) return 0.0;
  double f = psd.freqs[best];
  if (best + 1 < psd.power.size() && best > 1) {
    const double a = psd.power[best - 1], b = psd.power[best], c = psd.power[best + 1];
    const double denom = a - 2 * b + c;
    if (denom < 0) {
      const double shift = 0.5 * (a - c) / denom;
      f += std::clamp(shift, -0.5, 0.5) * (psd.freqs[1] - psd.freqs[0]);
    }
  }
  return f;
}

double spectralDistance(const Psd& a, const Psd& b) {
  const size_t n = std::min(a.power.size(), b.power.size());
  double sa = 0, sb = 0;
  for (size_t k = 1; k < n; ++k) {
    sa += a.power[k];
    sb += b.power[k];
  }
  if (sa <= 0 && sb <= 0) return 0.0;
  if (sa <= 0 || sb <= 0) return 1.0;
  double d = 0;
  for (size_t k = 1; k < n; ++k) d += std::abs(a.power[k] / sa - b.power[k] / sb);
  return 0.5 * d;
}

double autocorrelation(const std::vector<double>& s, int lag) {
  const size_t n = s.size();
  if (lag < 0 || static_cast<size_t>(lag) >= n) return 0.0;
  double mean = 0;
  for (double v : s) mean += v;
  mean /= static_cast<double>(n);
  double c0 = 0, ck = 0;
  for (size_t i = 0; i < n; ++i) c0 += (s[i] - mean) * (s[i] - mean);
  for (size_t i = static_cast<size_t>(lag); i < n; ++i) ck += (s[i] - mean) * (s[i - static_cast<size_t>(lag)] - mean);
  return c0 > 0 ? ck / c0 : 0.0;
}

}  // namespace flame::synthesis
