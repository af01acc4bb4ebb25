// Tests of the shape part of the flame model: spline, moments, tip direction, pose, slices, fragments, borders and
// option checks.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <iostream>

#include "core/model/CubicSpline.h"
#include "core/model/ModelOptions.h"
#include "core/model/ShapeEstimator.h"
#include "core/model/ShapeWarp.h"
#include "tests/core/model/SyntheticFlame.h"

using namespace flame::model;
using flame::test::toFloat;

TEST(CubicSpline, PassesThroughKnotsAndIsLinearForLinearData) {
  CubicSpline s({0.1, 0.3, 0.5, 0.7, 0.9}, {1, 3, 2, 5, 4});
  EXPECT_NEAR(s(0.1), 1, 1e-12);
  EXPECT_NEAR(s(0.5), 2, 1e-12);
  EXPECT_NEAR(s(0.9), 4, 1e-12);
  EXPECT_NEAR(s(0.0), 1, 1e-12);  // constant beyond the ends
  EXPECT_NEAR(s(1.0), 4, 1e-12);
  CubicSpline lin({0, 1, 2, 3}, {0, 2, 4, 6});
  EXPECT_NEAR(lin(1.5), 3.0, 1e-12);
  EXPECT_NEAR(lin(2.25), 4.5, 1e-12);
}

TEST(ModelOptions, CheckNamesTheOption) {
  ModelOptions o;
  EXPECT_TRUE(o.check());
  EXPECT_EQ(o.paramCount(), 26);
  o.np = 1;
  EXPECT_EQ(o.check().error().rfind("np: ", 0), 0u);
  o = {};
  o.nw = 0;
  EXPECT_EQ(o.check().error().rfind("nw: ", 0), 0u);
  o = {};
  o.ne = 0;
  EXPECT_EQ(o.check().error().rfind("ne: ", 0), 0u);
  o = {};
  o.gridWidth = 4;
  EXPECT_NE(o.check().error().find("grid"), std::string::npos);
  o = {};
  o.tMax = 0.5;
  EXPECT_NE(o.check().error().find("t_max"), std::string::npos);
}

TEST(ModelOptions, JsonRoundTrip) {
  ModelOptions o;
  o.np = 7;
  o.gridWidth = 40;
  auto back = ModelOptions::fromJson(o.toJson(), "m.json");
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->np, 7);
  EXPECT_EQ(back->gridWidth, 40);
  auto bad = o.toJson();
  bad["ne"] = "five";
  auto r = ModelOptions::fromJson(bad, "m.json");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("m.json: config.ne"), std::string::npos);
}

TEST(ShapeEstimator, UprightFlamePointsUpAndBaseIsNearTheBurner) {
  flame::test::SyntheticFlame gen;
  gen.noise = 0;
  ModelOptions o;
  ShapeEstimator est(o);
  auto m = est.moments(toFloat(gen.frame(0)), 1, 4095);
  ASSERT_TRUE(m) << m.error();
  EXPECT_NEAR(m->axis.x, 0.0, 0.1);
  EXPECT_LT(m->axis.y, -0.95);  // the tip is up (negative y)
  const SequencePose pose = ShapeEstimator::pose({*m});
  // The burner sits at y = 175; the moment estimate lands within a fifth of the height.
  EXPECT_NEAR(pose.base.x, 80.0, 5.0);
  EXPECT_NEAR(pose.base.y, 175.0, 25.0);
  const FlameShape s = est.shape(toFloat(gen.frame(0)), 1, *m, pose);
  EXPECT_NEAR(s.height, 120.0, 30.0);
  ASSERT_EQ(s.path.size(), 10u);
  ASSERT_EQ(s.width.size(), 10u);
  // A teardrop is wider near the base than at the tip.
  EXPECT_GT(s.width[2], s.width[9]);
}

TEST(ShapeEstimator, ThirdMomentFindsTheTipOfAnUpsideDownFlame) {
  flame::test::SyntheticFlame gen;
  gen.noise = 0;
  cv::Mat f = toFloat(gen.frame(3));
  cv::Mat flipped;
  cv::flip(f, flipped, 0);  // tip now points down
  ShapeEstimator est(ModelOptions{});
  auto up = est.moments(f, 1, 4095);
  auto down = est.moments(flipped, 1, 4095);
  ASSERT_TRUE(up && down);
  EXPECT_LT(up->axis.y, -0.9);
  EXPECT_GT(down->axis.y, 0.9);
}

TEST(ShapeEstimator, TiltedFlameTiltsTheAxis) {
  flame::test::SyntheticFlame gen;
  gen.noise = 0;
  gen.tilt = 0.3;  // leaning to the right
  ShapeEstimator est(ModelOptions{});
  auto m = est.moments(toFloat(gen.frame(0)), 1, 4095);
  ASSERT_TRUE(m);
  EXPECT_GT(m->axis.x, 0.15);
  EXPECT_LT(m->axis.y, -0.8);
}

TEST(ShapeEstimator, PathFollowsALateralShift) {
  flame::test::SyntheticFlame gen;
  gen.noise = 0;
  cv::Mat f = toFloat(gen.frame(5));
  cv::Mat shifted;
  cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 6, 0, 1, 0);
  cv::warpAffine(f, shifted, M, f.size());
  ShapeEstimator est(ModelOptions{});
  auto a = est.moments(f, 1, 4095);
  auto b = est.moments(shifted, 1, 4095);
  ASSERT_TRUE(a && b);
  const SequencePose pose = ShapeEstimator::pose({*a});
  const FlameShape sa = est.shape(f, 1, *a, pose), sb = est.shape(shifted, 1, *b, pose);
  for (int j = 0; j < 9; ++j) EXPECT_NEAR(sb.path[j] - sa.path[j], 6.0, 0.5) << "slice " << j;
}

TEST(ShapeEstimator, BlackFrameIsRefused) {
  ShapeEstimator est(ModelOptions{});
  cv::Mat black(100, 100, CV_32F, cv::Scalar(0));
  auto r = est.moments(black, 1, 4095);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("black"), std::string::npos) << r.error();
}

TEST(ShapeEstimator, FlameTouchingTheEdgeIsRefused) {
  flame::test::SyntheticFlame gen;
  gen.noise = 0;
  cv::Mat f = toFloat(gen.frame(0));
  ShapeEstimator est(ModelOptions{});
  auto borders = [&](const cv::Mat& img) -> flame::Status {
    auto m = est.moments(img, 1, 4095);
    if (!m) return flame::fail(m.error());
    return est.checkBorders(*m, ShapeEstimator::pose({*m}));
  };
  auto r = borders(f(cv::Rect(0, 0, 90, 200)));  // the right half cut off
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("touches the right edge"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("% of its intensity on the border"), std::string::npos) << r.error();
  // The base on the bottom border (burner out of view) is accepted.
  auto base = borders(f(cv::Rect(0, 0, 160, 165)));
  EXPECT_TRUE(base) << base.error();
  auto l = borders(f(cv::Rect(75, 0, 85, 200)));
  ASSERT_FALSE(l);
  EXPECT_NE(l.error().find("touches the left edge"), std::string::npos) << l.error();
}

TEST(ShapeWarp, RenderInvertsNormalise) {
  flame::test::SyntheticFlame gen;
  gen.noise = 0;
  cv::Mat f = toFloat(gen.frame(2));
  ModelOptions o;
  ShapeEstimator est(o);
  auto m = est.moments(f, 1, 4095);
  ASSERT_TRUE(m);
  const SequencePose pose = ShapeEstimator::pose({*m});
  const FlameShape s = est.shape(f, 1, *m, pose);
  ShapeWarp warp(o, pose, s, 1);
  cv::Mat canon;
  warp.normalise(f, canon);
  cv::Mat back(f.size(), CV_32F);
  warp.render(canon, 1.0, back, 4095);
  cv::Mat diff = cv::abs(back - f);
  double maxDiff = 0;
  cv::minMaxLoc(diff, nullptr, &maxDiff);
  const double rmse = std::sqrt(cv::mean(diff.mul(diff))[0]);
  std::cout << "normalise→render round trip: rmse " << rmse << " DN, max " << maxDiff << " DN\n";
  EXPECT_LT(rmse, 15.0);
}

TEST(ModelOptions, NewFieldsAreCheckedAndOldModelsKeepTheirMeaning) {
  ModelOptions o;
  o.refine = -1;
  EXPECT_EQ(o.check().error().rfind("refine: ", 0), 0u);
  o = {};
  o.refine = 101;
  EXPECT_EQ(o.check().error().rfind("refine: ", 0), 0u);
  o = {};
  o.fragmentShare = 0.5;
  EXPECT_NE(o.check().error().find("fragment_share"), std::string::npos);
  o = {};
  o.sliceSpan = 0.9;
  EXPECT_NE(o.check().error().find("slice_span"), std::string::npos);
  o = {};
  o.sliceSpan = o.tMax + 0.1;  // slices past the canonical grid
  EXPECT_NE(o.check().error().find("slice_span"), std::string::npos);
  // model.json of format 1 before these fields existed: fragments kept, no refinement, slices up
  // to the moment height — the model renders exactly as it was fitted.
  nlohmann::json legacy = ModelOptions{}.toJson();
  legacy.erase("fragment_share");
  legacy.erase("refine");
  legacy.erase("slice_span");
  auto old = ModelOptions::fromJson(legacy, "m.json");
  ASSERT_TRUE(old) << old.error();
  EXPECT_EQ(old->fragmentShare, 0.0);
  EXPECT_EQ(old->refine, 0);
  EXPECT_EQ(old->sliceSpan, 1.0);
  auto now = ModelOptions::fromJson(ModelOptions{}.toJson(), "m.json");
  ASSERT_TRUE(now) << now.error();
  EXPECT_EQ(now->refine, ModelOptions{}.refine);
  EXPECT_EQ(now->sliceSpan, ModelOptions{}.sliceSpan);
  EXPECT_EQ(now->fragmentShare, ModelOptions{}.fragmentShare);
  legacy["refine"] = "six";
  auto bad = ModelOptions::fromJson(legacy, "m.json");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("m.json: config.refine"), std::string::npos) << bad.error();
}

// A faint neighbour (a second flame dying out, a reflection) far to the side is a fragment: it
// must not widen the slices, as it did when every lit pixel counted in the moments.
TEST(ShapeEstimator, AFaintNeighbourDoesNotWidenTheFlame) {
  flame::test::SyntheticFlame gen;
  gen.noise = 0;
  cv::Mat f = toFloat(gen.frame(4));
  cv::Mat withBlob = f.clone();
  // 3 % of the flame's light in a blob 55 px to the right of the axis, above the threshold.
  const double light = cv::sum(f)[0];
  cv::Mat blob = cv::Mat::zeros(f.size(), CV_32F);
  cv::circle(blob, {135, 120}, 6, cv::Scalar(1), cv::FILLED);
  blob *= 0.03 * light / cv::sum(blob)[0];
  withBlob += blob;
  auto widths = [&](const ModelOptions& o, const cv::Mat& img) {
    ShapeEstimator est(o);
    auto m = est.moments(img, 1, 4095);
    EXPECT_TRUE(m) << m.error();
    const SequencePose pose = ShapeEstimator::pose({*m});
    return est.shape(img, 1, *m, pose).width;
  };
  ModelOptions keepAll;
  keepAll.fragmentShare = 0;
  const auto clean = widths(ModelOptions{}, f), robust = widths(ModelOptions{}, withBlob),
             naive = widths(keepAll, withBlob);
  double worstRobust = 0, worstNaive = 0;
  for (std::size_t k = 0; k < clean.size(); ++k) {
    worstRobust = std::max(worstRobust, std::abs(robust[k] / clean[k] - 1.0));
    worstNaive = std::max(worstNaive, std::abs(naive[k] / clean[k] - 1.0));
  }
  std::cout << "largest change of a slice width from a 3% blob: " << 100 * worstRobust << "% left out as a fragment, "
            << 100 * worstNaive << "% counted\n";
  EXPECT_LT(worstRobust, 0.02);
  EXPECT_GT(worstNaive, 0.2);
}

// A flame bent far over by a gust still stands on its burner at the bottom border: of the
// borders its base faces, the one nearest the base is allowed.
TEST(ShapeEstimator, AFlameBentOverStillStandsOnTheBottomBorder) {
  flame::test::SyntheticFlame gen;
  gen.noise = 0;
  gen.tilt = 1.0;   // 57° to the right: the axis points more sideways than up
  gen.width = 320;  // room for the whole flame on its right
  cv::Mat f = toFloat(gen.frame(0));
  ShapeEstimator est(ModelOptions{});
  // The burner (y = 175) cut off by the bottom border.
  auto m = est.moments(f(cv::Rect(0, 0, 320, 172)), 1, 4095);
  ASSERT_TRUE(m) << m.error();
  EXPECT_GT(m->axis.x, 0.6);
  const flame::Status s = est.checkBorders(*m, ShapeEstimator::pose({*m}));
  EXPECT_TRUE(s) << s.error();
}

TEST(ShapeEstimator, SlicesReachPastTheMomentHeight) {
  const auto t = ShapeEstimator::sampleHeights(10, 1.25);
  EXPECT_NEAR(t.front(), 0.0625, 1e-12);
  EXPECT_NEAR(t.back(), 1.1875, 1e-12);
  const auto paper = ShapeEstimator::sampleHeights(10, 1.0);
  EXPECT_NEAR(paper.back(), 0.95, 1e-12);
}
