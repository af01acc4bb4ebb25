// Tests of the refinement (analysis by synthesis) and of the held-out comparison with plain PCA: the refiner never
// worsens a fit, recovers a disturbed shape, and the baseline is a correct PCA.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <cmath>
#include <iostream>

#include "core/model/FlameModel.h"
#include "core/model/FrameStream.h"
#include "core/model/HeldOut.h"
#include "core/model/Quality.h"
#include "core/model/ShapeRefiner.h"
#include "tests/core/model/ModelTestSupport.h"
#include "tests/core/model/SyntheticFlame.h"

using namespace flame::model;
using flame::test::toFloat;

namespace {

double sse(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d = a - b;
  return d.dot(d);
}

// Claims a huge geometry and never reads: for refusals that must come before any frame is read.
class HugeStream : public FrameStream {
 public:
  std::size_t size() const override { return 600; }
  int width() const override { return 1000; }
  int height() const override { return 1000; }
  int bitDepth() const override { return 12; }
  std::string name() const override { return "huge.flrec"; }
  flame::Status read(std::size_t, flame::capture::Frame&) override { return flame::fail("huge.flrec: read"); }
};

}  // namespace

TEST(ShapeRefiner, RecoversADisturbedShapeAndNeverRaisesTheError) {
  flame::test::SyntheticFlame gen;
  const auto frames = gen.frames(0, 40);
  MatFrameStream stream(frames, 12);
  auto model = FlameModel::fit(stream, ModelOptions{});
  ASSERT_TRUE(model) << model.error();
  const ShapeRefiner refiner(model->options(), model->pose(), model->workScale(), model->intensityScale(),
                             model->mean(), model->eigenflames());
  const int np = model->options().np, nw = model->options().nw;
  for (int i : {3, 17, 31}) {
    const cv::Mat f = toFloat(frames[static_cast<std::size_t>(i)]);
    const Eigen::VectorXd fitted = model->params().row(i).transpose();
    Eigen::VectorXd x = fitted;
    x(0) *= 1.06;                                       // 6 % taller
    for (int j = 0; j < np; ++j) x(1 + j) += 2.0;       // 2 px to the right
    for (int k = 0; k < nw; ++k) x(1 + np + k) *= 1.1;  // 10 % wider
    const double before = sse(model->render(x), f), atFit = sse(model->render(fitted), f);
    refiner.refine(f, x);
    const double after = sse(model->render(x), f);
    std::cout << "frame " << i << ": squared error disturbed " << before << ", refined " << after << ", fitted "
              << atFit << "; height " << x(0) << " px (fitted " << fitted(0) << ")\n";
    EXPECT_LE(after, before);
    EXPECT_LT(after, 1.1 * atFit) << "the disturbed start converges back to the fit";
    EXPECT_NEAR(x(0), fitted(0), 0.02 * fitted(0));
    // Starting at the fit, a refinement has nothing left to gain.
    Eigen::VectorXd again = fitted;
    refiner.refine(f, again);
    EXPECT_LE(sse(model->render(again), f), atFit * (1 + 1e-6));
  }
}

TEST(FlameModel, RefinementLowersTheReconstructionError) {
  flame::test::SyntheticFlame gen;
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 40; ++k) {
    gen.tilt = 0.3 * std::sin(0.4 * k);
    frames.push_back(gen.frame(k));
  }
  MatFrameStream stream(frames, 12);
  auto quality = [&](int refine) {
    ModelOptions o;
    o.refine = refine;
    auto m = FlameModel::fit(stream, o);
    EXPECT_TRUE(m) << m.error();
    return flame::test::reconstructAll(*m, frames);
  };
  const QualitySummary moments = quality(0), refined = quality(ModelOptions{}.refine);
  std::cout << "fitted frames, flame-region PSNR: shape from the moments " << moments.mean.psnrFlame << " dB (worst "
            << moments.worst.psnrFlame << "), refined " << refined.mean.psnrFlame << " dB (worst "
            << refined.worst.psnrFlame << ")\n";
  EXPECT_GT(refined.mean.psnrFlame, moments.mean.psnrFlame + 1.0);
  EXPECT_GE(refined.worst.psnrFlame, moments.worst.psnrFlame);
  EXPECT_EQ(FlameModel::fitPasses(ModelOptions{}), 4);
  ModelOptions paper;
  paper.refine = 0;
  EXPECT_EQ(FlameModel::fitPasses(paper), 2);
}

TEST(HeldOut, RangeStreamReadsItsRangeOnly) {
  flame::test::SyntheticFlame gen;
  MatFrameStream all(gen.frames(0, 10), 12, "ten", {100, 101, 102, 103, 104, 105, 106, 107, 108, 109});
  RangeFrameStream range(all, 4, 3);
  EXPECT_EQ(range.size(), 3u);
  flame::capture::Frame f;
  ASSERT_TRUE(range.read(0, f));
  EXPECT_EQ(f.info.frameId, 104u);
  ASSERT_TRUE(range.read(2, f));
  EXPECT_EQ(f.info.frameId, 106u);
  auto bad = range.read(3, f);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("ten: frame 3 is out of range (3 frames)"), std::string::npos) << bad.error();
}

TEST(HeldOut, TrainFramesAreCheckedNamingTheOption) {
  const ModelOptions o;
  auto ok = heldOutTrainFrames(200, 0.2, o, "rec");
  ASSERT_TRUE(ok) << ok.error();
  EXPECT_EQ(*ok, 160u);
  for (double h : {0.0, -0.2, 0.95, std::nan("")}) {
    auto r = heldOutTrainFrames(200, h, o, "rec");
    ASSERT_FALSE(r) << h;
    EXPECT_NE(r.error().find("holdout: the held-out fraction must lie in (0, 0.9]"), std::string::npos) << r.error();
  }
  auto few = heldOutTrainFrames(30, 0.2, o, "short.flrec");  // 24 left, 27 needed
  ASSERT_FALSE(few);
  EXPECT_NE(few.error().find("short.flrec gives 30 frames"), std::string::npos) << few.error();
  auto none = heldOutTrainFrames(4, 0.2, o, "tiny");  // nothing held out
  ASSERT_FALSE(none);
}

// The baseline is an ordinary PCA: against a direct SVD of the centred frames, the same
// reconstruction; with T − 1 components a training frame comes back exactly.
TEST(HeldOut, BaselineIsThePcaOfTheRawFrames) {
  flame::test::SyntheticFlame gen;
  gen.width = 40;
  gen.height = 50;
  const auto frames = gen.frames(0, 12);
  MatFrameStream stream(frames, 12);
  auto pca = FramePca::fit(stream, FrameConditioner{}, 4);
  ASSERT_TRUE(pca) << pca.error();
  EXPECT_EQ(pca->components(), 4);
  const Eigen::Index P = 40 * 50;
  Eigen::MatrixXd D(P, 12);
  for (int i = 0; i < 12; ++i) {
    cv::Mat f = toFloat(frames[static_cast<std::size_t>(i)]);
    for (Eigen::Index p = 0; p < P; ++p) D(p, i) = f.ptr<float>(0)[p];
  }
  const Eigen::VectorXd mean = D.rowwise().mean();
  const Eigen::MatrixXd C = D.colwise() - mean;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(C, Eigen::ComputeThinU);
  const Eigen::MatrixXd U = svd.matrixU().leftCols(4);
  cv::Mat probe = toFloat(gen.frame(30));  // not a training frame
  Eigen::VectorXd v(P);
  for (Eigen::Index p = 0; p < P; ++p) v(p) = probe.ptr<float>(0)[p];
  const Eigen::VectorXd expected = mean + U * (U.transpose() * (v - mean));
  const cv::Mat got = pca->reconstruct(probe);
  double worst = 0;
  for (Eigen::Index p = 0; p < P; ++p) worst = std::max(worst, std::abs(got.ptr<float>(0)[p] - expected(p)));
  EXPECT_LT(worst, 0.05) << "largest difference from the SVD reconstruction, DN";
  auto full = FramePca::fit(stream, FrameConditioner{}, 11);
  ASSERT_TRUE(full) << full.error();
  EXPECT_LT(std::sqrt(sse(full->reconstruct(toFloat(frames[5])), toFloat(frames[5])) / P), 0.05);
}

TEST(HeldOut, BaselineRefusesTooFewFramesAndTooMuchMemory) {
  flame::test::SyntheticFlame gen;
  MatFrameStream five(gen.frames(0, 5), 12, "five.flrec");
  auto r = FramePca::fit(five, FrameConditioner{}, 26);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("five.flrec: PCA with 26 components needs at least 27 frames"), std::string::npos)
      << r.error();
  HugeStream huge;
  auto m = FramePca::fit(huge, FrameConditioner{}, 26);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().find("holdout: the PCA baseline would hold 600 frames of 1000x1000"), std::string::npos)
      << m.error();
}

TEST(HeldOut, ComparisonCountsItsFramesAndNamesABadHeldOutFrame) {
  flame::test::SyntheticFlame gen;
  auto frames = gen.frames(0, 40);
  MatFrameStream stream(frames, 12, "run.flrec");
  auto c = compareHeldOut(stream, ModelOptions{}, FrameConditioner{}, 0.25);
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->trainFrames, 30u);
  EXPECT_EQ(c->testFrames, 10u);
  EXPECT_EQ(c->params, 26);
  EXPECT_EQ(c->model.frames, 10u);
  EXPECT_EQ(c->pca.frames, 10u);
  EXPECT_NE(c->table().find("PCA of raw frames"), std::string::npos);
  EXPECT_NEAR(c->toJson()["gain_db"].get<double>(), c->model.mean.psnrFlame - c->pca.mean.psnrFlame, 1e-9);
  // A black frame among the held-out ones is named, as fit names a bad fitted frame.
  frames[36] = cv::Mat(frames[36].size(), CV_16U, cv::Scalar(0));
  MatFrameStream withBlack(frames, 12, "run.flrec");
  auto b = compareHeldOut(withBlack, ModelOptions{}, FrameConditioner{}, 0.25);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().find("run.flrec: frame 36 (id 36)"), std::string::npos) << b.error();
}
