// Plots: a small line-and-bar chart drawn with OpenCV's imgproc (axes, ticks, legend), and the five realism plots.
#include "core/synthesis/Plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "capture/PngFile.h"
#include "core/synthesis/Spectrum.h"

namespace flame::synthesis {

namespace {

// Colours (BGR, as OpenCV writes PNGs): input blue, synthesized orange, as the studio's charts.
const cv::Scalar kInput(180, 119, 31), kSynth(14, 127, 255), kAxis(60, 60, 60), kGrid(225, 225, 225),
    kBand(200, 235, 200), kText(30, 30, 30);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string number(double v) {
  char buf[32];
  const double a = std::abs(v);
  if (a != 0 && (a >= 1e5 || a < 1e-2))
    std::snprintf(buf, sizeof buf, "%.1e", v);
  else
    std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

/// One chart inside a rectangle of an image: linear axes with five ticks each, a title, lines, bars.
class Chart {
 public:
  Chart(cv::Mat& img, cv::Rect area, std::string title, double fontScale = 0.45)
      : img_(img), area_(area), title_(std::move(title)), fs_(fontScale) {
    const int left = static_cast<int>(70 * fs_ / 0.45), bottom = static_cast<int>(36 * fs_ / 0.45),
              top = static_cast<int>(26 * fs_ / 0.45);
    plot_ = cv::Rect(area.x + left, area.y + top, area.width - left - 12, area.height - top - bottom);
  }
  void range(double x0, double x1, double y0, double y1) {
    if (!(x1 > x0)) x1 = x0 + 1;
    if (!(y1 > y0)) {
      const double pad = std::max(1e-9, std::abs(y0) * 0.05);
      y0 -= pad;
      y1 += pad;
    }
    x0_ = x0, x1_ = x1, y0_ = y0, y1_ = y1;
  }
  /// Grid, ticks, title; `xticks` false for bars, whose positions are named under them instead.
  void frame(const std::string& xlabel, bool xticks = true) {
    for (int k = 0; k <= 4; ++k) {
      const double fx = x0_ + (x1_ - x0_) * k / 4.0, fy = y0_ + (y1_ - y0_) * k / 4.0;
      const int px = X(fx), py = Y(fy);
      cv::line(img_, {px, plot_.y}, {px, plot_.br().y}, kGrid, 1);
      cv::line(img_, {plot_.x, py}, {plot_.br().x, py}, kGrid, 1);
      if (xticks) text(number(fx), {px - 12, plot_.br().y + static_cast<int>(16 * fs_ / 0.45)});
      const std::string ys = number(fy);
      int base = 0;
      const cv::Size sz = cv::getTextSize(ys, kFont, fs_ * 0.9, 1, &base);
      text(ys, {plot_.x - sz.width - 4, py + sz.height / 2}, 0.9);
    }
    cv::rectangle(img_, plot_, kAxis, 1);
    text(title_, {area_.x + 6, area_.y + static_cast<int>(17 * fs_ / 0.45)}, 1.1);
    if (!xlabel.empty()) {
      int base = 0;
      const cv::Size sz = cv::getTextSize(xlabel, kFont, fs_ * 0.9, 1, &base);
      text(xlabel, {plot_.br().x - sz.width, area_.br().y - 4}, 0.9);
    }
  }
  void hband(double y0, double y1, const cv::Scalar& colour) {
    cv::rectangle(img_, cv::Rect(cv::Point(plot_.x + 1, Y(y1)), cv::Point(plot_.br().x - 1, Y(y0))), colour,
                  cv::FILLED);
  }
  void hline(double y, const cv::Scalar& colour) { cv::line(img_, {plot_.x, Y(y)}, {plot_.br().x, Y(y)}, colour, 1); }
  void line(const std::vector<double>& xs, const std::vector<double>& ys, const cv::Scalar& colour, int thickness = 2) {
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < std::min(xs.size(), ys.size()); ++i)
      if (std::isfinite(ys[i])) pts.emplace_back(X(xs[i]), Y(ys[i]));
    if (pts.size() >= 2) cv::polylines(img_, pts, false, colour, thickness, cv::LINE_AA);
    for (const auto& p : pts)
      if (pts.size() < 30) cv::circle(img_, p, thickness + 1, colour, cv::FILLED, cv::LINE_AA);
  }
  void bar(double x, double halfWidth, double y, const cv::Scalar& colour) {
    cv::rectangle(img_, cv::Rect(cv::Point(X(x - halfWidth), Y(y)), cv::Point(X(x + halfWidth), Y(y0_))), colour,
                  cv::FILLED);
  }
  void legend(const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
    int x = plot_.br().x - static_cast<int>(170 * fs_ / 0.45), y = plot_.y + static_cast<int>(16 * fs_ / 0.45);
    for (const auto& [name, colour] : entries) {
      cv::line(img_, {x, y - 4}, {x + 22, y - 4}, colour, 3);
      text(name, {x + 28, y});
      y += static_cast<int>(18 * fs_ / 0.45);
    }
  }
  /// `s` centred under the plot at x, `row` lines below it.
  void below(const std::string& s, double x, int row, double rel = 0.75) {
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, fs_ * rel, 1, &base);
    text(s, {X(x) - sz.width / 2, plot_.br().y + (row + 1) * (sz.height + 6)}, rel);
  }

 private:
  int X(double x) const {
    return plot_.x + static_cast<int>(std::lround((std::clamp(x, x0_, x1_) - x0_) / (x1_ - x0_) * plot_.width));
  }
  int Y(double y) const {
    return plot_.br().y - static_cast<int>(std::lround((std::clamp(y, y0_, y1_) - y0_) / (y1_ - y0_) * plot_.height));
  }
  void text(const std::string& s, cv::Point at, double rel = 1.0) {
    cv::putText(img_, s, at, kFont, fs_ * rel, kText, 1, cv::LINE_AA);
  }
  cv::Mat& img_;
  cv::Rect area_, plot_;
  std::string title_;
  double fs_;
  double x0_ = 0, x1_ = 1, y0_ = 0, y1_ = 1;
};

std::vector<double> column(const Eigen::MatrixXd& m, Eigen::Index c) {
  std::vector<double> v(static_cast<std::size_t>(m.rows()));
  for (Eigen::Index r = 0; r < m.rows(); ++r) v[static_cast<std::size_t>(r)] = m(r, c);
  return v;
}

std::pair<double, double> finiteRange(std::initializer_list<const std::vector<double>*> series) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* s : series)
    for (double v : *s)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!std::isfinite(lo)) return {0, 1};
  return {lo, hi};
}

Status save(const cv::Mat& img, const std::string& dir, const char* name) {
  const std::string path = dir + "/" + name;
  // The highest zlib level: plots are mostly flat paper, a few milliseconds more make them a third smaller.
  return capture::writePng(path, img, 9);
}

cv::Mat spectra(const EvaluationSeries& s) {
  cv::Mat img(1000, 1600, CV_8UC3, cv::Scalar::all(255));
  const int n = static_cast<int>(s.names.size());
  const int cols = 6, rows = std::max(1, (n + cols - 1) / cols);
  const int top = 40, cw = 1600 / cols, ch = (1000 - top) / rows;
  cv::putText(img, "Power spectra per parameter (log10 power against Hz): fitted input against synthesized", {10, 26},
              kFont, 0.7, kText, 1, cv::LINE_AA);
  for (int i = 0; i < n; ++i) {
    const auto [a, b] = spectrumCurves(s, i);
    const auto [y0, y1] = finiteRange({&a.y, &b.y});
    Chart c(img, cv::Rect((i % cols) * cw, top + (i / cols) * ch, cw, ch), s.names[static_cast<std::size_t>(i)], 0.36);
    c.range(0, s.fps / 2, y0, y1);
    c.frame(i / cols == rows - 1 ? "Hz" : "");
    c.line(a.x, a.y, kInput);
    c.line(b.x, b.y, kSynth);
  }
  cv::line(img, {1200, 20}, {1225, 20}, kInput, 3);
  cv::putText(img, "input (fitted)", {1230, 26}, kFont, 0.55, kText, 1, cv::LINE_AA);
  cv::line(img, {1390, 20}, {1415, 20}, kSynth, 3);
  cv::putText(img, "synthesized", {1420, 26}, kFont, 0.55, kText, 1, cv::LINE_AA);
  return img;
}

cv::Mat stdRatio(const EvaluationSeries& s, const RealismReport& r) {
  cv::Mat img(500, 1200, CV_8UC3, cv::Scalar::all(255));
  const int n = static_cast<int>(r.params.size());
  const std::vector<double> ratios = stdRatios(r);
  double top = 1.5;
  for (double v : ratios) top = std::max(top, v * 1.05);
  char title[160];
  std::snprintf(title, sizeof title,
                "Std ratio synthesized / fitted per parameter (band %.2f-%.2f; %.0f %% inside, goal 90 %%)",
                kStdBandLow, kStdBandHigh, 100 * r.stdWithinBand);
  Chart c(img, cv::Rect(0, 0, 1200, 470), title, 0.5);
  c.range(-0.5, n - 0.5, 0, top);
  c.hband(kStdBandLow, kStdBandHigh, kBand);
  c.frame("", false);
  c.hline(1.0, kAxis);
  for (int i = 0; i < n; ++i) {
    const double v = ratios[static_cast<std::size_t>(i)];
    c.bar(i, 0.35, v, v >= kStdBandLow && v <= kStdBandHigh ? kInput : cv::Scalar(40, 40, 214));
  }
  // Parameter names under the bars, on two alternating lines so that neighbours do not overlap.
  for (int i = 0; i < n; ++i)
    c.below(i < static_cast<int>(s.names.size()) ? s.names[static_cast<std::size_t>(i)] : std::to_string(i), i, i % 2);
  return img;
}

cv::Mat totalLight(const EvaluationSeries& s, const RealismReport& r) {
  cv::Mat img(450, 1200, CV_8UC3, cv::Scalar::all(255));
  const auto [a, b] = totalLightCurves(s);
  const auto [y0, y1] = finiteRange({&a.y, &b.y});
  char title[160];
  std::snprintf(title, sizeof title,
                "Total light over time (sum of the frame): flicker %.2f Hz input, %.2f Hz synthesized",
                r.flickerHzInput, r.flickerHzSynthesized);
  Chart c(img, cv::Rect(0, 0, 1200, 450), title, 0.5);
  c.range(0, a.x.size() > 1 ? a.x.back() : 1, y0, y1);
  c.frame("seconds");
  c.line(a.x, a.y, kInput);
  c.line(b.x, b.y, kSynth);
  c.legend({{"input", kInput}, {"synthesized", kSynth}});
  return img;
}

cv::Mat emHistory(const EvaluationSeries& s) {
  cv::Mat img(500, 900, CV_8UC3, cv::Scalar::all(255));
  // Two panels, each on its own scale: the held-out rows are fewer, so their total is smaller.
  const std::array<PlotCurve, 2> curves = emCurves(s);
  const char* titles[2] = {"EM log-likelihood: training", "EM log-likelihood: held-out"};
  const cv::Scalar colours[2] = {kInput, kSynth};
  for (int k = 0; k < 2; ++k) {
    const PlotCurve& v = curves[static_cast<std::size_t>(k)];
    std::string title = titles[k];
    if (!hasEmHistory(s))  // least squares: one log-likelihood, no history
      title = std::string(k == 0 ? "Training" : "Held-out") + ": no EM iterations (" +
              (s.method.empty() || s.method.size() > 16 ? std::string("not EM") : s.method) + ")";
    else if (v.y.empty())
      title += k == 0 ? " (no EM iterations)" : " (no held-out rows)";
    Chart c(img, cv::Rect(k * 450, 0, 450, 500), title, 0.45);
    const auto [y0, y1] = finiteRange({&v.y});
    c.range(1, std::max<double>(2, v.x.empty() ? 0.0 : v.x.back()), y0, y1);
    c.frame("EM iteration");
    c.line(v.x, v.y, colours[k]);
  }
  return img;
}

cv::Mat contactSheet(const EvaluationSeries& s) {
  const int n = static_cast<int>(std::max(s.inputFrames.size(), s.synthesizedFrames.size()));
  if (n == 0) return cv::Mat(64, 256, CV_8UC3, cv::Scalar::all(0));
  const cv::Size frame = (!s.inputFrames.empty() ? s.inputFrames[0] : s.synthesizedFrames[0]).size();
  const double k = std::min(1.0, 200.0 / std::max(frame.width, frame.height));
  const int cw = std::max(1, static_cast<int>(std::lround(frame.width * k))),
            ch = std::max(1, static_cast<int>(std::lround(frame.height * k)));
  const int label = 120, cap = 20, pad = 4;
  cv::Mat img(2 * (ch + cap + pad) + pad, label + n * (cw + pad) + pad, CV_8UC3, cv::Scalar::all(24));
  const std::vector<cv::Mat>* rows[2] = {&s.inputFrames, &s.synthesizedFrames};
  const std::vector<uint64_t>* ids[2] = {&s.inputFrameIds, &s.synthesizedFrameIds};
  const char* names[2] = {"input", "synthesized"};
  for (int r = 0; r < 2; ++r) {
    const int y = pad + r * (ch + cap + pad);
    cv::putText(img, names[r], {8, y + cap + ch / 2}, kFont, 0.6, cv::Scalar::all(235), 1, cv::LINE_AA);
    for (std::size_t i = 0; i < rows[r]->size(); ++i) {
      const int x = label + pad + static_cast<int>(i) * (cw + pad);
      cv::Mat cell, bgr;
      cv::resize((*rows[r])[i], cell, cv::Size(cw, ch), 0, 0, cv::INTER_AREA);
      cv::cvtColor(cell, bgr, cv::COLOR_RGB2BGR);
      bgr.copyTo(img(cv::Rect(x, y + cap, cw, ch)));
      if (i < ids[r]->size())
        cv::putText(img, "frame " + std::to_string((*ids[r])[i]), {x + 2, y + cap - 6}, kFont, 0.4,
                    cv::Scalar::all(200), 1, cv::LINE_AA);
    }
  }
  return img;
}

}  // namespace

std::array<PlotCurve, 2> spectrumCurves(const EvaluationSeries& s, int i) {
  std::array<PlotCurve, 2> out;
  const Eigen::MatrixXd* m[2] = {&s.fitted, &s.synthesized};
  for (int k = 0; k < 2; ++k) {
    if (i < 0 || i >= m[k]->cols()) continue;
    const Psd psd = welch(column(*m[k], i), s.fps, s.welchSegment);
    for (std::size_t b = 1; b < psd.freqs.size() && b < psd.power.size(); ++b)
      if (psd.power[b] > 0 && std::isfinite(psd.power[b])) {
        out[static_cast<std::size_t>(k)].x.push_back(psd.freqs[b]);
        out[static_cast<std::size_t>(k)].y.push_back(std::log10(psd.power[b]));
      }
  }
  return out;
}

std::vector<double> stdRatios(const RealismReport& r) {
  std::vector<double> ratios;
  for (const auto& p : r.params) ratios.push_back(p.fitted.stdev > 0 ? p.synthesized.stdev / p.fitted.stdev : 0);
  return ratios;
}

std::array<PlotCurve, 2> totalLightCurves(const EvaluationSeries& s) {
  std::array<PlotCurve, 2> out;
  const std::size_t n = s.inputLight.size();
  const std::vector<double>* light[2] = {&s.inputLight, &s.synthesizedLight};
  for (std::size_t k = 0; k < 2; ++k)
    for (std::size_t i = 0; i < std::min(n, light[k]->size()); ++i)
      if (std::isfinite((*light[k])[i])) {
        out[k].x.push_back(static_cast<double>(i) / s.fps);
        out[k].y.push_back((*light[k])[i]);
      }
  return out;
}

std::array<PlotCurve, 2> emCurves(const EvaluationSeries& s) {
  std::array<PlotCurve, 2> out;
  const std::vector<double>* history[2] = {&s.trainingLogLikelihood, &s.heldOutLogLikelihood};
  for (std::size_t k = 0; k < 2; ++k)
    for (std::size_t i = 0; i < history[k]->size(); ++i)
      if (std::isfinite((*history[k])[i])) {
        out[k].x.push_back(static_cast<double>(i + 1));
        out[k].y.push_back((*history[k])[i]);
      }
  return out;
}

bool hasEmHistory(const EvaluationSeries& s) { return s.method.rfind("em-", 0) == 0; }

Status writePlots(const EvaluationSeries& series, const RealismReport& report, const std::string& dir) {
  FLAME_TRY(save(spectra(series), dir, kPlotFiles[0].name));
  FLAME_TRY(save(stdRatio(series, report), dir, kPlotFiles[1].name));
  FLAME_TRY(save(totalLight(series, report), dir, kPlotFiles[2].name));
  FLAME_TRY(save(emHistory(series), dir, kPlotFiles[3].name));
  FLAME_TRY(save(contactSheet(series), dir, kPlotFiles[4].name));
  return {};
}

}  // namespace flame::synthesis
