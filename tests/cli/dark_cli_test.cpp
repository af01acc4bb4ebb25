// flamectl dark end to end: a dark recording in, a .fldark and its summary out; --info; every refusal.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "calibration/SensorModel.h"
#include "capture/RecordingInfo.h"
#include "capture/RecordingWriter.h"
#include "support/TestSupport.h"

namespace {

using flame::test::runFlamectl;

// Writes NAME.flrec with `frames` frames of the simulated sensor at `exposureUs`; `lit` adds a flame.
std::string writeRecording(const std::string& dir, const std::string& name, double exposureUs, int frames,
                           bool lit = false, uint64_t seed = 3) {
  flame::test::SensorModel sensor(seed, 96, 64);
  flame::capture::RecordingInfo info;
  info.backend = "fake";
  info.model = "SimCam";
  info.serial = "CLI1";
  info.width = sensor.width;
  info.height = sensor.height;
  info.bitDepth = 12;
  info.fps = 20.0;
  info.startTime = flame::capture::isoTimeNow();
  std::string path = dir + "/" + name;
  flame::capture::RecordingWriter writer;
  EXPECT_TRUE(writer.open(path, info));
  for (int i = 0; i < frames; ++i) {
    flame::capture::Frame f = sensor.frame(exposureUs, static_cast<uint64_t>(i));
    if (lit) f.image(cv::Rect(30, 10, 30, 40)) += 1200;
    EXPECT_TRUE(writer.write(f));
  }
  EXPECT_TRUE(writer.close());
  return path;
}

TEST(DarkCli, BuildsADarkFromARecordingAndDescribesIt) {
  std::string dir = flame::test::scratchDir();
  std::string rec = writeRecording(dir, "dark.flrec", 50000.0, 16);
  std::string out = dir + "/cam.fldark";
  auto r = runFlamectl({"dark", "--source", rec, "--frames", "16", "--out", out});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::cout << r.out;
  EXPECT_NE(r.out.find("16 frames of 96x64"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sigma-clip at 5.0 sigma"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("hot pixels: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("noise: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("camera: SimCam serial CLI1"), std::string::npos) << r.out;
  ASSERT_TRUE(std::filesystem::exists(out));

  auto info = runFlamectl({"dark", "--info", out, "--json"});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  auto j = nlohmann::json::parse(info.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << info.out;
  EXPECT_EQ(j["header"]["NCOMBINE"], 16);
  EXPECT_EQ(j["header"]["IMAGETYP"], "dark");
  EXPECT_EQ(j["header"]["INSTRUME"], "SimCam");
  EXPECT_NEAR(j["header"]["EXPTIME"].get<double>(), 0.05, 1e-9);
  EXPECT_NEAR(j["level_dn"].get<double>(), 102.5, 3.0);  // bias 100 + 50 DN/s × 50 ms
  auto text = runFlamectl({"dark", "--info", out});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("level: "), std::string::npos) << text.out;

  auto again = runFlamectl({"dark", "--source", rec, "--frames", "16", "--out", out});
  EXPECT_EQ(again.exitCode, 1);
  EXPECT_NE(again.err.find("already exists"), std::string::npos) << again.err;
}

TEST(DarkCli, SeparatesDarkCurrentWithABias) {
  std::string dir = flame::test::scratchDir();
  std::string biasRec = writeRecording(dir, "bias.flrec", 10.0, 12, false, 4);
  std::string darkRec = writeRecording(dir, "dark.flrec", 200000.0, 12, false, 4);
  auto b = runFlamectl({"dark", "--type", "bias", "--source", "replay:" + biasRec, "--frames", "12", "--out",
                        dir + "/bias.fldark", "--method", "median"});
  ASSERT_EQ(b.exitCode, 0) << b.err;
  auto d = runFlamectl({"dark", "--source", darkRec, "--frames", "12", "--out", dir + "/dark.fldark", "--bias",
                        dir + "/bias.fldark", "--sensor-temp", "35.5", "--method", "mean"});
  ASSERT_EQ(d.exitCode, 0) << d.err;
  std::cout << d.out;
  EXPECT_NE(d.out.find("bias level: "), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("dark current: "), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("sensor 35.5 C"), std::string::npos) << d.out;
  auto info = runFlamectl({"dark", "--info", dir + "/dark.fldark", "--json"});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["header"]["NPAGES"], 4);
  EXPECT_NEAR(j["dark_current_dn_per_s"].get<double>(), 50.0, 10.0);
  // A dark is not a bias.
  auto wrong = runFlamectl(
      {"dark", "--source", darkRec, "--frames", "12", "--out", dir + "/x.fldark", "--bias", dir + "/dark.fldark"});
  EXPECT_EQ(wrong.exitCode, 2);
  EXPECT_NE(wrong.err.find("is a dark, not a bias"), std::string::npos) << wrong.err;
}

TEST(DarkCli, RefusesALitRecording) {
  std::string dir = flame::test::scratchDir();
  std::string rec = writeRecording(dir, "flame.flrec", 50000.0, 6, true);
  auto r = runFlamectl({"dark", "--source", rec, "--frames", "6", "--out", dir + "/lit.fldark"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("flame.flrec: not a dark"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("lens covered"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/lit.fldark"));
}

TEST(DarkCli, RefusesBadOptionsAndFiles) {
  std::string dir = flame::test::scratchDir();
  std::string rec = writeRecording(dir, "dark.flrec", 50000.0, 4);
  auto m = runFlamectl({"dark", "--source", rec, "--frames", "4", "--out", dir + "/a.fldark", "--method", "mode"});
  EXPECT_EQ(m.exitCode, 2);
  EXPECT_NE(m.err.find("--method: 'mode'"), std::string::npos) << m.err;
  auto s = runFlamectl({"dark", "--source", rec, "--frames", "4", "--out", dir + "/a.fldark", "--sigma", "0"});
  EXPECT_EQ(s.exitCode, 2);
  EXPECT_NE(s.err.find("--sigma"), std::string::npos) << s.err;
  auto noOut = runFlamectl({"dark", "--source", rec});
  EXPECT_EQ(noOut.exitCode, 2);
  EXPECT_NE(noOut.err.find("--out"), std::string::npos) << noOut.err;
  auto many = runFlamectl({"dark", "--source", rec, "--frames", "9", "--out", dir + "/a.fldark"});
  EXPECT_EQ(many.exitCode, 1);
  EXPECT_NE(many.err.find("holds 4 frames"), std::string::npos) << many.err;
  flame::test::writeFile(dir + "/broken.fldark", "");
  auto broken = runFlamectl({"dark", "--info", dir + "/broken.fldark"});
  EXPECT_EQ(broken.exitCode, 1);
  EXPECT_NE(broken.err.find("broken.fldark: empty file"), std::string::npos) << broken.err;
  auto missing = runFlamectl({"dark", "--source", dir + "/none.flrec", "--out", dir + "/a.fldark"});
  EXPECT_EQ(missing.exitCode, 1);
  EXPECT_NE(missing.err.find("none.flrec"), std::string::npos) << missing.err;
}

}  // namespace
