// ShapeEstimator: geometric moments, tip direction, sequence pose and per-slice path and width.
#include "core/model/ShapeEstimator.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace flame::model {

void downsample(const cv::Mat& conditioned, int scale, cv::Mat& work) {
  if (scale <= 1) {
    work = conditioned;
    return;
  }
  const int w = conditioned.cols / scale, h = conditioned.rows / scale;
  // Cropping to a multiple of the factor keeps work pixel j exactly over full pixels [j·s, (j+1)·s).
  cv::resize(conditioned(cv::Rect(0, 0, w * scale, h * scale)), work, cv::Size(w, h), 0, 0, cv::INTER_AREA);
}

std::vector<double> ShapeEstimator::sampleHeights(int n, double span) {
  std::vector<double> t(n);
  for (int j = 0; j < n; ++j) t[j] = span * (j + 0.5) / n;
  return t;
}

double ShapeEstimator::minWidth(double height, int scale) { return std::max(0.03 * height, 1.5 * scale); }

void ShapeEstimator::flameOnly(const cv::Mat& work, double peak, cv::Mat& flame) const {
  flame = work;
  if (options_.fragmentShare <= 0.0) return;
  const float thr = static_cast<float>(options_.threshold * peak);
  cv::Mat labels;
  const int n = cv::connectedComponents(work >= thr, labels, 8, CV_32S);
  if (n <= 2) return;  // the background and one part: nothing to leave out
  std::vector<double> light(static_cast<std::size_t>(n), 0.0);
  for (int y = 0; y < work.rows; ++y) {
    const float* v = work.ptr<float>(y);
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < work.cols; ++x) light[static_cast<std::size_t>(l[x])] += l[x] ? v[x] : 0.0;
  }
  double total = 0;
  for (double m : light) total += m;
  std::vector<char> drop(static_cast<std::size_t>(n), 0);
  bool any = false;
  for (int k = 1; k < n; ++k)
    any |= (drop[static_cast<std::size_t>(k)] = light[static_cast<std::size_t>(k)] < options_.fragmentShare * total);
  if (!any) return;
  flame = work.clone();
  for (int y = 0; y < work.rows; ++y) {
    float* v = flame.ptr<float>(y);
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < work.cols; ++x)
      if (drop[static_cast<std::size_t>(l[x])]) v[x] = 0.0f;
  }
}

Result<FrameMoments> ShapeEstimator::moments(const cv::Mat& work, int scale, double fullScale) const {
  if (work.empty() || work.type() != CV_32F) return fail("the frame is empty");
  double minV = 0, maxV = 0;
  cv::minMaxLoc(work, &minV, &maxV);
  if (!(maxV >= options_.minPeak * fullScale))
    return fail("no flame in the frame (black frame: peak " + std::to_string(static_cast<long>(maxV)) + " is below " +
                std::to_string(options_.minPeak * 100.0).substr(0, 4) + "% of full scale)");
  const float thr = static_cast<float>(options_.threshold * maxV);
  cv::Mat flame;
  flameOnly(work, maxV, flame);
  double m00 = 0, m10 = 0, m01 = 0;
  double edge[4] = {0, 0, 0, 0};  // left, right, top, bottom
  const int W = work.cols, H = work.rows;
  for (int y = 0; y < H; ++y) {
    const float* row = flame.ptr<float>(y);
    double r0 = 0, r1 = 0;
    for (int x = 0; x < W; ++x) {
      const float v = row[x] >= thr ? row[x] : 0.0f;
      r0 += v;
      r1 += v * x;
    }
    m00 += r0;
    m10 += r1;
    m01 += r0 * y;
    if (row[0] >= thr) edge[0] += row[0];
    if (row[W - 1] >= thr) edge[1] += row[W - 1];
    if (y == 0) edge[2] = r0;
    if (y == H - 1) edge[3] = r0;
  }
  if (!(m00 > 0)) return fail("no flame in the frame (every pixel is below the threshold)");
  const double cx = m10 / m00, cy = m01 / m00;
  double mu20 = 0, mu11 = 0, mu02 = 0;
  for (int y = 0; y < H; ++y) {
    const float* row = flame.ptr<float>(y);
    const double dy = y - cy;
    for (int x = 0; x < W; ++x) {
      if (row[x] < thr) continue;
      const double dx = x - cx, v = row[x];
      mu20 += v * dx * dx;
      mu11 += v * dx * dy;
      mu02 += v * dy * dy;
    }
  }
  mu20 /= m00;
  mu11 /= m00;
  mu02 /= m00;
  const double theta = 0.5 * std::atan2(2.0 * mu11, mu20 - mu02);
  cv::Point2d axis(std::cos(theta), std::sin(theta));
  // The main axis has no sign; the third central moment along it does: a flame's intensity tails
  // off towards the tip, so the skew is positive in the tip direction.
  double mu3 = 0;
  for (int y = 0; y < H; ++y) {
    const float* row = flame.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      if (row[x] < thr) continue;
      const double s = (x - cx) * axis.x + (y - cy) * axis.y;
      mu3 += row[x] * s * s * s;
    }
  }
  if (mu3 < 0) axis = -axis;
  FrameMoments m;
  m.mass = m00;
  m.peak = maxV;
  const double off = 0.5 * (scale - 1);
  m.centroid = {cx * scale + off, cy * scale + off};
  const double s2 = static_cast<double>(scale) * scale;
  m.cxx = mu20 * s2;
  m.cxy = mu11 * s2;
  m.cyy = mu02 * s2;
  m.axis = axis;
  for (int e = 0; e < 4; ++e) m.border[e] = edge[e] / m00;
  m.size = {W * scale, H * scale};
  m.sigmaAxis =
      std::sqrt(std::max(0.0, axis.x * axis.x * m.cxx + 2 * axis.x * axis.y * m.cxy + axis.y * axis.y * m.cyy));
  return m;
}

Status ShapeEstimator::checkBorders(const FrameMoments& m, const SequencePose& pose) const {
  // The burner may sit on (or below) the border the flame's base rests on; any other border
  // cutting the flame would bias every moment, so such a frame is refused. The burner is the
  // scene's, so the sequence pose decides, not the frame: a flame bent over into a hook whose
  // brightest part is up top still stands on its burner at the bottom. Of the borders the base
  // faces (within 60° of the direction from the tip to the base), it is the one nearest the base.
  const char* names[4] = {"left", "right", "top", "bottom"};
  const cv::Point2d outward[4] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
  const double distance[4] = {pose.base.x, m.size.width - pose.base.x, pose.base.y, m.size.height - pose.base.y};
  int baseEdge = -1;
  for (int e = 0; e < 4; ++e)
    if (outward[e].dot(-pose.axis) >= 0.5 && (baseEdge < 0 || distance[e] < distance[baseEdge])) baseEdge = e;
  int worst = -1;
  for (int e = 0; e < 4; ++e)
    if (e != baseEdge && (worst < 0 || m.border[e] > m.border[worst])) worst = e;
  if (m.border[worst] > options_.edgeTolerance) {
    char share[32];
    std::snprintf(share, sizeof share, "%.1f%%", 100.0 * m.border[worst]);
    return fail("the flame touches the " + std::string(names[worst]) + " edge of the image (" + share +
                " of its intensity on the border); choose a wider --roi or a wider view");
  }
  return {};
}

SequencePose ShapeEstimator::pose(const std::vector<FrameMoments>& frames) {
  SequencePose p;
  if (frames.empty()) return p;
  cv::Point2d sum(0, 0);
  for (const auto& f : frames) sum += f.axis;
  // Frames whose skew pointed the wrong way (nearly symmetric flames) are re-aligned with the
  // majority before averaging.
  cv::Point2d aligned(0, 0);
  for (const auto& f : frames) aligned += (f.axis.dot(sum) >= 0 ? f.axis : -f.axis);
  const double n = std::hypot(aligned.x, aligned.y);
  p.axis = n > 0 ? aligned / n : cv::Point2d(0, -1);
  cv::Point2d base(0, 0);
  for (const auto& f : frames) {
    const cv::Point2d a = f.axis.dot(p.axis) >= 0 ? f.axis : -f.axis;
    base += f.centroid - (0.5 * kExtentPerSigma * f.sigmaAxis) * a;
  }
  p.base = base / static_cast<double>(frames.size());
  return p;
}

FlameShape ShapeEstimator::shape(const cv::Mat& work, int scale, const FrameMoments& m,
                                 const SequencePose& pose) const {
  const cv::Point2d a = pose.axis, n = pose.normal();
  const double sigma = std::sqrt(std::max(0.0, a.x * a.x * m.cxx + 2 * a.x * a.y * m.cxy + a.y * a.y * m.cyy));
  FlameShape s;
  // Tip = centroid + ½·√12·σ along the axis (uniform-extent model), measured from the fixed base.
  s.height = std::max((m.centroid - pose.base).dot(a) + 0.5 * kExtentPerSigma * sigma, 4.0 * scale);
  const int np = options_.np, nw = options_.nw;
  std::vector<double> pw(np, 0), pl(np, 0), ww(nw, 0), wl(nw, 0), wll(nw, 0);
  const float thr = static_cast<float>(options_.threshold * m.peak);
  cv::Mat flame;
  flameOnly(work, m.peak, flame);
  const double off = 0.5 * (scale - 1);
  // Slices cover [0, span·height): the moment height of a flame whose light tails off towards
  // the tip falls short of the visible tip, and the tip is where a puffing flame changes most.
  const double invH = 1.0 / (options_.sliceSpan * s.height);
  for (int y = 0; y < work.rows; ++y) {
    const float* row = flame.ptr<float>(y);
    const double py = y * scale + off - pose.base.y;
    for (int x = 0; x < work.cols; ++x) {
      if (row[x] < thr) continue;
      const double px = x * scale + off - pose.base.x;
      const double t = (px * a.x + py * a.y) * invH;
      if (t < 0.0 || t >= 1.0) continue;  // t: fraction of the sliced extent
      const double l = px * n.x + py * n.y, v = row[x];
      const int j = static_cast<int>(t * np), k = static_cast<int>(t * nw);
      pw[j] += v;
      pl[j] += v * l;
      ww[k] += v;
      wl[k] += v * l;
      wll[k] += v * l * l;
    }
  }
  // Each slice is normalised by its own moments: centre = m1/m0, width from the central m2/m0.
  // Empty slices (beyond a short tip) take the nearest measured slice's value.
  const double minMass = 1e-4 * m.mass;
  const double wmin = minWidth(s.height, scale);
  auto fill = [](std::vector<double>& v, const std::vector<bool>& ok, double fallback) {
    const int N = static_cast<int>(v.size());
    for (int i = 0; i < N; ++i) {
      if (ok[i]) continue;
      int best = -1;
      for (int d = 1; d < N && best < 0; ++d) {
        if (i - d >= 0 && ok[i - d])
          best = i - d;
        else if (i + d < N && ok[i + d])
          best = i + d;
      }
      v[i] = best >= 0 ? v[best] : fallback;
    }
  };
  s.path.assign(np, 0.0);
  std::vector<bool> okp(np), okw(nw);
  for (int j = 0; j < np; ++j) {
    okp[j] = pw[j] > minMass;
    if (okp[j]) s.path[j] = pl[j] / pw[j];
  }
  fill(s.path, okp, 0.0);
  s.width.assign(nw, wmin);
  for (int k = 0; k < nw; ++k) {
    okw[k] = ww[k] > minMass;
    if (okw[k]) {
      const double mu = wl[k] / ww[k];
      const double var = std::max(0.0, wll[k] / ww[k] - mu * mu);
      s.width[k] = std::max(wmin, kExtentPerSigma * std::sqrt(var));
    }
  }
  fill(s.width, okw, wmin);
  return s;
}

}  // namespace flame::model
