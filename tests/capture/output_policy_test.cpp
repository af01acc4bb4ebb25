// The output policy and the bounded reader: what a writer may replace, and what a reader refuses.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "capture/FileIo.h"
#include "capture/OutputPolicy.h"
#include "support/TestSupport.h"

using namespace flame;
using capture::OutputKind;
namespace fs = std::filesystem;

namespace {

void writeText(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

fs::path recordingAt(const fs::path& dir) {
  writeText(dir / "recording.json", R"({"format_version": 1, "frames": 3})");
  writeText(dir / "frames.tif", std::string("II*\0", 4) + "pixels");
  writeText(dir / "frames.jsonl", "{}\n");
  return dir;
}

}  // namespace

TEST(OutputPolicy, AFolderOfUserFilesIsNeverReplacedAsARecording) {
  const fs::path dir = fs::path(test::scratchDir()) / "P1";
  writeText(dir / "notes.txt", "my notes");
  writeText(dir / "sub" / "data.bin", "data");
  for (OutputKind k : {OutputKind::Recording, OutputKind::Model, OutputKind::ImageFolder}) {
    auto s = capture::checkReplaceable(dir.string(), k);
    ASSERT_FALSE(s.ok()) << capture::outputKindName(k);
    EXPECT_NE(s.error().find(dir.string() + ": is a folder holding notes.txt and 1 more, not "), std::string::npos)
        << s.error();
    EXPECT_NE(s.error().find("it was not replaced"), std::string::npos) << s.error();
  }
  EXPECT_TRUE(fs::exists(dir / "sub" / "data.bin"));
}

TEST(OutputPolicy, AnOutputOfTheSameKindMayBeReplaced) {
  const fs::path root = test::scratchDir();
  const fs::path rec = recordingAt(root / "a.flrec");
  EXPECT_TRUE(capture::checkReplaceable(rec.string(), OutputKind::Recording).ok());
  EXPECT_FALSE(capture::checkReplaceable(rec.string(), OutputKind::Model).ok());
  EXPECT_EQ(capture::describePath(rec.string()), "a recording");

  writeText(root / "m.flmodel" / "model.json", R"({"format": "flame-model", "format_version": 1})");
  writeText(root / "m.flmodel" / "params.csv", "a,b\n1,2\n");
  EXPECT_TRUE(capture::checkReplaceable((root / "m.flmodel").string(), OutputKind::Model).ok());
  EXPECT_FALSE(capture::checkReplaceable((root / "m.flmodel").string(), OutputKind::Recording).ok());

  writeText(root / "pngs" / "frame_000000.png", "png");
  EXPECT_TRUE(capture::checkReplaceable((root / "pngs").string(), OutputKind::ImageFolder).ok());
  writeText(root / "pngs" / "holiday.jpg", "jpg");
  EXPECT_FALSE(capture::checkReplaceable((root / "pngs").string(), OutputKind::ImageFolder).ok());

  writeText(root / "v.mp4", std::string("\0\0\0\x18", 4) + "ftypisom" + std::string(12, '\0'));
  EXPECT_TRUE(capture::checkReplaceable((root / "v.mp4").string(), OutputKind::Video).ok());
  writeText(root / "thesis.mp4", "not a video at all");
  EXPECT_FALSE(capture::checkReplaceable((root / "thesis.mp4").string(), OutputKind::Video).ok());

  writeText(root / "d.fldark", std::string("II+\0", 4) + "rest");
  EXPECT_TRUE(capture::checkReplaceable((root / "d.fldark").string(), OutputKind::Dark).ok());
  writeText(root / "sel.json", R"({"format": "flame-selection"})");
  EXPECT_TRUE(capture::checkReplaceable((root / "sel.json").string(), OutputKind::JsonFile).ok());
  EXPECT_FALSE(capture::checkReplaceable((root / "d.fldark").string(), OutputKind::JsonFile).ok());
  writeText(root / "p.csv", "x,y\n1,2\n");
  EXPECT_TRUE(capture::checkReplaceable((root / "p.csv").string(), OutputKind::CsvFile).ok());
  EXPECT_FALSE(capture::checkReplaceable((root / "d.fldark").string(), OutputKind::CsvFile).ok());

  // A recording with a user's file added inside is not only a recording any more.
  writeText(rec / "notes.txt", "lab notes");
  EXPECT_FALSE(capture::checkReplaceable(rec.string(), OutputKind::Recording).ok());
}

TEST(OutputPolicy, EmptyThingsAndFreshPathsAreFine) {
  const fs::path root = test::scratchDir();
  EXPECT_TRUE(capture::outputIsFresh((root / "nothing").string()));
  EXPECT_TRUE(capture::checkReplaceable((root / "nothing").string(), OutputKind::Recording).ok());
  fs::create_directories(root / "empty");
  EXPECT_TRUE(capture::checkReplaceable((root / "empty").string(), OutputKind::Model).ok());
  EXPECT_FALSE(capture::outputIsFresh((root / "empty").string()));
}

TEST(OutputPolicy, TheInputIsNeverTheOutput) {
  const fs::path root = test::scratchDir();
  const fs::path rec = recordingAt(root / "S.flrec");
  const auto same = capture::checkReplaceable(rec.string(), OutputKind::Recording, {rec.string()});
  ASSERT_FALSE(same.ok());
  EXPECT_NE(same.error().find("is the input " + rec.string()), std::string::npos) << same.error();

  // Spelt differently: through "..", and through a symbolic link.
  const std::string dotted = (root / "x" / ".." / "S.flrec").string();
  fs::create_directories(root / "x");
  EXPECT_FALSE(capture::checkReplaceable(dotted, OutputKind::Recording, {rec.string()}).ok());
  fs::create_directory_symlink(rec, root / "link.flrec");
  EXPECT_FALSE(capture::checkReplaceable((root / "link.flrec").string(), OutputKind::Recording, {rec.string()}).ok());

  const auto inside = capture::checkReplaceable((rec / "out.mp4").string(), OutputKind::Video, {rec.string()});
  ASSERT_FALSE(inside.ok());
  EXPECT_NE(inside.error().find("lies inside the input"), std::string::npos) << inside.error();
  fs::create_directories(root / "parent");
  const fs::path nested = recordingAt(root / "parent" / "in.flrec");
  const auto holds = capture::checkReplaceable((root / "parent").string(), OutputKind::Recording, {nested.string()});
  ASSERT_FALSE(holds.ok());
  EXPECT_NE(holds.error().find("holds the input"), std::string::npos) << holds.error();

  // A hard link to the input is the input.
  writeText(root / "series.csv", "a,b\n1,2\n");
  ASSERT_EQ(::link((root / "series.csv").c_str(), (root / "alias.csv").c_str()), 0);
  EXPECT_FALSE(
      capture::checkReplaceable((root / "alias.csv").string(), OutputKind::CsvFile, {(root / "series.csv").string()})
          .ok());
  // A sibling with a common prefix is not inside.
  EXPECT_TRUE(capture::checkReplaceable((root / "S.flrec2").string(), OutputKind::Recording, {rec.string()}).ok());
}

TEST(BoundedRead, RefusesDevicesFifosFoldersAndLargeFiles) {
  const fs::path root = test::scratchDir();
  auto dev = capture::readBoundedFile("/dev/zero", 1 << 20);
  ASSERT_FALSE(dev.ok());
  EXPECT_EQ(dev.error(), "/dev/zero: is not a regular file (a device, FIFO or socket)");

  const std::string fifo = (root / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto f = capture::readBoundedFile(fifo, 1 << 20);  // must return at once, with no writer
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().find(fifo + ": is not a regular file"), std::string::npos) << f.error();

  auto d = capture::readBoundedFile(root.string(), 1 << 20);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().find("is a folder"), std::string::npos) << d.error();

  writeText(root / "big.json", std::string(5000, ' '));
  auto big = capture::readBoundedFile((root / "big.json").string(), 4096);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.error().find("is 5000 bytes, more than the 4096 bytes"), std::string::npos) << big.error();

  writeText(root / "ok.json", "{\"a\": 1}");
  auto ok = capture::readBoundedFile((root / "ok.json").string(), 4096);
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ(*ok, "{\"a\": 1}");

  auto missing = capture::readBoundedFile((root / "none.json").string(), 4096);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("none.json: cannot open"), std::string::npos) << missing.error();
}

TEST(OutputPolicy, AFixtureRecordingWithItsGroundTruthIsARecording) {
  // flamectl fixtures generate --overwrite replaces its own recordings, which hold the ground truth.
  const fs::path root = test::scratchDir();
  const fs::path rec = recordingAt(root / "f.flrec");
  writeText(rec / "fixture.json", "{}");
  writeText(rec / "truth.jsonl", "{}\n");
  EXPECT_TRUE(capture::checkReplaceable(rec.string(), OutputKind::Recording).ok());
  EXPECT_EQ(capture::describePath(rec.string()), "a recording");
}

TEST(OutputPolicy, ALargeJsonFileIsStillAJsonFile) {
  // A selection of a long recording is larger than what is parsed for a marker: it is recognised
  // by its opening bracket; a large binary file is not.
  const fs::path root = test::scratchDir();
  const fs::path big = root / "long.sel.json";
  writeText(big, "{\n \"frames\": [" + std::string(17u << 20, ' ') + "]}\n");
  EXPECT_TRUE(capture::checkReplaceable(big.string(), OutputKind::JsonFile).ok());
  const fs::path blob = root / "blob.json";
  writeText(blob, std::string(17u << 20, '\0'));
  EXPECT_FALSE(capture::checkReplaceable(blob.string(), OutputKind::JsonFile).ok());
}
