// Tests of FlameModel: fit, reconstruction accuracy (printed), held-out comparison with plain PCA, bad input.
#include <gtest/gtest.h>

#include <iostream>

#include "core/model/FlameModel.h"
#include "core/model/FrameStream.h"
#include "core/model/HeldOut.h"
#include "core/model/Quality.h"
#include "core/model/ShapeEstimator.h"
#include "tests/core/model/ModelTestSupport.h"
#include "tests/core/model/SyntheticFlame.h"

using namespace flame::model;
using flame::test::reconstructAll;
using flame::test::toFloat;

TEST(FlameModel, FitsASwayingFlameWithThirtyDbInTheFlameRegion) {
  flame::test::SyntheticFlame gen;
  const auto frames = gen.frames(0, 60);
  MatFrameStream stream(frames, 12, "synthetic");
  auto model = FlameModel::fit(stream, ModelOptions{});
  ASSERT_TRUE(model) << model.error();
  EXPECT_EQ(model->params().rows(), 60);
  EXPECT_EQ(model->params().cols(), 26);
  EXPECT_EQ(model->paramNames().size(), 26u);
  const QualitySummary q = reconstructAll(*model, frames);
  std::cout << "synthetic swaying flame, 26 parameters, 60 frames:\n" << q.table();
  double explained = 0;
  for (double e : model->explainedVariance()) explained += e;
  std::cout << "explained variance of 5 eigenflames: " << explained << "\n";
  ::testing::Test::RecordProperty("psnr_flame_mean_db", std::to_string(q.mean.psnrFlame));
  EXPECT_GE(q.mean.psnrFlame, 30.0);
  EXPECT_GE(q.worst.psnrFlame, 27.0);
  EXPECT_GT(q.mean.ncc, 0.98);
  // The eigenvalues come sorted, largest first.
  for (std::size_t i = 1; i < model->eigenvalues().size(); ++i)
    EXPECT_GE(model->eigenvalues()[i - 1], model->eigenvalues()[i]);
}

TEST(FlameModel, ProjectOfAFittedFrameGivesItsParameters) {
  flame::test::SyntheticFlame gen;
  const auto frames = gen.frames(0, 30);
  MatFrameStream stream(frames, 12);
  auto model = FlameModel::fit(stream, ModelOptions{});
  ASSERT_TRUE(model) << model.error();
  auto x = model->project(toFloat(frames[7]));
  ASSERT_TRUE(x) << x.error();
  const Eigen::VectorXd fitted = model->params().row(7).transpose();
  EXPECT_LT((*x - fitted).norm(), 1e-3 * fitted.norm());
}

TEST(FlameModel, ThreadsDoNotChangeTheResult) {
  flame::test::SyntheticFlame gen;
  const auto frames = gen.frames(0, 20);
  MatFrameStream stream(frames, 12);
  ModelOptions one;
  one.threads = 1;
  ModelOptions two;
  two.threads = 2;
  auto a = FlameModel::fit(stream, one);
  auto b = FlameModel::fit(stream, two);
  ASSERT_TRUE(a && b);
  // Shape columns are computed per frame and must agree exactly.
  EXPECT_EQ((a->params().leftCols(21) - b->params().leftCols(21)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(FlameModel, RendersSixteenBitFramesWithinTheBitDepth) {
  flame::test::SyntheticFlame gen;
  MatFrameStream stream(gen.frames(0, 12), 12);
  ModelOptions o;
  o.ne = 3;
  auto model = FlameModel::fit(stream, o);
  ASSERT_TRUE(model) << model.error();
  Eigen::VectorXd x = model->params().row(0).transpose();
  x.tail(3) *= 50.0;  // an extreme appearance must still clamp to 12 bits
  cv::Mat out(model->height(), model->width(), CV_16U);
  model->render(x, out);
  double maxV = 0;
  cv::minMaxLoc(out, nullptr, &maxV);
  EXPECT_LE(maxV, 4095.0);
  EXPECT_GT(maxV, 0.0);
}

// The dynamic-textures baseline (PCA of the raw frames with as many components as the model has
// parameters) on a flame leaning from side to side about its burner (up to ~0.7 rad), as a flame
// in a gusty draught does. The fixtures' figures are in tests/cli/model_cli_test.cpp.
TEST(FlameModel, BeatsPlainPcaOnHeldOutFramesOfALeaningFlameByThreeDb) {
  flame::test::SyntheticFlame gen;
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 100; ++k) {
    gen.tilt = 0.44 * std::sin(2 * M_PI * 0.37 * k / 25.0) + 0.264 * std::sin(2 * M_PI * 1.13 * k / 25.0 + 0.5);
    frames.push_back(gen.frame(k));
  }
  MatFrameStream stream(frames, 12);
  auto c = compareHeldOut(stream, ModelOptions{}, FrameConditioner{}, 0.2);
  ASSERT_TRUE(c) << c.error();
  std::cout << "leaning synthetic flame, last 20 of 100 frames:\n" << c->table();
  ::testing::Test::RecordProperty("heldout_model_db", std::to_string(c->model.mean.psnrFlame));
  ::testing::Test::RecordProperty("heldout_pca_db", std::to_string(c->pca.mean.psnrFlame));
  EXPECT_GE(c->gainDb(), 3.0);
}

TEST(FlameModel, FewerFramesThanEigenflamesPlusOneIsRefused) {
  flame::test::SyntheticFlame gen;
  MatFrameStream stream(gen.frames(0, 5), 12, "short.flrec");
  auto r = FlameModel::fit(stream, ModelOptions{});
  ASSERT_FALSE(r);
  // The library names the field; flamectl maps it to --ne.
  EXPECT_EQ(r.error().rfind("ne: ", 0), 0u) << r.error();
  EXPECT_EQ(r.error().find("--"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("short.flrec"), std::string::npos) << r.error();
}

TEST(FlameModel, BlackFrameIsRefusedNamingTheFrame) {
  flame::test::SyntheticFlame gen;
  auto frames = gen.frames(0, 10);
  frames[4] = cv::Mat(frames[4].size(), CV_16U, cv::Scalar(3));
  MatFrameStream stream(frames, 12, "dark.flrec", {100, 101, 102, 103, 104, 105, 106, 107, 108, 109});
  auto r = FlameModel::fit(stream, ModelOptions{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("dark.flrec: frame 4 (id 104)"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("black frame"), std::string::npos) << r.error();
}

TEST(FlameModel, EmptyFrameIsRefused) {
  flame::test::SyntheticFlame gen;
  auto frames = gen.frames(0, 10);
  frames[2] = cv::Mat();
  MatFrameStream stream(frames, 12, "holes.flrec");
  auto r = FlameModel::fit(stream, ModelOptions{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("holes.flrec: frame 2"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("empty"), std::string::npos) << r.error();
}

TEST(FlameModel, FlameTouchingTheEdgeIsRefused) {
  flame::test::SyntheticFlame gen;
  auto frames = gen.frames(0, 10);
  for (auto& f : frames) f = f(cv::Rect(60, 0, 100, 200)).clone();  // the left side cut off
  // Every frame is bad: whatever the number of threads, the first frame is the one named.
  for (int threads : {1, 2, 4, 8}) {
    MatFrameStream stream(frames, 12, "cut.flrec");
    ModelOptions options;
    options.threads = threads;
    auto r = FlameModel::fit(stream, options);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().find("cut.flrec: frame 0 "), std::string::npos) << threads << " threads: " << r.error();
    EXPECT_NE(r.error().find("touches the left edge"), std::string::npos) << r.error();
  }
}

// A flame curled over into a hook is brightest at the top, so its own third moment points its
// tip down. The burner is the scene's: the sequence's pose decides which border the base may
// rest on, and the hooked frame is fitted, not refused for touching the bottom border.
TEST(FlameModel, AHookedFrameStillRestsOnTheSequencesBurner) {
  flame::test::SyntheticFlame gen;
  auto frames = gen.frames(0, 12);
  for (auto& f : frames) f = f(cv::Rect(0, 0, 160, 172)).clone();  // the burner below the view
  cv::Mat hooked = toFloat(frames[5]);
  for (int y = 0; y < hooked.rows; ++y) hooked.row(y) *= std::exp(3.0 * (171 - y) / 120.0) / std::exp(3.0);
  hooked.convertTo(frames[5], CV_16U);
  ShapeEstimator est(ModelOptions{});
  auto own = est.moments(toFloat(frames[5]), 1, 4095);
  ASSERT_TRUE(own) << own.error();
  ASSERT_GT(own->axis.y, 0.0) << "the hooked frame's own skew points its tip down";
  EXPECT_FALSE(est.checkBorders(*own, ShapeEstimator::pose({*own}))) << "judged by its own pose, it would be refused";
  MatFrameStream stream(frames, 12, "hook.flrec");
  auto model = FlameModel::fit(stream, ModelOptions{});
  ASSERT_TRUE(model) << model.error();
  EXPECT_LT(model->pose().axis.y, -0.9);
}

TEST(FlameModel, RoiThatDoesNotFitIsRefused) {
  flame::test::SyntheticFlame gen;
  MatFrameStream stream(gen.frames(0, 10), 12, "rec.flrec");
  FrameConditioner cond(flame::capture::Roi{100, 0, 100, 100}, cv::Mat());
  auto r = FlameModel::fit(stream, ModelOptions{}, cond);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().rfind("roi: ", 0), 0u) << r.error();
}

TEST(FrameConditioner, MaskZeroesWhatItLeavesOutBeforeTheCrop) {
  cv::Mat image(20, 30, CV_16UC1, cv::Scalar(500));
  cv::Mat dark(20, 30, CV_32F, cv::Scalar(100));
  cv::Mat mask(20, 30, CV_8UC1, cv::Scalar(255));
  mask(cv::Rect(5, 2, 4, 3)).setTo(0);
  FrameConditioner cond(flame::capture::Roi{4, 1, 20, 10}, dark);
  cond.setMask(mask);
  ASSERT_TRUE(cond.check(30, 20, "frames"));
  flame::capture::Frame raw;
  raw.image = image;
  cv::Mat out;
  ASSERT_TRUE(cond.apply(raw, out));
  ASSERT_EQ(out.size(), cv::Size(20, 10));
  EXPECT_FLOAT_EQ(out.at<float>(1, 1), 0.0f);  // frame (5, 2): left out
  EXPECT_FLOAT_EQ(out.at<float>(3, 4), 0.0f);  // frame (8, 4)
  EXPECT_FLOAT_EQ(out.at<float>(0, 0), 400.0f);
  EXPECT_FLOAT_EQ(out.at<float>(4, 5), 400.0f);
  EXPECT_NEAR(cv::sum(out)[0], 400.0 * (200 - 12), 1e-3);
  // A mask of another geometry is refused, naming it.
  cond.setMask(cv::Mat(10, 10, CV_8UC1, cv::Scalar(255)));
  flame::Status st = cond.check(30, 20, "frames");
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().rfind("mask: ", 0), 0u) << st.error();
}

TEST(FlameModel, DarkIsSubtractedAndRoiCropped) {
  flame::test::SyntheticFlame gen;
  auto frames = gen.frames(0, 12);
  cv::Mat dark(frames[0].size(), CV_32F, cv::Scalar(200));
  for (auto& f : frames) f += cv::Scalar(200);
  MatFrameStream stream(frames, 12);
  FrameConditioner cond(flame::capture::Roi{10, 5, 140, 190}, dark);
  ModelOptions o;
  o.ne = 4;
  auto model = FlameModel::fit(stream, o, cond);
  ASSERT_TRUE(model) << model.error();
  EXPECT_EQ(model->width(), 140);
  EXPECT_EQ(model->height(), 190);
  cv::Mat c;
  flame::capture::Frame raw;
  raw.image = frames[3];
  ASSERT_TRUE(cond.apply(raw, c));
  const QualitySummary q = [&] {
    QualitySummary s;
    s.add(measureQuality(c, model->render(Eigen::VectorXd(model->params().row(3).transpose())), 12), 0);
    s.finish();
    return s;
  }();
  EXPECT_GE(q.mean.psnrFlame, 28.0);
}

TEST(Quality, IdenticalImagesAreCappedAndCorrelated) {
  cv::Mat a(50, 50, CV_32F);
  cv::randu(a, 0, 1000);
  const FrameQuality q = measureQuality(a, a, 12);
  EXPECT_EQ(q.psnrFlame, kPsnrCap);
  EXPECT_NEAR(q.ncc, 1.0, 1e-9);
  cv::Mat b = a + 40.95f;  // constant error of 1% of full scale → 40 dB
  const FrameQuality q2 = measureQuality(a, b, 12);
  EXPECT_NEAR(q2.psnrFrame, 40.0, 0.01);
}
