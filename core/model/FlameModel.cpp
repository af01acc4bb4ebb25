// FlameModel: two streamed passes (moments → pose; shape → normalised images), PCA of the normalised images, projection
// and rendering.
#include "core/model/FlameModel.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <numeric>
#include <thread>

#include "capture/FileIo.h"
#include "core/model/ShapeRefiner.h"
#include "core/model/ShapeWarp.h"

namespace flame::model {

Result<std::string> ModelSource::pathOf(const std::string& key, const std::string& option) const {
  const std::string& value = key == "recording"   ? recording
                             : key == "selection" ? selection
                             : key == "mask"      ? mask
                                                  : dark;
  if (file.empty()) return value;
  return capture::pathInFile(file, "source." + key, value, option);
}

namespace {

using FrameFn = std::function<Status(std::size_t index, uint64_t frameId, const cv::Mat& work)>;

// Reads are serialised (a FrameSequence is single-reader); conditioning, downsampling and the
// per-frame work run on `threads` threads. An error stops every thread from taking a new frame;
// the frames already taken finish, so the error reported is always that of the lowest failing
// frame, whatever the number of threads.
Status forEachFrame(FrameStream& frames, const FrameConditioner& conditioner, int scale, int threads, int pass,
                    const FitProgress& progress, const FrameFn& fn) {
  const std::size_t n = frames.size();
  std::mutex readMutex, errorMutex;
  std::size_t next = 0;
  std::atomic<std::size_t> done{0};
  std::atomic<bool> failed{false};
  Status firstError;
  std::size_t firstIndex = n;
  auto worker = [&] {
    capture::Frame raw;
    cv::Mat conditioned, work;
    while (!failed.load()) {
      std::size_t i = 0;
      Status s;
      {
        std::lock_guard lock(readMutex);
        if (next >= n) return;
        i = next++;
        s = frames.read(i, raw);
      }
      const uint64_t id = raw.info.frameId;
      if (s) {
        s = conditioner.apply(raw, conditioned);
        if (s) {
          downsample(conditioned, scale, work);
          s = fn(i, id, work);
        }
      }
      if (!s) {
        std::lock_guard lock(errorMutex);
        failed = true;
        if (i < firstIndex) {
          firstIndex = i;
          firstError = frameError(frames, i, id, s.error());
        }
        return;
      }
      const std::size_t d = ++done;
      if (progress) {
        std::lock_guard lock(errorMutex);
        progress(pass, d, n);
      }
    }
  };
  const int t = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), std::max<std::size_t>(n, 1)));
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  return failed ? firstError : Status{};
}

}  // namespace

std::vector<std::string> FlameModel::paramNames() const {
  std::vector<std::string> names{"height"};
  for (int i = 0; i < options_.np; ++i) names.push_back("path_" + std::to_string(i));
  for (int i = 0; i < options_.nw; ++i) names.push_back("width_" + std::to_string(i));
  for (int i = 0; i < options_.ne; ++i) names.push_back("eigen_" + std::to_string(i));
  return names;
}

Result<FlameModel> FlameModel::fit(FrameStream& frames, const ModelOptions& options,
                                   const FrameConditioner& conditioner, const FitProgress& progress) {
  FLAME_TRY(options.check());
  const std::size_t T = frames.size();
  if (T < static_cast<std::size_t>(options.ne) + 1)
    return fail("ne: " + std::to_string(options.ne) + " eigenflames need at least " + std::to_string(options.ne + 1) +
                " frames, but " + frames.name() + " gives " + std::to_string(T));
  if (!capture::isSupportedBitDepth(frames.bitDepth()))
    return fail(frames.name() + ": unsupported bit depth " + std::to_string(frames.bitDepth()));
  FLAME_TRY(conditioner.check(frames.width(), frames.height(), frames.name()));
  const cv::Size size = conditioner.outputSize(frames.width(), frames.height());

  FlameModel m;
  m.options_ = options;
  m.width_ = size.width;
  m.height_ = size.height;
  m.bitDepth_ = frames.bitDepth();
  m.workScale_ = options.workScaleFor(size.width, size.height);
  m.source_.roi = conditioner.roi();
  const double fullScale = std::ldexp(1.0, m.bitDepth_) - 1.0;
  const ShapeEstimator estimator(options);

  // Pass 1: moments of every frame → the sequence pose and intensity scale.
  std::vector<FrameMoments> moments(T);
  m.frameIds_.assign(T, 0);
  FLAME_TRY(forEachFrame(frames, conditioner, m.workScale_, options.threads, 1, progress,
                         [&](std::size_t i, uint64_t id, const cv::Mat& work) -> Status {
                           if (work.cols < 8 || work.rows < 8) return fail("the frame is too small to fit");
                           auto r = estimator.moments(work, m.workScale_, fullScale);
                           if (!r) return std::move(r).takeError();
                           moments[i] = *r;
                           m.frameIds_[i] = id;
                           return {};
                         }));
  m.pose_ = ShapeEstimator::pose(moments);
  // Borders are judged against the sequence's base (ShapeEstimator::checkBorders); the lowest
  // frame that fails is named, as for any other error of a pass.
  for (std::size_t i = 0; i < T; ++i)
    if (Status s = estimator.checkBorders(moments[i], m.pose_); !s)
      return frameError(frames, i, m.frameIds_[i], s.error());
  double peakSum = 0;
  for (const auto& mo : moments) peakSum += mo.peak;
  m.intensityScale_ = peakSum / static_cast<double>(T);

  // Pass 2: shape parameters and the normalised image of every frame, straight into the PCA
  // data matrix (one column per frame; only these small images are held, never the frames).
  const int P = options.gridWidth * options.gridHeight;
  Eigen::MatrixXf D(P, static_cast<Eigen::Index>(T));
  m.params_ = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(T), options.paramCount());
  const float invScale = static_cast<float>(1.0 / m.intensityScale_);
  FLAME_TRY(forEachFrame(frames, conditioner, m.workScale_, options.threads, 2, progress,
                         [&](std::size_t i, uint64_t, const cv::Mat& work) -> Status {
                           const FlameShape shape = estimator.shape(work, m.workScale_, moments[i], m.pose_);
                           const auto row = static_cast<Eigen::Index>(i);
                           m.params_(row, 0) = shape.height;
                           for (int j = 0; j < options.np; ++j) m.params_(row, 1 + j) = shape.path[j];
                           for (int k = 0; k < options.nw; ++k) m.params_(row, 1 + options.np + k) = shape.width[k];
                           cv::Mat canon(options.gridHeight, options.gridWidth, CV_32F, D.col(row).data());
                           ShapeWarp(options, m.pose_, shape, m.workScale_).normalise(work, canon);
                           canon *= invScale;
                           return {};
                         }));

  FLAME_TRY(m.computeEigenflames(D, frames.name()));
  if (options.refine == 0) return m;

  // Refinement (docs/flame-model.md, "Refinement"). Pass 3: each frame's shape refined against
  // the first eigenflames, and normalised again with it: better-aligned images give sharper
  // eigenflames. Pass 4: every frame's x exactly as project() computes it for a new frame.
  FLAME_TRY(forEachFrame(frames, conditioner, m.workScale_, options.threads, 3, progress,
                         [&](std::size_t i, uint64_t, const cv::Mat& work) -> Status {
                           const Eigen::VectorXd x = m.paramsOf(work, moments[i]);
                           cv::Mat canon(options.gridHeight, options.gridWidth, CV_32F,
                                         D.col(static_cast<Eigen::Index>(i)).data());
                           ShapeWarp(options, m.pose_, m.shapeOf(x), m.workScale_).normalise(work, canon);
                           canon *= invScale;
                           return {};
                         }));
  FLAME_TRY(m.computeEigenflames(D, frames.name()));
  FLAME_TRY(forEachFrame(frames, conditioner, m.workScale_, options.threads, 4, progress,
                         [&](std::size_t i, uint64_t, const cv::Mat& work) -> Status {
                           m.params_.row(static_cast<Eigen::Index>(i)) = m.paramsOf(work, moments[i]).transpose();
                           return {};
                         }));
  return m;
}

Status FlameModel::computeEigenflames(Eigen::MatrixXf& D, const std::string& name) {
  const ModelOptions& options = options_;
  const Eigen::Index T = D.cols();
  const Eigen::Index P = D.rows();
  // Eigenflames through the T × T Gram matrix (T ≪ pixels). D is centred in place.
  const Eigen::VectorXf mean = D.rowwise().mean();
  D.colwise() -= mean;
  const Eigen::MatrixXd G = (D.transpose() * D).cast<double>();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(G);
  if (solver.info() != Eigen::Success) return fail(name + ": the eigen-decomposition did not converge");
  const Eigen::VectorXd lambda = solver.eigenvalues();  // ascending
  const double total = std::max(lambda.sum(), 0.0);
  mean_ = cv::Mat(options.gridHeight, options.gridWidth, CV_32F);
  std::copy(mean.data(), mean.data() + P, mean_.ptr<float>(0));
  eigenflames_.clear();
  eigenvalues_.clear();
  explained_.clear();
  const double denom = static_cast<double>(T > 1 ? T - 1 : 1);
  for (int e = 0; e < options.ne; ++e) {
    const Eigen::Index k = T - 1 - e;
    const double l = std::max(lambda(k), 0.0);
    cv::Mat ef = cv::Mat::zeros(options.gridHeight, options.gridWidth, CV_32F);
    Eigen::Map<Eigen::VectorXf> u(ef.ptr<float>(0), P);
    // Components below rounding noise (identical frames) stay zero rather than amplifying noise.
    if (l > 1e-9 * std::max(total, 1e-30)) {
      u = (D * solver.eigenvectors().col(k).cast<float>()) / static_cast<float>(std::sqrt(l));
      u.normalize();
    }
    const Eigen::VectorXf coeff = D.transpose() * u;
    for (Eigen::Index t = 0; t < T; ++t) params_(t, 1 + options.np + options.nw + e) = coeff(t);
    eigenflames_.push_back(ef);
    eigenvalues_.push_back(l / denom);
    explained_.push_back(total > 0 ? l / total : 0.0);
  }
  return {};
}

Eigen::VectorXd FlameModel::paramsOf(const cv::Mat& work, const FrameMoments& mo) const {
  const ShapeEstimator estimator(options_);
  const FlameShape shape = estimator.shape(work, workScale_, mo, pose_);
  Eigen::VectorXd x(paramCount());
  x(0) = shape.height;
  for (int j = 0; j < options_.np; ++j) x(1 + j) = shape.path[j];
  for (int k = 0; k < options_.nw; ++k) x(1 + options_.np + k) = shape.width[k];
  cv::Mat canon;
  ShapeWarp(options_, pose_, shape, workScale_).normalise(work, canon);
  canon *= 1.0 / intensityScale_;
  canon -= mean_;
  for (int e = 0; e < options_.ne; ++e) x(1 + options_.np + options_.nw + e) = canon.dot(eigenflames_[e]);
  if (options_.refine > 0)
    ShapeRefiner(options_, pose_, workScale_, intensityScale_, mean_, eigenflames_).refine(work, x);
  return x;
}

FlameShape FlameModel::shapeOf(const Eigen::VectorXd& x) const {
  assert(x.size() == paramCount());
  FlameShape s;
  s.height = x(0);
  s.path.resize(options_.np);
  s.width.resize(options_.nw);
  for (int j = 0; j < options_.np; ++j) s.path[j] = x(1 + j);
  for (int k = 0; k < options_.nw; ++k) s.width[k] = x(1 + options_.np + k);
  return s;
}

Result<Eigen::VectorXd> FlameModel::project(const cv::Mat& conditioned) const {
  if (conditioned.empty()) return fail("the frame is empty");
  if (conditioned.cols != width_ || conditioned.rows != height_)
    return fail("the frame is " + std::to_string(conditioned.cols) + "x" + std::to_string(conditioned.rows) +
                " but the model was fitted on " + std::to_string(width_) + "x" + std::to_string(height_));
  cv::Mat f32, work;
  conditioned.convertTo(f32, CV_32F);
  downsample(f32, workScale_, work);
  const ShapeEstimator estimator(options_);
  auto mo = estimator.moments(work, workScale_, std::ldexp(1.0, bitDepth_) - 1.0);
  if (!mo) return std::move(mo).takeError();
  FLAME_TRY(estimator.checkBorders(*mo, pose_));
  return paramsOf(work, *mo);
}

void FlameModel::canonical(const Eigen::VectorXd& x, cv::Mat& out) const {
  mean_.copyTo(out);
  const int base = 1 + options_.np + options_.nw;
  for (int e = 0; e < options_.ne; ++e) cv::scaleAdd(eigenflames_[e], x(base + e), out, out);
}

void FlameModel::render(const Eigen::VectorXd& x, cv::Mat& out) const {
  assert(out.rows == height_ && out.cols == width_ && (out.type() == CV_32F || out.type() == CV_16U));
  cv::Mat canon;
  canonical(x, canon);
  ShapeWarp(options_, pose_, shapeOf(x), workScale_)
      .render(canon, intensityScale_, out, std::ldexp(1.0, bitDepth_) - 1.0);
}

cv::Mat FlameModel::render(const Eigen::VectorXd& x) const {
  cv::Mat out(height_, width_, CV_32F);
  render(x, out);
  return out;
}

Result<FlameModel> FlameModel::blendAppearance(const FlameModel& a, const FlameModel& b, double w,
                                               std::vector<int>* flipped) {
  if (!(w >= 0.0 && w <= 1.0)) return fail("--blend: the weight must lie in [0, 1]");
  const ModelOptions& oa = a.options_;
  const ModelOptions& ob = b.options_;
  if (oa.np != ob.np || oa.nw != ob.nw || oa.ne != ob.ne)
    return fail("--blend: the models differ in Np/Nw/Ne (" + std::to_string(oa.np) + "/" + std::to_string(oa.nw) + "/" +
                std::to_string(oa.ne) + " against " + std::to_string(ob.np) + "/" + std::to_string(ob.nw) + "/" +
                std::to_string(ob.ne) + ")");
  if (a.width_ != b.width_ || a.height_ != b.height_)
    return fail("--blend: the models' frames differ in size (" + std::to_string(a.width_) + "x" +
                std::to_string(a.height_) + " against " + std::to_string(b.width_) + "x" + std::to_string(b.height_) +
                ")");
  if (oa.gridWidth != ob.gridWidth || oa.gridHeight != ob.gridHeight || a.workScale_ != b.workScale_)
    return fail("--blend: the models use different canonical grids or working scales");
  if (a.bitDepth_ != b.bitDepth_) return fail("--blend: the models differ in bit depth");
  FlameModel m = a;
  // cv::Mat copies share pixels: give the blend its own before writing into it.
  m.mean_ = cv::Mat();
  for (cv::Mat& e : m.eigenflames_) e = cv::Mat();
  std::vector<int> flips(a.eigenflames_.size(), 1);
  cv::addWeighted(a.mean_, 1.0 - w, b.mean_, w, 0.0, m.mean_);
  for (size_t i = 0; i < a.eigenflames_.size(); ++i) {
    if (a.eigenflames_[i].dot(b.eigenflames_[i]) < 0) flips[i] = -1;
    cv::addWeighted(a.eigenflames_[i], 1.0 - w, b.eigenflames_[i], w * flips[i], 0.0, m.eigenflames_[i]);
    m.eigenvalues_[i] = (1.0 - w) * a.eigenvalues_[i] + w * b.eigenvalues_[i];
    m.explained_[i] = (1.0 - w) * a.explained_[i] + w * b.explained_[i];
  }
  m.pose_.base = a.pose_.base * (1.0 - w) + b.pose_.base * w;
  cv::Point2d axis = a.pose_.axis * (1.0 - w) + b.pose_.axis * w;
  const double len = std::hypot(axis.x, axis.y);
  m.pose_.axis = len > 1e-9 ? axis / len : a.pose_.axis;
  m.intensityScale_ = (1.0 - w) * a.intensityScale_ + w * b.intensityScale_;
  m.dynamics_.reset();
  if (flipped) *flipped = flips;
  return m;
}

}  // namespace flame::model
