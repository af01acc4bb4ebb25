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
