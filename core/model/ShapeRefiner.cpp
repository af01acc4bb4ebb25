// ShapeRefiner: Levenberg–Marquardt on the 26 parameters of one frame against its working image.
#include "core/model/ShapeRefiner.h"

#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "core/model/ShapeWarp.h"

namespace flame::model {

namespace {
// Pixels of the refined region above which the frame is refined on a coarser image.
constexpr double kMaxRefinePixels = 6000.0;
}  // namespace

ShapeRefiner::ShapeRefiner(const ModelOptions& options, const SequencePose& pose, int scale, double intensityScale,
                           const cv::Mat& mean, const std::vector<cv::Mat>& eigenflames)
    : o_(options), pose_(pose), scale_(scale), intensity_(intensityScale), mean_(mean), eigen_(eigenflames) {}

void ShapeRefiner::clampShape(Eigen::VectorXd& x) const {
  x(0) = std::max(x(0), 4.0 * scale_);
  const double wmin = ShapeEstimator::minWidth(x(0), scale_);
  for (int k = 0; k < o_.nw; ++k) x(1 + o_.np + k) = std::max(x(1 + o_.np + k), wmin);
}

void ShapeRefiner::renderWork(const Eigen::VectorXd& x, const cv::Mat& canon, double intensity, int scale,
                              cv::Point origin, cv::Mat& out) const {
  // The same shape in the pixels of the refined image: its pixel j sits over frame pixels
  // [j·s, (j+1)·s), so frame coordinate p ↦ (p − (s − 1)/2) / s − origin. ShapeWarp's width floor
  // scales with it (minWidth).
  const double inv = 1.0 / scale, off = 0.5 * (scale - 1);
  SequencePose pose;
  pose.axis = pose_.axis;
  pose.base = (pose_.base - cv::Point2d(off, off)) * inv - cv::Point2d(origin);
  FlameShape s;
  s.height = x(0) * inv;
  s.path.resize(static_cast<std::size_t>(o_.np));
  s.width.resize(static_cast<std::size_t>(o_.nw));
  for (int j = 0; j < o_.np; ++j) s.path[static_cast<std::size_t>(j)] = x(1 + j) * inv;
  for (int k = 0; k < o_.nw; ++k) s.width[static_cast<std::size_t>(k)] = x(1 + o_.np + k) * inv;
  ShapeWarp(o_, pose, s, 1).render(canon, intensity, out, 1e30);
}

double ShapeRefiner::refine(const cv::Mat& work, Eigen::VectorXd& x) const {
  const int nShape = 1 + o_.np + o_.nw, ne = o_.ne, n = nShape + ne;
  clampShape(x);
  cv::Mat canon;
  auto canonical = [&](const Eigen::VectorXd& v) {
    mean_.copyTo(canon);
    for (int e = 0; e < ne; ++e) cv::scaleAdd(eigen_[static_cast<std::size_t>(e)], v(nShape + e), canon, canon);
  };

  // The region compared: where the frame or the starting rendering has light, with a margin for
  // the shape to move into. Outside it both are dark and the error does not depend on x.
  cv::Mat rendered(work.size(), CV_32F);
  canonical(x);
  renderWork(x, canon, intensity_, scale_, {0, 0}, rendered);
  double peak = 0;
  cv::minMaxLoc(work, nullptr, &peak);
  const float thr = static_cast<float>(o_.threshold * peak);
  cv::Rect box = cv::boundingRect((work > thr) | (rendered > thr));
  if (box.empty()) return 0.0;
  const int margin = std::max(2, static_cast<int>(0.15 * std::max(box.width, box.height)));
  box = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
        cv::Rect(0, 0, work.cols, work.rows);
  // A large flame is refined on a coarser image (area averaging, as the working image itself),
  // so that the cost per frame stays bounded whatever the camera's resolution.
  const int k = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(box.area()) / kMaxRefinePixels))));
  cv::Mat target2d;
  if (k > 1) {
    box.x -= box.x % k;
    box.y -= box.y % k;
    box.width = std::min(box.width + k - 1, work.cols - box.x) / k * k;
    box.height = std::min(box.height + k - 1, work.rows - box.y) / k * k;
    cv::resize(work(box), target2d, cv::Size(box.width / k, box.height / k), 0, 0, cv::INTER_AREA);
  } else {
    target2d = work(box).clone();
  }
  const int scale = scale_ * k;
  const cv::Point origin(box.x / k, box.y / k);
  const cv::Size size = target2d.size();
  const Eigen::Index N = static_cast<Eigen::Index>(size.area());
  cv::Mat probe(size, CV_32F);
  rendered.create(size, CV_32F);
  // Rendered images are continuous size.width × size.height blocks; map them as vectors.
  auto vec = [N](cv::Mat& m) { return Eigen::Map<Eigen::VectorXf>(m.ptr<float>(0), N); };
  const Eigen::VectorXf target = vec(target2d);
  Eigen::VectorXf model(N), trial(N), r(N);
  auto costOf = [&](const Eigen::VectorXd& v, Eigen::VectorXf& renderedOut) {
    canonical(v);
    renderWork(v, canon, intensity_, scale, origin, rendered);
    renderedOut = vec(rendered);
    return static_cast<double>((target - renderedOut).squaredNorm());
  };

  double cost = costOf(x, model);
  // Forward-difference steps in frame pixels: a quarter of a refined pixel for path and width,
  // half a refined pixel for the height.
  std::vector<double> delta(static_cast<std::size_t>(nShape), 0.25 * scale);
  delta[0] = 0.5 * scale;
  Eigen::MatrixXf J(N, n);
  double lambda = 1e-3;
  for (int it = 0; it < o_.refine; ++it) {
    r = target - model;
    for (int j = 0; j < nShape; ++j) {
      Eigen::VectorXd v = x;
      v(j) += delta[static_cast<std::size_t>(j)];
      // Only the shape changes: the canonical image stays.
      renderWork(v, canon, intensity_, scale, origin, probe);
      J.col(j) = (vec(probe) - model) / static_cast<float>(delta[static_cast<std::size_t>(j)]);
    }
    for (int e = 0; e < ne; ++e) {
      renderWork(x, eigen_[static_cast<std::size_t>(e)], intensity_, scale, origin, probe);
      J.col(nShape + e) = vec(probe);
    }
    const Eigen::MatrixXd JtJ = (J.transpose() * J).cast<double>();
    const Eigen::VectorXd Jtr = (J.transpose() * r).cast<double>();
    // Levenberg–Marquardt: damp along the curvature's diagonal; retry with more damping until a
    // step lowers the error (at most four times per iteration).
    bool stepped = false, converged = false;
    for (int attempt = 0; attempt < 4 && !stepped; ++attempt) {
      Eigen::MatrixXd A = JtJ;
      for (int d = 0; d < n; ++d) A(d, d) += lambda * std::max(JtJ(d, d), 1e-12);
      const Eigen::VectorXd step = A.ldlt().solve(Jtr);
      if (!step.allFinite()) {
        lambda *= 10.0;
        continue;
      }
      Eigen::VectorXd candidate = x + step;
      clampShape(candidate);
      const double c = costOf(candidate, trial);
      if (c < cost) {
        converged = c > cost * (1.0 - 1e-5);
        x = candidate;
        model.swap(trial);
        cost = c;
        lambda = std::max(lambda / 3.0, 1e-7);
        stepped = true;
      } else {
        lambda *= 4.0;
      }
    }
    if (!stepped || converged) break;
  }
  return cost;
}

}  // namespace flame::model
