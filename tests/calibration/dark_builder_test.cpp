// DarkBuilder on a simulated sensor: accuracy against the statistical limit, hot pixels, FPN, clipping, light leaks.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "calibration/DarkBuilder.h"
#include "calibration/DarkCorrector.h"
#include "calibration/SensorModel.h"
#include "capture/CaptureSource.h"
#include "capture/FrameSequence.h"
#include "capture/RecordingWriter.h"
#include "support/TestSupport.h"

namespace flame::calibration {
namespace {

constexpr double kDarkUs = 100000.0;  // 100 ms
constexpr double kBiasUs = 10.0;
constexpr int kFrames = 48;

Result<MasterDark> build(test::SensorModel& sensor, double exposureUs, int frames, DarkBuilderOptions options) {
  DarkBuilder builder(options, {"SimCam", "S1", {}, "simulated"});
  for (int i = 0; i < frames; ++i) {
    Status s = builder.add(sensor.frame(exposureUs, static_cast<uint64_t>(i)));
    if (!s) return Error{s.error()};
  }
  return builder.finish();
}

// How far the recovered level lies from the truth, in units of the statistical limit σ/√N.
struct Accuracy {
  double rmsZ = 0.0;
  double fractionBeyond4 = 0.0;
  double limitDn = 0.0;  // median σ/√N over the sensor
};

Accuracy accuracy(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& sigma, int frames,
                  const cv::Mat& exclude) {
  double ss = 0.0;
  int n = 0, beyond = 0;
  std::vector<float> limits;
  for (int y = 0; y < truth.rows; ++y) {
    for (int x = 0; x < truth.cols; ++x) {
      if (exclude.at<uint8_t>(y, x)) continue;
      double limit = sigma.at<float>(y, x) / std::sqrt(static_cast<double>(frames));
      double z = (estimate.at<float>(y, x) - truth.at<float>(y, x)) / limit;
      ss += z * z;
      beyond += std::fabs(z) > 4.0;
      ++n;
      limits.push_back(static_cast<float>(limit));
    }
  }
  std::nth_element(limits.begin(), limits.begin() + limits.size() / 2, limits.end());
  return {std::sqrt(ss / n), static_cast<double>(beyond) / n, limits[limits.size() / 2]};
}

DarkBuilderOptions withMethod(CombineMethod m) {
  DarkBuilderOptions o;
  o.method = m;
  return o;
}

TEST(DarkBuilder, RecoversBiasWithinStatisticalLimit) {
  test::SensorModel sensor(11);
  DarkBuilderOptions options;
  options.imageType = ImageType::Bias;
  auto bias = build(sensor, kBiasUs, kFrames, options);
  ASSERT_TRUE(bias) << bias.error();
  EXPECT_EQ(bias->header.imageType, ImageType::Bias);
  Accuracy a = accuracy(bias->level, sensor.expectedLevel(kBiasUs), sensor.expectedSigma(kBiasUs), kFrames, sensor.hot);
  std::cout << "bias (sigma-clip, N=" << kFrames << "): statistical limit sigma/sqrt(N) = " << a.limitDn
            << " DN, rms error = " << a.rmsZ << " x limit, beyond 4x limit: " << 100.0 * a.fractionBeyond4 << "%\n";
  EXPECT_LT(a.rmsZ, 1.15);
  EXPECT_LT(a.fractionBeyond4, 0.001);
}

TEST(DarkBuilder, RecoversDarkLevelWithinStatisticalLimitForEachMethod) {
  for (CombineMethod m : {CombineMethod::Mean, CombineMethod::SigmaClip, CombineMethod::Median}) {
    test::SensorModel sensor(12);
    auto dark = build(sensor, kDarkUs, kFrames, withMethod(m));
    ASSERT_TRUE(dark) << dark.error();
    cv::Mat sigma = sensor.expectedSigma(kDarkUs);
    Accuracy a = accuracy(dark->level, sensor.expectedLevel(kDarkUs), sigma, kFrames, sensor.hot);
    // The median is less efficient (√(π/2) = 1.25 for Gaussian noise) and, on integer samples, off by
    // up to half a DN; the test allows for both.
    double allowed = m == CombineMethod::Median ? 1.6 : 1.15;
    std::cout << "dark (" << toString(m) << ", N=" << kFrames << "): statistical limit sigma/sqrt(N) = " << a.limitDn
              << " DN, rms error = " << a.rmsZ << " x limit (allowed " << allowed << ")\n";
    EXPECT_LT(a.rmsZ, allowed) << toString(m);
    // The noise map: median temporal σ against the model's.
    std::vector<float> ratio;
    for (int y = 0; y < sigma.rows; ++y)
      for (int x = 0; x < sigma.cols; ++x)
        if (!sensor.hot.at<uint8_t>(y, x)) ratio.push_back(dark->noise.at<float>(y, x) / sigma.at<float>(y, x));
    std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
    std::cout << "  noise map / true sigma (median) = " << ratio[ratio.size() / 2] << "\n";
    EXPECT_NEAR(ratio[ratio.size() / 2], 1.0, 0.1) << toString(m);
  }
}

TEST(DarkBuilder, FindsHotPixelsWithPrecisionAndRecall) {
  test::SensorModel sensor(13);
  auto dark = build(sensor, kDarkUs, kFrames, {});
  ASSERT_TRUE(dark) << dark.error();
  int tp = 0, fp = 0, fn = 0;
  for (int y = 0; y < sensor.height; ++y) {
    for (int x = 0; x < sensor.width; ++x) {
      bool truth = sensor.hot.at<uint8_t>(y, x) != 0, found = dark->hotMask.at<uint8_t>(y, x) == kHotPixel;
      tp += truth && found;
      fp += !truth && found;
      fn += truth && !found;
    }
  }
  double precision = tp / static_cast<double>(tp + fp), recall = tp / static_cast<double>(tp + fn);
  std::cout << "hot pixels: " << tp + fn << " injected, " << tp + fp << " found, precision " << precision << ", recall "
            << recall << "\n";
  EXPECT_GT(tp + fn, 200);
  EXPECT_GE(precision, 0.99);
  EXPECT_GE(recall, 0.99);
  EXPECT_EQ(dark->header.hotPixelCount, tp + fp);
}

// Spatial standard deviation of the temporal mean of M frames, leaving out the injected hot pixels.
double fixedPattern(const std::vector<cv::Mat>& images, const cv::Mat& exclude) {
  cv::Mat sum = cv::Mat::zeros(images[0].size(), CV_64FC1);
  for (const cv::Mat& im : images) {
    cv::Mat d;
    im.convertTo(d, CV_64FC1);
    sum += d;
  }
  sum /= static_cast<double>(images.size());
  cv::Scalar mean, stddev;
  cv::meanStdDev(sum, mean, stddev, exclude == 0);
  return stddev[0];
}

TEST(DarkBuilder, SubtractionLowersFixedPatternNoiseTenfold) {
  test::SensorModel sensor(14);
  auto dark = build(sensor, kDarkUs, 64, {});
  ASSERT_TRUE(dark) << dark.error();
  DarkCorrector corrector(*dark);
  std::vector<cv::Mat> raw, corrected;
  for (int i = 0; i < 64; ++i) {
    capture::Frame f = sensor.frame(kDarkUs, 1000 + i);
    auto out = corrector.apply(f);
    ASSERT_TRUE(out) << out.error();
    raw.push_back(f.image);
    corrected.push_back(*out);
  }
  double before = fixedPattern(raw, sensor.hot), after = fixedPattern(corrected, sensor.hot);
  std::cout << "fixed-pattern noise (spatial std of a 64-frame mean): raw " << before << " DN, dark-subtracted "
            << after << " DN, lowered " << before / after << "x\n";
  EXPECT_GE(before / after, 10.0);
  // The hot pixels are repaired too: none stands out after subtraction.
  cv::Mat mean = cv::Mat::zeros(sensor.height, sensor.width, CV_32FC1);
  for (const cv::Mat& c : corrected) mean += c / 64.0;
  double maxHot = 0.0;
  cv::minMaxLoc(mean, nullptr, &maxHot, nullptr, nullptr, sensor.hot);
  std::cout << "  brightest repaired hot pixel (64-frame mean): " << maxHot << " DN\n";
  EXPECT_LT(maxHot, 10.0);
}

TEST(DarkBuilder, SigmaClipSurvivesCosmicRaysWhereTheMeanDoesNot) {
  const int frames = 32;
  std::vector<capture::Frame> stack;
  test::SensorModel sensor(15, 128, 128);
  cv::Mat spiked = cv::Mat::zeros(sensor.height, sensor.width, CV_8UC1);
  std::uniform_int_distribution<int> px(0, sensor.width - 1), py(0, sensor.height - 1);
  for (int i = 0; i < frames; ++i) {
    capture::Frame f = sensor.frame(kDarkUs, i);
    if (i % 10 == 3) {  // 3 frames with 150 cosmic-ray hits each
      for (int k = 0; k < 150; ++k) {
        int x = px(sensor.rng()), y = py(sensor.rng());
        f.image.at<uint16_t>(y, x) = static_cast<uint16_t>(std::min(4095, f.image.at<uint16_t>(y, x) + 1500));
        spiked.at<uint8_t>(y, x) = 255;
      }
    }
    stack.push_back(f);
  }
  spiked.setTo(0, sensor.hot);
  cv::Mat truth = sensor.expectedLevel(kDarkUs), sigma = sensor.expectedSigma(kDarkUs);
  auto run = [&](CombineMethod m) {
    DarkBuilder b(withMethod(m));
    for (const auto& f : stack) EXPECT_TRUE(b.add(f));
    auto d = b.finish();
    EXPECT_TRUE(d) << d.error();
    double worst = 0.0;
    int falseHot = 0;
    for (int y = 0; y < truth.rows; ++y)
      for (int x = 0; x < truth.cols; ++x)
        if (spiked.at<uint8_t>(y, x)) {
          double limit = sigma.at<float>(y, x) / std::sqrt(double(frames));
          worst = std::max(worst, std::fabs(d->level.at<float>(y, x) - truth.at<float>(y, x)) / limit);
          falseHot += d->hotMask.at<uint8_t>(y, x) != 0;
        }
    std::cout << toString(m) << " on " << cv::countNonZero(spiked) << " cosmic-ray pixels: worst error " << worst
              << " x limit, " << falseHot << " flagged hot";
    if (m == CombineMethod::SigmaClip) std::cout << ", " << 100.0 * b.rejectedFraction() << "% of samples clipped";
    std::cout << "\n";
    return std::make_pair(worst, falseHot);
  };
  auto [meanWorst, meanHot] = run(CombineMethod::Mean);
  auto [clipWorst, clipHot] = run(CombineMethod::SigmaClip);
  EXPECT_GT(meanWorst, 20.0) << "the mean should be pulled off by a +1500 DN spike";
  EXPECT_GT(meanHot, 0);
  EXPECT_LT(clipWorst, 5.0);
  EXPECT_EQ(clipHot, 0);
}

TEST(DarkBuilder, ScalesDarkCurrentByExposureWithABias) {
  test::SensorModel sensor(16);
  DarkBuilderOptions biasOptions;
  biasOptions.imageType = ImageType::Bias;
  auto bias = build(sensor, kBiasUs, kFrames, biasOptions);
  ASSERT_TRUE(bias) << bias.error();
  DarkBuilderOptions options;
  options.bias = std::make_shared<MasterDark>(*bias);
  options.biasPath = "bias.fldark";
  auto dark = build(sensor, kDarkUs, kFrames, options);
  ASSERT_TRUE(dark) << dark.error();
  EXPECT_TRUE(dark->header.hasBias);
  EXPECT_EQ(dark->header.biasFile, "bias.fldark");

  // Recovered dark current (dark − bias) against the model, limit √(σ_d²/N + σ_b²/N).
  cv::Mat current = dark->level - dark->bias;
  cv::Mat truthCurrent = sensor.expectedLevel(kDarkUs) - sensor.expectedLevel(kBiasUs);
  cv::Mat sd = sensor.expectedSigma(kDarkUs), sb = sensor.expectedSigma(kBiasUs), combined;
  cv::sqrt(sd.mul(sd) + sb.mul(sb), combined);
  Accuracy a = accuracy(current, truthCurrent, combined, kFrames, sensor.hot);
  DarkSummary s = summarize(*dark);
  std::cout << "dark current: " << s.darkCurrent << " DN in 100 ms (" << s.darkCurrentPerS << " DN/s, model "
            << sensor.darkRate << "), rms error " << a.rmsZ << " x limit " << a.limitDn << " DN\n";
  EXPECT_LT(a.rmsZ, 1.2);
  EXPECT_NEAR(s.darkCurrentPerS, sensor.darkRate, 5.0);

  // Frames at half the exposure: refused unless scaling is asked for; then matched to the truth.
  const double halfUs = kDarkUs / 2;
  capture::Frame f = sensor.frame(halfUs);
  DarkCorrector strict(*dark, {}, "dark.fldark");
  auto refused = strict.apply(f);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("exposure"), std::string::npos) << refused.error();
  ApplyOptions scaling;
  scaling.scaleExposure = true;
  scaling.repairHotPixels = false;
  DarkCorrector scaled(*dark, scaling, "dark.fldark");
  // A flat 3000 DN frame reveals the scaled level: out = 3000 − level.
  capture::Frame flat = f;
  flat.image.setTo(3000);
  auto out = scaled.apply(flat);
  ASSERT_TRUE(out) << out.error();
  cv::Mat level = 3000.0f - *out;
  cv::Mat error = cv::abs(level - sensor.expectedLevel(halfUs));
  Accuracy half = accuracy(level, sensor.expectedLevel(halfUs), combined, kFrames, sensor.hot);
  double meanError = cv::mean(error, sensor.hot == 0)[0];
  std::cout << "exposure scaling 100 ms -> 50 ms: mean |scaled level - truth| = " << meanError << " DN, rms error "
            << half.rmsZ << " x limit\n";
  EXPECT_LT(half.rmsZ, 1.2);
}

TEST(DarkBuilder, RefusesALitFlameAsADark) {
  test::SensorModel sensor(17, 128, 128);
  DarkBuilder builder({}, {"", "", {}, "lit.flrec"});
  for (int i = 0; i < 8; ++i) {
    capture::Frame f = sensor.frame(kDarkUs, i);
    for (int y = 0; y < f.height(); ++y)
      for (int x = 0; x < f.width(); ++x) {
        double r2 = (x - 64.0) * (x - 64.0) + (y - 80.0) * (y - 80.0);
        f.image.at<uint16_t>(y, x) += static_cast<uint16_t>(900.0 * std::exp(-r2 / (2 * 15.0 * 15.0)));
      }
    ASSERT_TRUE(builder.add(f));
  }
  auto dark = builder.finish();
  ASSERT_FALSE(dark);
  std::cout << dark.error() << "\n";
  EXPECT_NE(dark.error().find("lit.flrec: not a dark"), std::string::npos) << dark.error();
  EXPECT_NE(dark.error().find("lens"), std::string::npos) << dark.error();
}

// A narrow flickering flame: a vertical streak `width` px wide and 60 px tall, its brightness
// changing from frame to frame (a flame flickers; a dark does not).
capture::Frame withNarrowFlame(test::SensorModel& sensor, int i, int width) {
  capture::Frame f = sensor.frame(kDarkUs, static_cast<uint64_t>(i));
  const double flicker = 0.55 + 0.45 * std::sin(i * 1.7);
  for (int y = 30; y < 90; ++y)
    for (int x = 70; x < 70 + width; ++x)
      f.image.at<uint16_t>(y, x) += static_cast<uint16_t>(400.0 * flicker * (1.0 - (y - 30) / 90.0));
  return f;
}

TEST(DarkBuilder, RefusesNarrowFlamesOf2And3And8PixelsThatBlockMediansMiss) {
  for (int width : {2, 3, 8}) {
    test::SensorModel sensor(23, 160, 128);
    DarkBuilder builder({}, {"", "", {}, "narrow.flrec"});
    for (int i = 0; i < 16; ++i) ASSERT_TRUE(builder.add(withNarrowFlame(sensor, i, width)));
    auto dark = builder.finish();
    ASSERT_FALSE(dark) << width << "-px flame accepted as a dark";
    std::cout << width << "-px flame: " << dark.error() << "\n";
    EXPECT_NE(dark.error().find("narrow.flrec: not a dark"), std::string::npos) << dark.error();
    EXPECT_NE(dark.error().find("lit pixels together"), std::string::npos) << dark.error();
    EXPECT_NE(dark.error().find("at (70,"), std::string::npos) << dark.error();
    // Without the cluster test the 16×16 block medians alone let the narrow ones through.
    if (width <= 3) {
      DarkBuilderOptions blocksOnly;
      blocksOnly.minLightCluster = 1 << 20;
      DarkBuilder old(blocksOnly, {"", "", {}, "narrow.flrec"});
      test::SensorModel again(23, 160, 128);
      for (int i = 0; i < 16; ++i) ASSERT_TRUE(old.add(withNarrowFlame(again, i, width)));
      EXPECT_TRUE(old.finish()) << width << "-px flame: the block medians were expected to miss it";
    }
  }
}

TEST(DarkBuilder, RealHotPixelsAloneOrInPairsAreStillAcceptedAsADark) {
  test::SensorModel sensor(24, 256, 256);
  sensor.hotFraction = 0.01;  // 1 %: about 650, some of them neighbours by chance
  sensor.build();
  // And a few pairs side by side, as defects sometimes come.
  for (int k = 0; k < 10; ++k) {
    const int x = 20 + 20 * k, y = 40 + 15 * k;
    for (int dx = 0; dx < 2; ++dx) {
      sensor.rate.at<float>(y, x + dx) = 8000.0f;
      sensor.hot.at<uint8_t>(y, x + dx) = 255;
    }
  }
  DarkBuilder builder({}, {"SimCam", "S1", {}, "hot.flrec"});
  for (int i = 0; i < 24; ++i) ASSERT_TRUE(builder.add(sensor.frame(kDarkUs, static_cast<uint64_t>(i))));
  auto dark = builder.finish();
  ASSERT_TRUE(dark) << dark.error();
  const int injected = cv::countNonZero(sensor.hot);
  std::cout << "dark with " << injected << " injected hot pixels (10 pairs): accepted, " << dark->header.hotPixelCount
            << " hot pixels found\n";
  EXPECT_GE(dark->header.hotPixelCount, injected * 99 / 100);
}

TEST(DarkBuilder, RefusesAnUncoveredLensAsADark) {
  test::SensorModel sensor(18, 64, 64);
  sensor.biasLevel = 1800.0;  // uniformly bright: the whole frame lit
  sensor.build();
  DarkBuilder builder({}, {"", "", {}, "open.flrec"});
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(builder.add(sensor.frame(kDarkUs, i)));
  auto dark = builder.finish();
  ASSERT_FALSE(dark);
  EXPECT_NE(dark.error().find("open.flrec: not a dark: the median level"), std::string::npos) << dark.error();
  // With the check off (a deliberately bright pedestal) it combines.
  DarkBuilderOptions lax;
  lax.checkLight = false;
  DarkBuilder again(lax);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(again.add(sensor.frame(kDarkUs, i)));
  EXPECT_TRUE(again.finish());
}

TEST(DarkBuilder, RefusesDarkCurrentFarAboveTheBias) {
  test::SensorModel sensor(19, 64, 64);
  DarkBuilderOptions biasOptions;
  biasOptions.imageType = ImageType::Bias;
  auto bias = build(sensor, kBiasUs, 8, biasOptions);
  ASSERT_TRUE(bias) << bias.error();
  sensor.darkRate = 6000.0;  // 600 DN in 100 ms: light, not dark current
  sensor.darkRateSpread = 0.0;
  sensor.build();
  DarkBuilderOptions options;
  options.bias = std::make_shared<MasterDark>(*bias);
  // The rebuilt sensor has new bias offsets too; only the median matters for this check.
  auto dark = build(sensor, kDarkUs, 8, options);
  ASSERT_FALSE(dark);
  EXPECT_NE(dark.error().find("above the bias"), std::string::npos) << dark.error();
}

TEST(DarkBuilder, RefusesFramesThatDifferFromTheFirst) {
  test::SensorModel sensor(20, 32, 32);
  DarkBuilder builder({}, {"", "", {}, "mixed.flrec"});
  ASSERT_TRUE(builder.add(sensor.frame(kDarkUs, 0)));
  Status s = builder.add(sensor.frame(2 * kDarkUs, 1));
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("mixed.flrec: frame 1 has exposure 200000.0 us"), std::string::npos) << s.error();
  capture::Frame g = sensor.frame(kDarkUs, 2);
  g.info.gainDb = 6.0;
  s = builder.add(g);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("gain"), std::string::npos) << s.error();
  capture::Frame d = sensor.frame(kDarkUs, 3);
  d.info.bitDepth = 10;
  s = builder.add(d);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("bit depth 10"), std::string::npos) << s.error();
  capture::Frame small;
  small.image = cv::Mat::zeros(16, 16, CV_16UC1);
  small.info = g.info;
  small.info.gainDb = 0.0;
  s = builder.add(small);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("16x16"), std::string::npos) << s.error();
  // Incomplete frames are skipped, not combined.
  capture::Frame partial = sensor.frame(kDarkUs, 4);
  partial.info.status = capture::FrameStatus::Incomplete;
  EXPECT_TRUE(builder.add(partial));
  EXPECT_EQ(builder.skipped(), 1u);
  EXPECT_EQ(builder.count(), 1u);
  auto one = builder.finish();
  ASSERT_FALSE(one);
  EXPECT_NE(one.error().find("at least 2"), std::string::npos) << one.error();
}

TEST(DarkBuilder, BoundsTheMemoryOfStackingMethods) {
  DarkBuilderOptions o = withMethod(CombineMethod::Median);
  EXPECT_EQ(DarkBuilder::memoryBytes(o, 256, 1000, 1000), 512000000u);
  EXPECT_EQ(DarkBuilder::memoryBytes(withMethod(CombineMethod::Mean), 100000, 1000, 1000), 16000000u);
  o.maxStackFrames = 3;
  test::SensorModel sensor(21, 16, 16);
  DarkBuilder builder(o, {"", "", {}, "long.flrec"});
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(builder.add(sensor.frame(kDarkUs, i)));
  Status s = builder.add(sensor.frame(kDarkUs, 3));
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("limited to 3 frames"), std::string::npos) << s.error();
  DarkBuilderOptions bad;
  bad.clipSigma = 0.0;
  EXPECT_NE(bad.check().error().find("--sigma"), std::string::npos);
}

TEST(DarkBuilder, BuildsFromARecordingAndFromAReplaySource) {
  test::SensorModel sensor(22, 64, 48);
  std::string dir = test::scratchDir() + "/dark.flrec";
  capture::RecordingInfo info;
  info.backend = "fake";
  info.model = "SimCam";
  info.serial = "S22";
  info.width = sensor.width;
  info.height = sensor.height;
  info.bitDepth = 12;
  info.fps = 10.0;
  info.startTime = capture::isoTimeNow();
  capture::RecordingWriter writer;
  ASSERT_TRUE(writer.open(dir, info));
  for (int i = 0; i < 12; ++i) ASSERT_TRUE(writer.write(sensor.frame(kDarkUs, i)));
  ASSERT_TRUE(writer.close());

  auto seq = capture::FrameSequence::open(dir);
  ASSERT_TRUE(seq) << seq.error();
  auto dark = DarkBuilder::fromSequence(**seq, 10, {});
  ASSERT_TRUE(dark) << dark.error();
  EXPECT_EQ(dark->header.frameCount, 10);
  EXPECT_EQ(dark->header.cameraModel, "SimCam");
  EXPECT_EQ(dark->header.cameraSerial, "S22");
  EXPECT_DOUBLE_EQ(dark->header.exposureUs, kDarkUs);
  auto tooMany = DarkBuilder::fromSequence(**seq, 40, {});
  ASSERT_FALSE(tooMany);
  EXPECT_NE(tooMany.error().find("holds 12 frames"), std::string::npos) << tooMany.error();

  capture::SourceOptions so;
  so.realtime = false;
  auto source = capture::openSource("replay:" + dir, so);
  ASSERT_TRUE(source) << source.error();
  auto live = DarkBuilder::fromSource(**source, 8, {}, 30.0);
  ASSERT_TRUE(live) << live.error();
  EXPECT_EQ(live->header.frameCount, 8);
  cv::Mat diff = cv::abs(live->level - dark->level);
  double maxDiff = 0.0;
  cv::minMaxLoc(diff, nullptr, &maxDiff, nullptr, nullptr, dark->hotMask == 0);
  EXPECT_LT(maxDiff, 20.0);
  auto again = capture::openSource("replay:" + dir, so);
  ASSERT_TRUE(again) << again.error();
  auto short_ = DarkBuilder::fromSource(**again, 50, {}, 30.0);
  ASSERT_FALSE(short_);
  EXPECT_NE(short_.error().find("of 50"), std::string::npos) << short_.error();
}

}  // namespace
}  // namespace flame::calibration
