// RealismReport: statistics, spectra and novelty of synthesized against fitted flames.
#include "core/synthesis/RealismReport.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

#include "core/synthesis/Spectrum.h"

namespace flame::synthesis {

namespace {

constexpr double kStdBandGoal = 0.9;
constexpr double kFlickerGoal = 0.05;
constexpr double kMedianDistanceGoal = 0.2;
// Flicker is the flame's puffing, 10-15 Hz for a candle: the dominant frequency of its total light
// above 2 Hz. Slower changes (drafts, gusts, drift) are not flicker, and a 100-frame input at 40 fps
// holds under five of their periods, too few to place a spectral peak.
constexpr double kFlickerMinHz = 2.0;

SeriesStats statsOf(const std::vector<double>& s, double fps, int segment) {
  SeriesStats st;
  if (s.empty()) return st;
  for (double v : s) st.mean += v;
  st.mean /= static_cast<double>(s.size());
  for (double v : s) st.stdev += (v - st.mean) * (v - st.mean);
  st.stdev = std::sqrt(st.stdev / std::max<size_t>(s.size() - 1, 1));
  st.acf1 = autocorrelation(s, 1);
  st.acf2 = autocorrelation(s, 2);
  st.dominantHz = dominantFrequency(welch(s, fps, segment));
  return st;
}

std::vector<double> column(const Eigen::MatrixXd& m, int c) {
  std::vector<double> v(static_cast<size_t>(m.rows()));
  for (int r = 0; r < m.rows(); ++r) v[static_cast<size_t>(r)] = m(r, c);
  return v;
}

nlohmann::json statsJson(const SeriesStats& s) {
  return {{"mean", s.mean}, {"stdev", s.stdev}, {"acf1", s.acf1}, {"acf2", s.acf2}, {"dominant_hz", s.dominantHz}};
}

}  // namespace

void RealismEvaluator::add(const cv::Mat& frame, std::vector<double>& light, std::vector<double>& hist) {
  cv::Mat f;
  frame.convertTo(f, CV_32F);
  light.push_back(cv::sum(f)[0]);
  // Flame pixels: above 2 % of full scale; their intensities in 64 bins of the full scale.
  const float floor = static_cast<float>(0.02 * fullScale_);
  const float k = static_cast<float>(64.0 / fullScale_);
  for (int y = 0; y < f.rows; ++y) {
    const float* p = f.ptr<float>(y);
    for (int x = 0; x < f.cols; ++x) {
      if (p[x] <= floor) continue;
      int b = std::min(63, static_cast<int>(p[x] * k));
      hist[static_cast<size_t>(b)] += 1.0;
    }
  }
}

RealismReport RealismEvaluator::compare(const Eigen::MatrixXd& fitted, const Eigen::MatrixXd& synth,
                                        const std::vector<std::string>& names, double fps, int window) const {
  RealismReport r;
  r.fps = fps;
  r.window = window;
  const int n = static_cast<int>(std::min(fitted.cols(), synth.cols()));
  // One segment length for every spectrum, fitted to the shortest series compared.
  long shortest = std::min<long>(fitted.rows(), synth.rows());
  if (!inputLight_.empty()) shortest = std::min<long>(shortest, static_cast<long>(inputLight_.size()));
  if (!synthLight_.empty()) shortest = std::min<long>(shortest, static_cast<long>(synthLight_.size()));
  const int L = welchSegmentFor(static_cast<int>(std::min<long>(shortest, 1 << 20)));
  r.welchSegment = L;
  double sumDist = 0;
  for (int c = 0; c < n; ++c) {
    ParamComparison p;
    p.name = c < static_cast<int>(names.size()) ? names[static_cast<size_t>(c)] : "p" + std::to_string(c);
    auto a = column(fitted, c), b = column(synth, c);
    p.fitted = statsOf(a, fps, L);
    p.synthesized = statsOf(b, fps, L);
    p.spectralDistance = spectralDistance(welch(a, fps, L), welch(b, fps, L));
    sumDist += p.spectralDistance;
    r.params.push_back(p);
  }
  r.meanSpectralDistance = n ? sumDist / n : 0;
  if (n > 0) {
    std::vector<double> d;
    int inBand = 0;
    for (const auto& p : r.params) {
      d.push_back(p.spectralDistance);
      const double ratio = p.fitted.stdev > 0 ? p.synthesized.stdev / p.fitted.stdev : 0.0;
      if (ratio >= kStdBandLow && ratio <= kStdBandHigh) ++inBand;
    }
    std::sort(d.begin(), d.end());
    r.medianSpectralDistance = d.size() % 2 ? d[d.size() / 2] : 0.5 * (d[d.size() / 2 - 1] + d[d.size() / 2]);
    r.stdWithinBand = static_cast<double>(inBand) / n;
  }

  const Psd li = welch(inputLight_, fps, L), ls = welch(synthLight_, fps, L);
  r.flickerHzInput = dominantFrequency(li, kFlickerMinHz);
  r.flickerHzSynthesized = dominantFrequency(ls, kFlickerMinHz);
  r.flickerRelativeError =
      r.flickerHzInput > 0 ? std::abs(r.flickerHzSynthesized - r.flickerHzInput) / r.flickerHzInput : 1.0;
  r.lightSpectralDistance = spectralDistance(li, ls);
  double hi = 0, hs = 0, tv = 0;
  for (size_t b = 0; b < 64; ++b) {
    hi += inputHist_[b];
    hs += synthHist_[b];
  }
  for (size_t b = 0; b < 64; ++b) tv += std::abs((hi > 0 ? inputHist_[b] / hi : 0) - (hs > 0 ? synthHist_[b] / hs : 0));
  r.pixelDistributionDistance = 0.5 * tv;

  // Novelty: every synthesized window (stride `window`) against every other window, of the
  // synthesized sequence (not overlapping it) and of the fitted one, in units of the fitted σ.
  Eigen::VectorXd sigma(n);
  for (int c = 0; c < n; ++c) sigma[c] = std::max(r.params[static_cast<size_t>(c)].fitted.stdev, 1e-12);
  auto dist = [&](const Eigen::MatrixXd& A, long a, const Eigen::MatrixXd& B, long b) {
    double s = 0;
    for (int t = 0; t < window; ++t)
      for (int c = 0; c < n; ++c) {
        const double d = (A(a + t, c) - B(b + t, c)) / sigma[c];
        s += d * d;
      }
    return std::sqrt(s / (window * n));
  };
  double nearest = std::numeric_limits<double>::infinity();
  const long ns = synth.rows(), nf = fitted.rows();
  for (long a = 0; a + window <= ns; a += window) {
    for (long b = 0; b + window <= ns; ++b)
      if (std::abs(b - a) >= window) nearest = std::min(nearest, dist(synth, a, synth, b));
    for (long b = 0; b + window <= nf; ++b) nearest = std::min(nearest, dist(synth, a, fitted, b));
  }
  r.nearestWindowDistance = std::isfinite(nearest) ? nearest : 0.0;
  r.repeated = std::isfinite(nearest) && nearest < 1e-3;
  return r;
}

std::vector<RealismGoal> RealismReport::goals() const {
  std::vector<RealismGoal> g;
  char line[256];
  std::snprintf(line, sizeof line,
                "flicker of total light %.2f Hz against the input's %.2f Hz: error %.1f %% (goal <= %.0f %%)",
                flickerHzSynthesized, flickerHzInput, 100 * flickerRelativeError, 100 * kFlickerGoal);
  g.push_back({"flicker_within_5_percent", line, flickerRelativeError <= kFlickerGoal});
  std::snprintf(line, sizeof line, "median normalised spectral distance %.3f (goal <= %.2f)", medianSpectralDistance,
                kMedianDistanceGoal);
  g.push_back({"median_spectral_distance_at_most_0_2", line, medianSpectralDistance <= kMedianDistanceGoal});
  std::snprintf(line, sizeof line,
                "synthesized std within [%.2f, %.2f]x the fitted std for %.0f %% of the parameters (goal >= %.0f %%)",
                kStdBandLow, kStdBandHigh, 100 * stdWithinBand, 100 * kStdBandGoal);
  g.push_back({"std_within_band_for_90_percent", line, stdWithinBand >= kStdBandGoal - 1e-12});
  std::snprintf(line, sizeof line, "no repeated %d-frame sub-sequence (nearest window %.3f sigma)", window,
                nearestWindowDistance);
  g.push_back({"no_repeated_subsequence", line, !repeated});
  return g;
}

std::vector<std::string> RealismReport::warnings() const {
  std::vector<std::string> w;
  for (const auto& g : goals())
    if (!g.met) w.push_back("warning: realism goal missed: " + g.description);
  return w;
}

nlohmann::json RealismReport::toJson() const {
  nlohmann::json j;
  j["fps"] = fps;
  j["mean_spectral_distance"] = meanSpectralDistance;
  j["median_spectral_distance"] = medianSpectralDistance;
  j["std_within_band"] = stdWithinBand;
  j["flicker_hz_input"] = flickerHzInput;
  j["flicker_hz_synthesized"] = flickerHzSynthesized;
  j["flicker_relative_error"] = flickerRelativeError;
  j["light_spectral_distance"] = lightSpectralDistance;
  j["pixel_distribution_distance"] = pixelDistributionDistance;
  j["window"] = window;
  j["welch_segment"] = welchSegment;
  j["nearest_window_distance"] = nearestWindowDistance;
  j["repeated_subsequence"] = repeated;
  j["goals"] = nlohmann::json::object();
  j["goal_details"] = nlohmann::json::array();
  bool all = true;
  for (const auto& g : goals()) {
    j["goals"][g.key] = g.met;
    j["goal_details"].push_back({{"key", g.key}, {"description", g.description}, {"met", g.met}});
    all = all && g.met;
  }
  j["goals_met"] = all;
  for (const auto& p : params)
    j["params"].push_back({{"name", p.name},
                           {"fitted", statsJson(p.fitted)},
                           {"synthesized", statsJson(p.synthesized)},
                           {"spectral_distance", p.spectralDistance}});
  return j;
}

std::string RealismReport::table() const {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-10s %10s %10s %8s %8s %8s %8s %8s %8s %7s\n", "param", "mean", "mean*", "std",
                "std*", "acf1", "acf1*", "Hz", "Hz*", "dist");
  out += line;
  for (const auto& p : params) {
    std::snprintf(line, sizeof line, "%-10s %10.3f %10.3f %8.3f %8.3f %8.3f %8.3f %8.2f %8.2f %7.3f\n", p.name.c_str(),
                  p.fitted.mean, p.synthesized.mean, p.fitted.stdev, p.synthesized.stdev, p.fitted.acf1,
                  p.synthesized.acf1, p.fitted.dominantHz, p.synthesized.dominantHz, p.spectralDistance);
    out += line;
  }
  out += "(* synthesized)\n";
  std::snprintf(line, sizeof line,
                "flicker of total light (above 2 Hz): input %.2f Hz, synthesized %.2f Hz (error %.1f %%)\n",
                flickerHzInput, flickerHzSynthesized, 100 * flickerRelativeError);
  out += line;
  std::snprintf(
      line, sizeof line,
      "normalised spectral distance: median %.3f, mean %.3f; total light %.3f (Welch segments of %d frames)\n",
      medianSpectralDistance, meanSpectralDistance, lightSpectralDistance, welchSegment);
  out += line;
  std::snprintf(line, sizeof line, "flame-pixel intensity distribution distance %.3f\n", pixelDistributionDistance);
  out += line;
  std::snprintf(line, sizeof line, "nearest %d-frame window %.3f sigma: %s\n", window, nearestWindowDistance,
                repeated ? "REPEATED sub-sequence" : "no repeated sub-sequence");
  out += line;
  for (const auto& g : goals()) out += std::string(g.met ? "goal met:    " : "goal MISSED: ") + g.description + "\n";
  return out;
}

}  // namespace flame::synthesis
