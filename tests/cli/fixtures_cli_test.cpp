// End-to-end tests of `flamectl fixtures generate`: a small recording with truth, and bad options.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "support/TestSupport.h"

namespace {

namespace fs = std::filesystem;
using flame::test::readFile;
using flame::test::runFlamectl;
using flame::test::scratchDir;

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

TEST(FixturesCli, GeneratesARecordingWithTruth) {
  const std::string out = scratchDir() + "/dark.flrec";
  auto r = runFlamectl({"fixtures", "generate", "--kind", "dark", "--frames", "5", "--size", "32x24", "--seed", "3",
                        "--out", out, "--drop-rate", "0.3"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("5 frames 32x24"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out + "/frames.tif"));
  EXPECT_EQ(lines(readFile(out + "/frames.jsonl")), 5u);
  const std::string truth = readFile(out + "/truth.jsonl");
  EXPECT_EQ(lines(truth), 5u);
  EXPECT_NE(truth.find("\"flame_present\":false"), std::string::npos) << truth;
  EXPECT_NE(readFile(out + "/fixture.json").find("\"hot_pixels\""), std::string::npos);

  auto info = runFlamectl({"info", out});
  EXPECT_EQ(info.exitCode, 0) << info.err;

  // The same arguments again: the recording exists, a runtime error naming it.
  auto again =
      runFlamectl({"fixtures", "generate", "--kind", "dark", "--frames", "5", "--size", "32x24", "--out", out});
  EXPECT_EQ(again.exitCode, 1);
  EXPECT_NE(again.err.find("dark.flrec"), std::string::npos) << again.err;
  EXPECT_EQ(lines(again.err), 1u) << again.err;
  auto forced = runFlamectl({"--quiet", "fixtures", "generate", "--kind", "dark", "--frames", "5", "--size", "32x24",
                             "--out", out, "--overwrite"});
  EXPECT_EQ(forced.exitCode, 0) << forced.err;
  EXPECT_EQ(forced.out, "");
}

TEST(FixturesCli, EightBitColourVideoOfRealFootageConditions) {
  if (!flame::test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string dir = scratchDir();
  auto r = runFlamectl({"fixtures", "generate", "--kind", "clipped", "--frames", "12", "--size", "64x64", "--out",
                        dir + "/c.flrec", "--video", dir + "/c.avi"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("64x64 8-bit, kind clipped"), std::string::npos) << r.out;
  const std::string truth = readFile(dir + "/c.flrec/truth.jsonl");
  EXPECT_NE(truth.find("\"clipped_fraction\":0."), std::string::npos) << truth;
  EXPECT_NE(truth.find("\"smoke\":false"), std::string::npos) << truth;
  EXPECT_NE(readFile(dir + "/c.flrec/fixture.json").find("\"dark_frames\": false"), std::string::npos);
  auto probe =
      flame::test::run({"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                        "stream=codec_name,width,height,pix_fmt,nb_read_frames", "-of", "csv=p=0", dir + "/c.avi"});
  ASSERT_EQ(probe.exitCode, 0) << probe.err;
  EXPECT_NE(probe.out.find("ffv1,64,64,"), std::string::npos) << probe.out;
  EXPECT_NE(probe.out.find(",12"), std::string::npos) << probe.out;
  EXPECT_EQ(probe.out.find("gray"), std::string::npos) << "colour, not grey: " << probe.out;
  // The video converts like real footage: colour to luminance, 8 bits.
  auto conv = runFlamectl({"convert", dir + "/c.avi", "--out", dir + "/v.flrec", "--bit-depth", "8"});
  ASSERT_EQ(conv.exitCode, 0) << conv.err;
  EXPECT_NE(conv.out.find("12 frames of 64x64 8-bit"), std::string::npos) << conv.out;
  // Smoke is 12-bit unless asked.
  auto smoke = runFlamectl({"fixtures", "generate", "--kind", "smoke", "--frames", "3", "--size", "64x64",
                            "--bit-depth", "8", "--out", dir + "/s.flrec"});
  ASSERT_EQ(smoke.exitCode, 0) << smoke.err;
  EXPECT_NE(smoke.out.find("8-bit, kind smoke"), std::string::npos) << smoke.out;
}

struct BadCase {
  std::vector<std::string> args;
  std::string option;
};

TEST(FixturesCli, BadOptionsGiveOneLineUsageErrors) {
  const std::string out = scratchDir() + "/x.flrec";
  const std::vector<BadCase> cases = {
      {{"--size", "0x10"}, "--size"},
      {{"--size", "12by12"}, "--size"},
      {{"--frames", "0"}, "--frames"},
      {{"--kind", "windy"}, "--kind"},
      {{"--flicker-hz", "25"}, "--flicker-hz"},
      {{"--drop-rate", "2"}, "--drop-rate"},
      {{"--bit-depth", "10"}, "--bit-depth"},
      {{"--clip-fraction", "0.9"}, "--clip-fraction"},
      {{"--zoom", "0"}, "--zoom: must lie in [0.25, 4], got 0"},
      {{"--video", "x.mkv"}, "--video"},
      {{"--size", "65535x65535"}, "--size: 65535x65535 is 4294836225 pixels, more than the 67108864"},
  };
  for (const BadCase& c : cases) {
    std::vector<std::string> args = {"fixtures", "generate", "--out", out};
    args.insert(args.end(), c.args.begin(), c.args.end());
    auto r = runFlamectl(args);
    EXPECT_EQ(r.exitCode, 2) << c.args[0] << " " << c.args[1] << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("flamectl: " + c.option, 0), 0u) << r.err;
  }
  auto noOut = runFlamectl({"fixtures", "generate", "--frames", "3"});
  EXPECT_EQ(noOut.exitCode, 2);
  EXPECT_NE(noOut.err.find("--out"), std::string::npos) << noOut.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
