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
  auto again = runFlamectl({"fixtures", "generate", "--kind", "dark", "--frames", "5", "--size", "32x24", "--out", out});
  EXPECT_EQ(again.exitCode, 1);
  EXPECT_NE(again.err.find("dark.flrec"), std::string::npos) << again.err;
  EXPECT_EQ(lines(again.err), 1u) << again.err;
  auto forced = runFlamectl({"--quiet", "fixtures", "generate", "--kind", "dark", "--frames", "5", "--size", "32x24",
                             "--out", out, "--overwrite"});
  EXPECT_EQ(forced.exitCode, 0) << forced.err;
  EXPECT_EQ(forced.out, "");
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
