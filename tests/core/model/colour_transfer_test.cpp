// ColourTransfer and ColourTransferFit: a known curve recovered from noisy pixel pairs, clipped pixels at the top,
// grey input refused, the JSON form read back and checked.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <nlohmann/json.hpp>

#include "core/model/ColourTransfer.h"

using namespace flame::model;

namespace {

/// The colour the synthetic input gives intensity t: orange at the edge to white at the top.
cv::Vec3d truth(double t) {
  return {255 * std::min(1.0, 1.5 * std::pow(t, 0.8)), 255 * std::min(1.0, 1.1 * std::pow(t, 1.1)),
          255 * std::min(1.0, std::pow(t, 2.5))};
}

/// One 64x64 frame of a radial flame (12-bit), its colour with ±3 levels of noise, its top clipped.
void frame(std::mt19937& rng, cv::Mat& intensity, cv::Mat& raw, cv::Mat& bgr, bool grey = false) {
  std::uniform_int_distribution<int> noise(-3, 3);
  intensity.create(64, 64, CV_32FC1);
  raw.create(64, 64, CV_16UC1);
  bgr.create(64, 64, CV_8UC3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const double r = std::hypot(x - 32, y - 32) / 30.0;
      const double t = std::clamp(1.2 * (1 - r), 0.0, 1.2);  // above 1: clipped
      const double v = std::min(t, 1.0) * 4095;
      raw.at<uint16_t>(y, x) = static_cast<uint16_t>(std::lround(v));
      intensity.at<float>(y, x) = static_cast<float>(v);
      cv::Vec3d c = truth(std::min(t, 1.0));
      if (grey) c = cv::Vec3d::all(0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]);
      auto u8 = [&](double a) { return cv::saturate_cast<uint8_t>(a + noise(rng)); };
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(u8(c[2]), u8(c[1]), u8(c[0]));
    }
}

}  // namespace

TEST(ColourTransfer, FitRecoversAKnownCurveWithClippedPixelsGivingTheTop) {
  std::mt19937 rng(1);
  ColourTransferFit fit(12);
  cv::Mat in, raw, bgr;
  for (int i = 0; i < 4; ++i) {
    frame(rng, in, raw, bgr);
    fit.add(in, raw, bgr);
  }
  auto t = fit.finish("synthetic");
  ASSERT_TRUE(t.ok()) << t.error();
  EXPECT_EQ(t->check(), "");
  EXPECT_EQ(t->frames, 4u);
  EXPECT_GT(t->clippedPixels, 100u);
  EXPECT_EQ(t->points().back().t, 1.0);
  for (double x : {0.03, 0.1, 0.3, 0.5, 0.8}) {
    const cv::Vec3d got = t->rgbAt(x), want = truth(x);
    EXPECT_LT(cv::norm(got - want), 8.0) << "t = " << x << ": " << got << " against " << want;
  }
  EXPECT_LT(cv::norm(t->rgbAt(1.0) - cv::Vec3d(255, 255, 255)), 4.0);  // the clipped core: white
  EXPECT_LT(t->rmsErrorRgb, 6.0);                                      // the ±3 noise and the spread within a bin
  // Read back from its JSON form.
  auto back = ColourTransfer::fromJson(t->toJson(), "m.json");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->points().size(), t->points().size());
  EXPECT_EQ(back->rgbAt(0.4), t->rgbAt(0.4));
  EXPECT_EQ(back->clippedPixels, t->clippedPixels);
}

TEST(ColourTransfer, AGreyOrDarkInputLearnsNoColour) {
  std::mt19937 rng(2);
  ColourTransferFit grey(12);
  cv::Mat in, raw, bgr;
  frame(rng, in, raw, bgr, /*grey=*/true);
  grey.add(in, raw, bgr);
  auto g = grey.finish("grey.avi");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error(), "grey.avi: no colour was learned: its flame pixels are grey (R = G = B within 3 levels)");
  ColourTransferFit dark(12);
  dark.add(cv::Mat::zeros(64, 64, CV_32FC1), cv::Mat::zeros(64, 64, CV_16UC1),
           cv::Mat(64, 64, CV_8UC3, cv::Scalar(0, 80, 200)));
  auto d = dark.finish("dark.avi");
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error(), "dark.avi: no colour was learned: only 0 flame pixels (above 2 % of full scale) in 1 frames");
}

TEST(ColourTransfer, StoredPointsAreCheckedFieldByField) {
  auto msg = [](const nlohmann::json& j) {
    auto t = ColourTransfer::fromJson(j, "M/model.json");
    return t.ok() ? std::string("ok") : t.error();
  };
  const nlohmann::json good = {{"points", {{0, 0, 0, 0}, {0.5, 200, 90, 10}, {1, 255, 255, 255}}}};
  EXPECT_EQ(msg(good), "ok");
  nlohmann::json j = good;
  j["points"][1][3] = -1;
  EXPECT_EQ(msg(j), "M/model.json: colour.points[1]: R, G and B must lie in [0, 255]");
  j = good;
  j["points"][0][0] = 0.1;
  EXPECT_EQ(msg(j), "M/model.json: colour.points: the first control point must be at intensity 0 and the last at 1");
  j = good;
  j["points"][2] = "white";
  EXPECT_EQ(msg(j), "M/model.json: colour.points[2]: expected [intensity, R, G, B]");
  j = good;
  j["points"] = {{0, 0, 0, 0}};
  EXPECT_EQ(msg(j), "M/model.json: colour.points: needs at least two control points");
  j = good;
  j["frames"] = -3;
  EXPECT_EQ(msg(j), "M/model.json: colour.frames: not a whole number");
}
