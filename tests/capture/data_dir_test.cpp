// The one data-folder resolver flamectl, the studio and the demo camera use.
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "capture/CaptureSource.h"
#include "capture/DataDir.h"
#include "support/TestSupport.h"

namespace fs = std::filesystem;
using flame::capture::bundledFile;
using flame::capture::dataDir;

TEST(DataDir, TheEnvironmentWinsElseTheSourceTreesFixtures) {
  unsetenv("FLAME_DATA_DIR");
  EXPECT_EQ(fs::weakly_canonical(dataDir()), fs::weakly_canonical(flame::test::sourceDir() + "/fixtures/data"));
  EXPECT_TRUE(fs::exists(bundledFile("steady.flrec") + "/recording.json")) << bundledFile("steady.flrec");
  EXPECT_TRUE(fs::exists(bundledFile("dark.flrec") + "/recording.json")) << bundledFile("dark.flrec");

  const std::string mine = flame::test::scratchDir() + "/data";
  fs::create_directories(mine);
  setenv("FLAME_DATA_DIR", mine.c_str(), 1);
  EXPECT_EQ(dataDir(), mine);
  EXPECT_EQ(bundledFile("steady.flrec"), mine + "/steady.flrec");
  setenv("FLAME_DATA_DIR", "", 1);  // empty: as if unset
  EXPECT_EQ(fs::weakly_canonical(dataDir()), fs::weakly_canonical(flame::test::sourceDir() + "/fixtures/data"));
  unsetenv("FLAME_DATA_DIR");
}

// A copied or installed build finds the data beside it: share/flamestudio of its prefix, or a
// fixtures/data folder above it; the nearest wins, and a folder without steady.flrec does not count.
TEST(DataDir, ACopiedOrInstalledBuildFindsTheDataAboveItsExecutable) {
  // Eight folders deep, so that no folder above the scratch area (the source tree) is within reach.
  const std::string root = flame::test::scratchDir() + "/1/2/3/4/5/6/7/8";
  auto makeData = [](const std::string& dir) {
    fs::create_directories(dir + "/steady.flrec");
    flame::test::writeFile(dir + "/steady.flrec/recording.json", "{}");
  };
  fs::create_directories(root + "/prefix/bin");
  EXPECT_EQ(flame::capture::dataDirNear(root + "/prefix/bin/flamectl"), "");
  fs::create_directories(root + "/prefix/share/flamestudio");  // no steady.flrec yet: not a data folder
  EXPECT_EQ(flame::capture::dataDirNear(root + "/prefix/bin/flamectl"), "");
  makeData(root + "/prefix/share/flamestudio");
  EXPECT_EQ(flame::capture::dataDirNear(root + "/prefix/bin/flamectl"), root + "/prefix/share/flamestudio");

  // A build folder copied beside a source tree: build/cli/flamectl finds tree/fixtures/data.
  makeData(root + "/tree/fixtures/data");
  fs::create_directories(root + "/tree/build/cli");
  EXPECT_EQ(flame::capture::dataDirNear(root + "/tree/build/cli/flamectl"), root + "/tree/fixtures/data");
  // The nearer folder wins.
  makeData(root + "/tree/build/fixtures/data");
  EXPECT_EQ(flame::capture::dataDirNear(root + "/tree/build/cli/flamectl"), root + "/tree/build/fixtures/data");
  // Eight folders up is as far as it looks.
  const std::string deep = root + "/tree/a/b/c/d/e/f/g/h";
  fs::create_directories(deep);
  EXPECT_EQ(flame::capture::dataDirNear(deep + "/flamectl"), "");
  EXPECT_EQ(flame::capture::dataDirNear(root + "/tree/a/b/c/d/e/f/g/flamectl"), root + "/tree/fixtures/data");
}

#ifdef FLAME_HAVE_ARAVIS
// The demo camera streams the same folder's steady.flrec, and a generated flame when it has none.
TEST(DataDir, TheDemoCameraStreamsTheBundledFlameOfTheSameFolder) {
  auto demoDescription = [] {
    for (const auto& d : flame::capture::listDevices())
      if (d.backend == "fake") return d.description;
    return std::string();
  };
  unsetenv("FLAME_DATA_DIR");
  EXPECT_NE(demoDescription().find(bundledFile("steady.flrec")), std::string::npos) << demoDescription();
  const std::string empty = flame::test::scratchDir() + "/empty";
  fs::create_directories(empty);
  setenv("FLAME_DATA_DIR", empty.c_str(), 1);
  EXPECT_NE(demoDescription().find("generated flame"), std::string::npos) << demoDescription();
  unsetenv("FLAME_DATA_DIR");
}
#endif
