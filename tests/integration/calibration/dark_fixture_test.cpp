// Master darks of the fixture generator's dark kind, checked against its camera model's truth maps.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "calibration/DarkBuilder.h"
#include "calibration/DarkCorrector.h"
#include "fixtures/generator/FixtureGenerator.h"

namespace flame::calibration {
namespace {

fixtures::FixtureOptions darkOptions(double exposureUs, int frames, uint64_t seed) {
  fixtures::FixtureOptions o;
  o.kind = fixtures::Kind::Dark;
  o.width = 256;
  o.height = 192;
  o.frames = frames;
  o.seed = seed;
  o.sensorSeed = 77;  // one sensor for every run below
  o.exposureUs = exposureUs;
  return o;
}

std::vector<capture::Frame> generate(const fixtures::FixtureOptions& o) {
  fixtures::FixtureGenerator g(o);
  std::vector<capture::Frame> frames;
  capture::Frame f;
  fixtures::FrameTruth t;
  while (g.next(f, t)) {
    frames.push_back(f);
    frames.back().image = f.image.clone();
  }
  return frames;
}

// Temporal σ of each pixel in DN: read noise, shot noise of the dark current, quantisation.
cv::Mat truthSigma(const fixtures::CameraModel& cam, double exposureUs) {
  double k = cam.conversionGain(0.0), r = cam.params().readNoiseDn;
  cv::Mat var = cam.darkRateMap() * (exposureUs * 1e-6 * k * k) + (r * r + 1.0 / 12.0), s;
  cv::sqrt(var, s);
  return s;
}

double rmsZ(const cv::Mat& est, const cv::Mat& truth, const cv::Mat& sigma, int n, const cv::Mat& exclude,
            double* limit) {
  double ss = 0.0, lim = 0.0;
  int count = 0;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x) {
      if (exclude.at<uint8_t>(y, x)) continue;
      double l = sigma.at<float>(y, x) / std::sqrt(double(n));
      double z = (est.at<float>(y, x) - truth.at<float>(y, x)) / l;
      ss += z * z;
      lim += l;
      ++count;
    }
  *limit = lim / count;
  return std::sqrt(ss / count);
}

Result<MasterDark> combine(const std::vector<capture::Frame>& frames, DarkBuilderOptions o) {
  DarkBuilder b(o, {"fixture camera", "", {}, "fixtures dark"});
  for (const auto& f : frames) FLAME_TRY(b.add(f));
  return b.finish();
}

TEST(DarkOnFixtures, RecoversTheCameraModel) {
  const double darkUs = 20000.0, biasUs = 10.0;
  const int n = 64;
  auto o = darkOptions(darkUs, n, 1);
  ASSERT_TRUE(o.check()) << o.check().error();
  fixtures::FixtureGenerator probe(o);
  const fixtures::CameraModel& cam = probe.camera();

  DarkBuilderOptions biasOptions;
  biasOptions.imageType = ImageType::Bias;
  auto bias = combine(generate(darkOptions(biasUs, n, 2)), biasOptions);
  ASSERT_TRUE(bias) << bias.error();
  double limit = 0.0;
  double zb = rmsZ(bias->level, cam.expectedDark(biasUs, 0.0), truthSigma(cam, biasUs), n, cam.hotMask(), &limit);
  std::cout << "fixture bias: rms error " << zb << " x the statistical limit sigma/sqrt(N) = " << limit << " DN\n";
  EXPECT_LT(zb, 1.15);

  DarkBuilderOptions darkOptionsWithBias;
  darkOptionsWithBias.bias = std::make_shared<MasterDark>(*bias);
  auto dark = combine(generate(o), darkOptionsWithBias);
  ASSERT_TRUE(dark) << dark.error();
  double zd = rmsZ(dark->level, cam.expectedDark(darkUs, 0.0), truthSigma(cam, darkUs), n, cam.hotMask(), &limit);
  DarkSummary s = summarize(*dark);
  std::cout << "fixture dark: rms error " << zd << " x the statistical limit " << limit << " DN; dark current "
            << s.darkCurrentPerS << " DN/s (model " << cam.darkLevelDn(1e6, 0.0) << ")\n";
  EXPECT_LT(zd, 1.15);
  EXPECT_NEAR(s.darkCurrentPerS, cam.darkLevelDn(1e6, 0.0), 0.05 * cam.darkLevelDn(1e6, 0.0));

  int tp = 0, fp = 0, fn = 0;
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      bool truth = cam.hotMask().at<uint8_t>(y, x) != 0, found = dark->hotMask.at<uint8_t>(y, x) != 0;
      tp += truth && found;
      fp += !truth && found;
      fn += truth && !found;
    }
  double precision = tp / double(std::max(1, tp + fp)), recall = tp / double(std::max(1, tp + fn));
  std::cout << "fixture hot pixels: " << tp + fn << " in the model, precision " << precision << ", recall " << recall
            << "\n";
  EXPECT_GT(tp + fn, 10);
  EXPECT_GE(precision, 0.99);
  EXPECT_GE(recall, 0.99);

  // Fixed pattern: spatial std of the mean of M fresh frames, before and after subtraction. What
  // is left after subtraction is bounded by temporal noise, σ·sqrt(1/N + 1/M) for a master of N
  // frames and a mean of M: with N = M = 256 it sits well below the sensor's offset spread.
  const int fpnFrames = 256;
  auto bigDark = combine(generate(darkOptions(darkUs, fpnFrames, 4)), darkOptionsWithBias);
  ASSERT_TRUE(bigDark) << bigDark.error();
  auto fresh = generate(darkOptions(darkUs, fpnFrames, 3));
  DarkCorrector corrector(*bigDark);
  cv::Mat rawMean = cv::Mat::zeros(cam.height(), cam.width(), CV_64FC1), corrMean = rawMean.clone();
  for (const auto& f : fresh) {
    cv::Mat r;
    f.image.convertTo(r, CV_64FC1);
    rawMean += r / double(fresh.size());
    auto c = corrector.apply(f);
    ASSERT_TRUE(c) << c.error();
    cv::Mat cd;
    c->convertTo(cd, CV_64FC1);
    corrMean += cd / double(fresh.size());
  }
  cv::Scalar m, before, after, beforeNoHot, afterNoHot;
  cv::meanStdDev(rawMean, m, before);
  cv::meanStdDev(corrMean, m, after);
  cv::meanStdDev(rawMean, m, beforeNoHot, cam.hotMask() == 0);
  cv::meanStdDev(corrMean, m, afterNoHot, cam.hotMask() == 0);
  std::cout << "fixture fixed-pattern noise (" << fpnFrames << "-frame master, " << fpnFrames
            << "-frame mean): " << before[0] << " -> " << after[0] << " DN, lowered " << before[0] / after[0]
            << "x; without the hot pixels " << beforeNoHot[0] << " -> " << afterNoHot[0] << " DN ("
            << beforeNoHot[0] / afterNoHot[0] << "x)\n";
  EXPECT_GE(before[0] / after[0], 10.0);
  EXPECT_GE(beforeNoHot[0] / afterNoHot[0], 10.0);
}

}  // namespace
}  // namespace flame::calibration
