// Durable writes: atomic replace, folder commit, and clear errors that name the file.
#include <gtest/gtest.h>

#include <filesystem>

#include "capture/FileIo.h"
#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

TEST(FileIo, WriteFileAtomicReplacesTheWholeFileAndLeavesNoTemporary) {
  const std::string dir = test::scratchDir();
  const std::string path = dir + "/a.json";
  ASSERT_TRUE(capture::writeFileAtomic(path, "first\n").ok());
  ASSERT_TRUE(capture::writeFileAtomic(path, "second, longer\n").ok());
  EXPECT_EQ(test::readFile(path), "second, longer\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(FileIo, MissingFolderIsNamed) {
  const std::string path = test::scratchDir() + "/no/such/folder/a.json";
  auto s = capture::writeFileAtomic(path, "x");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find(path), std::string::npos) << s.error();
}

TEST(FileIo, FileSizeLimitFailsCleanlyAndKeepsTheOldFile) {
  const std::string path = test::scratchDir() + "/big.csv";
  ASSERT_TRUE(capture::writeFileAtomic(path, "old\n").ok());
  const bool named = test::underFileSizeLimit(4096, [&] {
    auto s = capture::writeFileAtomic(path, std::string(100000, 'x'));
    return !s.ok() && s.error().find(path) != std::string::npos &&
           s.error().find("file too large") != std::string::npos;
  });
  EXPECT_TRUE(named) << "the error did not name the file and the cause";
  EXPECT_EQ(test::readFile(path), "old\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(FileIo, CommitDurablyMovesAFolderIntoPlaceAndRefusesAnOccupiedName) {
  const std::string dir = test::scratchDir();
  fs::create_directories(dir + "/m.tmp");
  test::writeFile(dir + "/m.tmp/model.json", "{}");
  ASSERT_TRUE(capture::commitDurably(dir + "/m.tmp", dir + "/m.flmodel").ok());
  EXPECT_EQ(test::readFile(dir + "/m.flmodel/model.json"), "{}");
  EXPECT_FALSE(fs::exists(dir + "/m.tmp"));

  fs::create_directories(dir + "/n.tmp");
  test::writeFile(dir + "/n.tmp/x", "1");
  auto s = capture::commitDurably(dir + "/n.tmp", dir + "/m.flmodel");  // a non-empty folder is there
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("m.flmodel"), std::string::npos) << s.error();
  EXPECT_EQ(test::readFile(dir + "/m.flmodel/model.json"), "{}");
}

// #17 item 7: a path read from a file is resolved against the file's folder and never leads out of it.
TEST(FileIo, PathInFileResolvesInsideTheFilesFolderOnly) {
  namespace fs = std::filesystem;
  const std::string dir = flame::test::scratchDir();
  fs::create_directories(dir + "/m.flmodel/sub");
  const std::string file = dir + "/m.flmodel/model.json";
  using flame::capture::pathInFile;
  auto inside = pathInFile(file, "source.dark", "dark.fldark", "--dark");
  ASSERT_TRUE(inside) << inside.error();
  EXPECT_EQ(*inside, dir + "/m.flmodel/dark.fldark");
  auto nested = pathInFile(file, "source.dark", "sub/../sub/d.fldark", "--dark");
  ASSERT_TRUE(nested) << nested.error();
  EXPECT_EQ(*nested, dir + "/m.flmodel/sub/d.fldark");
  auto none = pathInFile(file, "source.dark", "", "--dark");
  ASSERT_TRUE(none);
  EXPECT_EQ(*none, "");
  fs::create_symlink("/etc", dir + "/m.flmodel/etc");
  for (const std::string& bad : {std::string("/etc/passwd"), std::string("../x.fldark"), std::string("sub/../../x"),
                                 std::string(".."), std::string("etc/passwd")}) {
    auto r = pathInFile(file, "source.dark", bad, "--dark");
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.error(), file + ": source.dark: " + bad + " lies outside " + dir + "/m.flmodel; pass --dark to use it");
  }
}
