// HeldOut: a range view of a frame stream, the raw-frame PCA baseline, and the held-out comparison.
#include "core/model/HeldOut.h"

#include "core/model/Reconstructor.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>

namespace flame::model {

Status RangeFrameStream::read(std::size_t index, capture::Frame& out) {
  if (index >= count_)
    return fail(name() + ": frame " + std::to_string(index) + " is out of range (" + std::to_string(count_) +
                " frames)");
  return base_.read(first_ + index, out);
}

Result<FramePca> FramePca::fit(FrameStream& frames, const FrameConditioner& conditioner, int components) {
  const std::size_t T = frames.size();
  if (components < 1 || T < static_cast<std::size_t>(components) + 1)
    return fail(frames.name() + ": PCA with " + std::to_string(components) + " components needs at least " +
                std::to_string(components + 1) + " frames, but there are " + std::to_string(T));
  FLAME_TRY(conditioner.check(frames.width(), frames.height(), frames.name()));
  const cv::Size size = conditioner.outputSize(frames.width(), frames.height());
  const double bytes = static_cast<double>(size.area()) * static_cast<double>(T) * sizeof(float);
  if (bytes > static_cast<double>(kMaxBaselineBytes))
    return fail("holdout: the PCA baseline would hold " + std::to_string(T) + " frames of " +
                std::to_string(size.width) + "x" + std::to_string(size.height) + " (" +
                std::to_string(static_cast<long long>(bytes / (1 << 20))) + " MiB, more than " +
                std::to_string(kMaxBaselineBytes >> 20) + " MiB); fit fewer frames or crop with an ROI");
  FramePca p;
  p.width_ = size.width;
  p.height_ = size.height;
  const Eigen::Index P = static_cast<Eigen::Index>(size.area());
  Eigen::MatrixXf D(P, static_cast<Eigen::Index>(T));
  capture::Frame raw;
  cv::Mat f;
  for (std::size_t i = 0; i < T; ++i) {
    FLAME_TRY(frames.read(i, raw));
    FLAME_TRY(conditioner.apply(raw, f));
    cv::Mat col(size, CV_32F, D.col(static_cast<Eigen::Index>(i)).data());
    f.copyTo(col);
  }
  p.mean_ = D.rowwise().mean();
  D.colwise() -= p.mean_;
  const Eigen::MatrixXd G = (D.transpose() * D).cast<double>();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(G);
  if (solver.info() != Eigen::Success) return fail(frames.name() + ": the eigen-decomposition did not converge");
  p.basis_.resize(P, components);
  for (int k = 0; k < components; ++k) {
    const Eigen::Index col = static_cast<Eigen::Index>(T) - 1 - k;
    Eigen::VectorXf u = D * solver.eigenvectors().col(col).cast<float>();
    const float n = u.norm();
    // A component of zero variance (identical frames) contributes nothing.
    p.basis_.col(k) = n > 0 ? Eigen::VectorXf(u / n) : Eigen::VectorXf::Zero(P);
  }
  return p;
}

cv::Mat FramePca::reconstruct(const cv::Mat& conditioned) const {
  cv::Mat f;
  conditioned.convertTo(f, CV_32F);  // a new, continuous image
  Eigen::Map<const Eigen::VectorXf> v(f.ptr<float>(0), mean_.size());
  cv::Mat out(height_, width_, CV_32F);
  Eigen::Map<Eigen::VectorXf> r(out.ptr<float>(0), mean_.size());
  r = mean_ + basis_ * (basis_.transpose() * (v - mean_));
  return out;
}

nlohmann::json HeldOutComparison::toJson() const {
  return {{"train_frames", trainFrames}, {"test_frames", testFrames}, {"params", params},
          {"model", model.toJson()},     {"pca", pca.toJson()},       {"gain_db", gainDb()}};
}

std::string HeldOutComparison::table() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "held-out: fitted on %zu frames, %zu projected (%d parameters per frame)\n"
                "                         flame PSNR mean / worst   frame PSNR mean   NCC mean\n"
                "  flame model            %7.2f / %7.2f dB        %7.2f dB       %.4f\n"
                "  PCA of raw frames      %7.2f / %7.2f dB        %7.2f dB       %.4f\n"
                "  gain of the model      %+7.2f dB (flame region, mean)\n",
                trainFrames, testFrames, params, model.mean.psnrFlame, model.worst.psnrFlame, model.mean.psnrFrame,
                model.mean.ncc, pca.mean.psnrFlame, pca.worst.psnrFlame, pca.mean.psnrFrame, pca.mean.ncc, gainDb());
  return buf;
}

Result<std::size_t> heldOutTrainFrames(std::size_t T, double holdout, const ModelOptions& options,
                                       const std::string& name) {
  if (!(holdout > 0.0 && holdout <= 0.9)) {
    char text[64];
    std::snprintf(text, sizeof text, "%g", holdout);
    return fail(std::string("holdout: the held-out fraction must lie in (0, 0.9], got ") + text);
  }
  const auto test = static_cast<std::size_t>(std::floor(holdout * static_cast<double>(T)));
  const std::size_t train = T - test;
  const auto need = static_cast<std::size_t>(options.paramCount()) + 1;
  if (test < 1 || train < need)
    return fail("holdout: " + name + " gives " + std::to_string(T) + " frames; holding out " + std::to_string(test) +
                " leaves " + std::to_string(train) + " to fit, but the comparison needs " + std::to_string(need) +
                " to fit and at least 1 held out");
  return train;
}

Result<HeldOutComparison> compareHeldOut(FrameStream& frames, const FlameModel& model, std::size_t train,
                                         const FrameConditioner& conditioner) {
  const std::size_t T = frames.size();
  if (train < 1 || train >= T)
    return fail(frames.name() + ": " + std::to_string(train) + " of " + std::to_string(T) +
                " frames leaves none held out");
  RangeFrameStream trainStream(frames, 0, train);
  auto pca = FramePca::fit(trainStream, conditioner, model.paramCount());
  if (!pca) return std::move(pca).takeError();
  HeldOutComparison c;
  c.trainFrames = train;
  c.testFrames = T - train;
  c.params = model.paramCount();
  const int bits = frames.bitDepth();
  Reconstructor recon(model, frames, conditioner, /*useFitted=*/false);
  Reconstruction f;
  for (std::size_t i = train; i < T; ++i) {
    FLAME_TRY(recon.read(i, f));
    c.model.add(f.quality, i);
    c.pca.add(measureQuality(f.conditioned, pca->reconstruct(f.conditioned), bits), i);
  }
  c.model.finish();
  c.pca.finish();
  return c;
}

Result<HeldOutComparison> compareHeldOut(FrameStream& frames, const ModelOptions& options,
                                         const FrameConditioner& conditioner, double holdout,
                                         const FitProgress& progress) {
  auto train = heldOutTrainFrames(frames.size(), holdout, options, frames.name());
  if (!train) return std::move(train).takeError();
  RangeFrameStream trainStream(frames, 0, *train);
  auto model = FlameModel::fit(trainStream, options, conditioner, progress);
  if (!model) return std::move(model).takeError();
  return compareHeldOut(frames, *model, *train, conditioner);
}

}  // namespace flame::model
