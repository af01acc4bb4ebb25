// DarkCorrector: refusing mismatched frames and cameras, float and 16-bit subtraction, hot-pixel repair, recordings.
#include <gtest/gtest.h>

#include <filesystem>

#include "calibration/DarkBuilder.h"
#include "calibration/DarkCorrector.h"
#include "calibration/DarkFile.h"
#include "calibration/SensorModel.h"
#include "support/TestSupport.h"

namespace flame::calibration {
namespace {

constexpr double kDarkUs = 20000.0;

MasterDark makeDark(test::SensorModel& sensor, int frames = 16) {
  DarkBuilder builder({}, {"SimCam", "S7", {}, "simulated"});
  for (int i = 0; i < frames; ++i) EXPECT_TRUE(builder.add(sensor.frame(kDarkUs, i)));
  auto dark = builder.finish();
  EXPECT_TRUE(dark) << dark.error();
  return *dark;
}

class DarkCorrectorTest : public ::testing::Test {
 protected:
  test::SensorModel sensor{31, 64, 48};
  MasterDark dark = makeDark(sensor);
  DarkCorrector corrector{dark, {}, "cam.fldark"};

  std::string refusal(capture::Frame f) {
    auto out = corrector.apply(f);
    EXPECT_FALSE(out);
    return out ? std::string() : out.error();
  }
};

TEST_F(DarkCorrectorTest, RefusesAnotherExposure) {
  capture::Frame f = sensor.frame(2 * kDarkUs);
  std::string e = refusal(f);
  EXPECT_NE(e.find("cam.fldark: the dark was taken at exposure 20000.0 us, the frame at 40000.0 us"), std::string::npos)
      << e;
  // Asking for scaling does not help a dark without a bias.
  ApplyOptions scaling;
  scaling.scaleExposure = true;
  DarkCorrector c(dark, scaling, "cam.fldark");
  auto out = c.apply(f);
  ASSERT_FALSE(out);
  EXPECT_NE(out.error().find("built without a bias"), std::string::npos) << out.error();
  // Within the tolerance is the same exposure.
  f.info.exposureUs = kDarkUs + 0.5;
  EXPECT_TRUE(corrector.apply(f));
}

TEST_F(DarkCorrectorTest, RefusesAnotherGain) {
  capture::Frame f = sensor.frame(kDarkUs);
  f.info.gainDb = 12.0;
  std::string e = refusal(f);
  EXPECT_NE(e.find("cam.fldark: the dark was taken at gain 0.00 dB, the frame at 12.00 dB"), std::string::npos) << e;
}

TEST_F(DarkCorrectorTest, RefusesAnotherSize) {
  test::SensorModel other(32, 32, 32);
  std::string e = refusal(other.frame(kDarkUs));
  EXPECT_NE(e.find("cam.fldark: the dark is 64x48, the frame 32x32"), std::string::npos) << e;
}

TEST_F(DarkCorrectorTest, RefusesAnotherBitDepth) {
  capture::Frame f = sensor.frame(kDarkUs);
  f.info.bitDepth = 16;
  std::string e = refusal(f);
  EXPECT_NE(e.find("cam.fldark: the dark is 12-bit, the frame 16-bit"), std::string::npos) << e;
}

TEST_F(DarkCorrectorTest, RefusesAnotherCameraOrRoi) {
  capture::SourceInfo info;
  info.uri = "fake:other";
  info.model = "OtherCam";
  info.width = 64;
  info.height = 48;
  info.bitDepth = 12;
  Status s = corrector.matchSource(info);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("from a SimCam, the source fake:other is from a OtherCam"), std::string::npos) << s.error();
  info.model = "SimCam";
  info.serial = "S8";
  s = corrector.matchSource(info);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("serial S7"), std::string::npos) << s.error();
  info.serial = "S7";
  info.roi = {8, 8, 64, 48};
  s = corrector.matchSource(info);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("ROI full frame"), std::string::npos) << s.error();
  info.roi = {0, 0, 64, 48};  // the full frame spelled out is the full frame
  info.exposureUs = kDarkUs;
  EXPECT_TRUE(corrector.matchSource(info)) << corrector.matchSource(info).error();
  capture::RecordingInfo rec;
  rec.model = "SimCam";
  rec.width = 64;
  rec.height = 48;
  rec.bitDepth = 10;
  s = corrector.matchRecording(rec);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("the recording is 10-bit"), std::string::npos) << s.error();
}

TEST_F(DarkCorrectorTest, SubtractsInFloatClampsAndRepairsHotPixels) {
  capture::Frame f = sensor.frame(kDarkUs);
  auto out = corrector.apply(f);
  ASSERT_TRUE(out) << out.error();
  ASSERT_EQ(out->type(), CV_32FC1);
  const int w = f.width(), h = f.height();
  int checkedHot = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float got = out->at<float>(y, x);
      EXPECT_GE(got, 0.0f);
      if (dark.hotMask.at<uint8_t>(y, x) != kHotPixel) {
        float want = std::max(0.0f, f.image.at<uint16_t>(y, x) - dark.level.at<float>(y, x));
        ASSERT_FLOAT_EQ(got, want) << x << "," << y;
        continue;
      }
      std::vector<float> n;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int nx = x + dx, ny = y + dy;
          if ((dx || dy) && nx >= 0 && ny >= 0 && nx < w && ny < h && dark.hotMask.at<uint8_t>(ny, nx) == 0)
            n.push_back(out->at<float>(ny, nx));
        }
      std::sort(n.begin(), n.end());
      float median = n.empty() ? 0.0f : n.size() % 2 ? n[n.size() / 2] : 0.5f * (n[n.size() / 2 - 1] + n[n.size() / 2]);
      EXPECT_FLOAT_EQ(got, median) << "hot pixel " << x << "," << y;
      ++checkedHot;
    }
  }
  EXPECT_GT(checkedHot, 0);
  EXPECT_EQ(checkedHot, dark.header.hotPixelCount);
  // The raw frame is untouched; the 16-bit variant works on a copy and agrees to rounding.
  capture::Frame copy = f;
  copy.image = f.image.clone();
  ASSERT_TRUE(corrector.applyInPlace(copy));
  cv::Mat asFloat;
  copy.image.convertTo(asFloat, CV_32FC1);
  // Rounding: half a DN; at hot pixels the 16-bit median of an even count rounds down once more.
  EXPECT_LE(cv::norm(asFloat, *out, cv::NORM_INF, dark.hotMask == 0), 0.5 + 1e-4);
  EXPECT_LE(cv::norm(asFloat, *out, cv::NORM_INF), 1.0 + 1e-4);
  cv::Mat reused;
  ASSERT_TRUE(corrector.apply(f, reused));
  EXPECT_EQ(cv::norm(reused, *out, cv::NORM_INF), 0.0);
}

TEST_F(DarkCorrectorTest, OpensTheCalibrationARecordingNames) {
  std::string dir = test::scratchDir();
  ASSERT_TRUE(saveDark(dir + "/cam.fldark", dark));
  capture::RecordingInfo rec;
  rec.model = "SimCam";
  rec.serial = "S7";
  rec.width = 64;
  rec.height = 48;
  rec.bitDepth = 12;
  rec.calibration = "cam.fldark";  // relative: next to the recording
  auto c = DarkCorrector::forRecording(rec, dir + "/flame.flrec");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ((*c)->dark().header.frameCount, 16);
  rec.calibration = "";
  auto none = DarkCorrector::forRecording(rec, dir + "/flame.flrec");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().find("names no dark calibration"), std::string::npos) << none.error();
  rec.calibration = "missing.fldark";
  auto missing = DarkCorrector::forRecording(rec, dir + "/flame.flrec");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("missing.fldark: no such file"), std::string::npos) << missing.error();
  rec.calibration = "cam.fldark";
  rec.width = 32;
  auto wrong = DarkCorrector::forRecording(rec, dir + "/flame.flrec");
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.error().find("the recording is 32x48"), std::string::npos) << wrong.error();
}

}  // namespace
}  // namespace flame::calibration
