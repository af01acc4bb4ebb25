// flamectl record --auto-exposure: its bad options and sources without an exposure control (the demo camera's runs are
// in tests/integration/aravis).
#include <gtest/gtest.h>

#include <filesystem>

#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

TEST(AutoExposureCli, ABadTargetOrAnOptionWithoutAutoExposureIsAUsageErrorNamingTheOption) {
  const std::string dir = test::scratchDir();
  const std::string steady = test::sourceDir() + "/fixtures/data/steady.flrec";
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const Case cases[] = {
      {{"--auto-exposure", "--ae-target", "1.5"}, "--ae-target: must lie in (0, 1)"},
      {{"--auto-exposure", "--ae-target", "0"}, "--ae-target: must lie in (0, 1)"},
      {{"--auto-exposure", "--ae-target", "-0.3"}, "--ae-target: must lie in (0, 1)"},
      {{"--auto-exposure", "--ae-target", "nan"}, "--ae-target: must lie in (0, 1)"},
      {{"--auto-exposure", "--ae-target", "high"}, "--ae-target"},
      {{"--ae-target", "0.8"}, "--ae-target: needs --auto-exposure"},
      {{"--ae-max-frames", "50"}, "--ae-max-frames: needs --auto-exposure"},
      {{"--auto-exposure", "--ae-max-frames", "0"}, "--ae-max-frames: must be at least 1"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args{"record", "--source", "replay:" + steady, "--frames", "5", "--out", dir + "/x.flrec"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    auto r = test::runFlamectl(args);
    EXPECT_EQ(r.exitCode, 2) << c.says << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir + "/x.flrec"));
  }
}

TEST(AutoExposureCli, AReplayHasNoExposureToSetSoNothingIsRecorded) {
  const std::string dir = test::scratchDir();
  const std::string steady = test::sourceDir() + "/fixtures/data/steady.flrec";
  auto r = test::runFlamectl(
      {"record", "--source", "replay:" + steady, "--frames", "5", "--out", dir + "/x.flrec", "--auto-exposure"});
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("replay:" + steady + ": has no exposure control"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/x.flrec"));
}
