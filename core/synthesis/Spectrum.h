// Spectrum: Welch power spectra, dominant frequencies and autocorrelation of a time series.
#pragma once

#include <vector>

namespace flame::synthesis {

/// One-sided power spectral density by Welch's method: Hann-windowed segments of `segment`
/// samples (shortened to the series when it is shorter) with 50 % overlap, mean removed per
/// segment, averaged. freqs[i] = i · fps / segment for i = 0 … segment/2.
struct Psd {
  std::vector<double> freqs;
  std::vector<double> power;
};
Psd welch(const std::vector<double>& series, double fps, int segment = 64);

/// The Welch segment for comparing spectra of a series of `samples` and a longer one: the largest
/// power of two ≤ samples / 3, within [16, 64], so that the shorter side averages at least five
/// half-overlapping segments. One segment length serves both sides (the bins must match). 64 for
/// 200 or more samples; 32 for the paper's 100, where 64 would leave two segments (four degrees
/// of freedom a bin) and a spectral distance of 0.24 between two runs of one process.
int welchSegmentFor(int samples);

/// The frequency of the largest power above `minHz` (the DC bin is never chosen); 0 for an empty PSD.
/// Refined by fitting a parabola through the peak bin and its neighbours.
double dominantFrequency(const Psd& psd, double minHz = 0.5);

/// Normalised spectral distance between two PSDs on the same bins: each is divided by its total
/// power (DC excluded), and the distance is half the sum of absolute differences — the total
/// variation between the two spectral shapes, 0 (same shape) to 1 (disjoint).
double spectralDistance(const Psd& a, const Psd& b);

/// Sample autocorrelation at `lag` (mean removed, normalised by the lag-0 value); 0 for a constant series.
double autocorrelation(const std::vector<double>& series, int lag);

}  // namespace flame::synthesis
