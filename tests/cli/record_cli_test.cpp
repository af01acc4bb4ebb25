// flamectl info / record / convert end to end, checked with Python's tifffile, plus their bad inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "capture/RecordingReader.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

namespace {
// A multi-page TIFF of the synthetic frames: the reference tifffile compares against.
std::string writeReferenceStack(const std::string& dir, int w, int h, int n) {
  std::vector<cv::Mat> pages;
  for (int i = 0; i < n; ++i) pages.push_back(test::syntheticFrame(w, h, i).image);
  std::string path = dir + "/reference.tif";
  // Uncompressed: Debian's tifffile decodes deflate but not OpenCV's default LZW.
  EXPECT_TRUE(cv::imwritemulti(path, pages, {cv::IMWRITE_TIFF_COMPRESSION, 1}));
  return path;
}
}  // namespace

TEST(RecordCli, RecordsAReplayThatTifffileReadsBitIdentical) {
  std::string dir = test::scratchDir();
  test::writeSyntheticRecording(dir + "/src.flrec", 80, 60, 200);
  std::string ref = writeReferenceStack(dir, 80, 60, 200);
  auto r = test::runFlamectl({"record", "--source", "replay:" + dir + "/src.flrec", "--frames", "200", "--out",
                              dir + "/x.flrec", "--fast", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["received"], 200);
  EXPECT_EQ(j["written"], 200);
  EXPECT_EQ(j["dropped"], 0);
  EXPECT_EQ(j["stop_reason"], "frame_count");
  auto py = test::run({"/usr/bin/python3", test::sourceDir() + "/tests/cli/check_tifffile.py", dir + "/x.flrec", ref});
  ASSERT_EQ(py.exitCode, 0) << py.out << py.err;
  EXPECT_NE(py.out.find("pages 200 identical"), std::string::npos);

  auto info = test::runFlamectl({"info", dir + "/x.flrec", "--json"});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  auto ij = nlohmann::json::parse(info.out);
  EXPECT_EQ(ij["frames"], 200);
  EXPECT_EQ(ij["bit_depth"], 12);
  EXPECT_EQ(ij["fps"], 40.0);
  EXPECT_EQ(ij["frames_dropped"], 0);
  EXPECT_NEAR(ij["duration_s"].get<double>(), 5.0, 1e-6);
  EXPECT_EQ(ij["complete"], true);
  EXPECT_EQ(ij["stop_reason"], "frame_count");
  EXPECT_EQ(ij["ended_early"], false);
  auto text = test::runFlamectl({"info", dir + "/x.flrec"});
  EXPECT_NE(text.out.find("80x60, 12-bit"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("complete (frame_count)"), std::string::npos) << text.out;
}

TEST(RecordCli, RecordsTheSteadyFixtureBitIdentical) {
  // The committed fixture replayed as a camera for 200 frames; tifffile compares every page with
  // the fixture's own pages.
  std::string dir = test::scratchDir();
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  auto r = test::runFlamectl(
      {"record", "--source", "replay:" + fixture, "--frames", "200", "--out", dir + "/x.flrec", "--fast"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  // A replay has one format: nothing was chosen, and the summary does not say otherwise.
  EXPECT_NE(r.out.find("pixel format Mono12, 12-bit (the only one the source offers)"), std::string::npos) << r.out;
  auto py = test::run({"/usr/bin/python3", test::sourceDir() + "/tests/cli/check_tifffile.py", dir + "/x.flrec",
                       fixture + "/frames.tif"});
  ASSERT_EQ(py.exitCode, 0) << py.out << py.err;
  EXPECT_NE(py.out.find("pages 200 identical"), std::string::npos);
}

TEST(RecordCli, RecordBySecondsAtTheRecordedRate) {
  std::string dir = test::scratchDir();
  test::writeSyntheticRecording(dir + "/src.flrec", 16, 16, 400);
  auto r = test::runFlamectl(
      {"record", "--source", "replay:" + dir + "/src.flrec", "--seconds", "0.5", "--out", dir + "/s.flrec", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  // 40 fps for half a second: about 20 frames (scheduling may add or take one or two).
  EXPECT_GE(j["written"].get<int>(), 15);
  EXPECT_LE(j["written"].get<int>(), 25);
  EXPECT_EQ(j["stop_reason"], "duration");
}

TEST(RecordCli, ConvertsAnImageFolderAndATiffStack) {
  std::string dir = test::scratchDir();
  fs::create_directories(dir + "/imgs");
  for (int i = 0; i < 5; ++i)
    cv::imwrite(dir + "/imgs/f" + std::to_string(i) + ".png", test::syntheticFrame(30, 20, i).image);
  auto r = test::runFlamectl({"convert", dir + "/imgs", "--out", dir + "/c.flrec", "--fps", "25"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto rec = capture::RecordingReader::open(dir + "/c.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->size(), 5u);
  EXPECT_EQ((*rec)->info().fps, 25.0);
  EXPECT_EQ((*rec)->info().stopReason, "end_of_input");
  capture::Frame f;
  ASSERT_TRUE((*rec)->read(4, f).ok());
  EXPECT_EQ(cv::norm(f.image, test::syntheticFrame(30, 20, 4).image, cv::NORM_INF), 0.0);

  std::string ref = writeReferenceStack(dir, 30, 20, 7);
  r = test::runFlamectl({"convert", ref, "--out", dir + "/t.flrec"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto py = test::run({"/usr/bin/python3", test::sourceDir() + "/tests/cli/check_tifffile.py", dir + "/t.flrec", ref});
  EXPECT_EQ(py.exitCode, 0) << py.err;
}

// #17 item 10: a folder of f1..f12 (PNG and TIFF mixed) is converted in natural order, checked by
// each frame's content; f01 beside f1 is refused naming the folder and both files.
// flamectl convert of an MP4 cut short: exit 1, one line naming the file and how many frames it
// announces and decodes, and no recording (issue #17 item 9: it said "converted 109 frames").
TEST(RecordCli, ATruncatedVideoIsNotConvertedAsIfWhole) {
  if (!test::haveProgram("ffmpeg")) GTEST_SKIP() << "ffmpeg is not installed";
  const std::string dir = test::scratchDir(), whole = dir + "/whole.mp4", cut = dir + "/cut.mp4";
  auto made = test::run({"ffmpeg", "-loglevel", "error", "-f", "lavfi", "-i", "testsrc=size=64x48:rate=25", "-frames:v",
                         "400", "-c:v", "mpeg4", "-movflags", "+faststart", whole});
  ASSERT_EQ(made.exitCode, 0) << made.err;
  const std::string bytes = test::readFile(whole);
  test::writeFile(cut, bytes.substr(0, bytes.size() / 3));
  auto r = test::runFlamectl({"convert", cut, "--out", dir + "/cut.flrec"});
  EXPECT_EQ(r.exitCode, 1) << r.out << r.err;
  EXPECT_NE(r.err.find(cut + ": truncated or damaged: the container announces 400 frames but only "), std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/cut.flrec"));
  auto ok = test::runFlamectl({"convert", whole, "--out", dir + "/whole.flrec"});
  ASSERT_EQ(ok.exitCode, 0) << ok.err;
  EXPECT_NE(ok.out.find("converted 400 frames"), std::string::npos) << ok.out;
}

namespace {

/// `png` with a tEXt chunk whose CRC is wrong inserted after IHDR: libpng warns about it and reads on.
std::string withDamagedTextChunk(std::string png) {
  const std::string chunk =
      std::string("\0\0\0\x0d", 4) + std::string("tEXtComment\0hello", 17) + std::string("\0\0\0\x01", 4);
  return png.insert(8 + 25, chunk);  // signature, then IHDR (length, type, 13 bytes, CRC)
}

}  // namespace

// #17 item 14: one line on stderr, never the libraries' own. libpng printed "libpng warning: tEXt:
// CRC error" for each damaged text chunk and "libpng error: Read Error" before our line; OpenCV and
// FFmpeg their own (the truncated video above); now PNGs are decoded with handlers of our own.
TEST(RecordCli, ImageLibrariesPrintNothingOfTheirOwn) {
  const std::string dir = test::scratchDir();
  fs::create_directories(dir + "/warned");
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 3; ++i) {
    cv::Mat m(12, 16, CV_16UC1, cv::Scalar(100 * (i + 1)));
    m.at<uint16_t>(3, 4) = 4095;
    frames.push_back(m);
    std::vector<uchar> png;
    ASSERT_TRUE(cv::imencode(".png", m, png));
    test::writeFile(dir + "/warned/f" + std::to_string(i) + ".png",
                    withDamagedTextChunk(std::string(png.begin(), png.end())));
  }
  // Damaged only in a text chunk: read whole and silently, pixel for pixel.
  auto ok = test::runFlamectl({"--quiet", "convert", dir + "/warned", "--out", dir + "/w.flrec"});
  EXPECT_EQ(ok.exitCode, 0) << ok.err;
  EXPECT_EQ(ok.err, "");
  auto rec = capture::RecordingReader::open(dir + "/w.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  ASSERT_EQ((*rec)->size(), 3u);
  capture::Frame f;
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_TRUE((*rec)->read(i, f).ok());
    EXPECT_EQ(cv::norm(f.image, frames[i], cv::NORM_INF), 0.0) << i;
  }
  // Cut short: one line naming the file, nothing written.
  fs::create_directories(dir + "/cut");
  for (int i = 0; i < 2; ++i) fs::copy(dir + "/warned/f" + std::to_string(i) + ".png", dir + "/cut");
  const std::string whole = test::readFile(dir + "/warned/f2.png");
  test::writeFile(dir + "/cut/f2.png", whole.substr(0, 70));
  auto cut = test::runFlamectl({"convert", dir + "/cut", "--out", dir + "/c.flrec"});
  EXPECT_EQ(cut.exitCode, 1);
  EXPECT_EQ(cut.err.rfind("flamectl: " + dir + "/cut/f2.png: not a readable PNG (libpng: ", 0), 0u) << cut.err;
  EXPECT_EQ(std::count(cut.err.begin(), cut.err.end(), '\n'), 1) << cut.err;
  EXPECT_FALSE(fs::exists(dir + "/c.flrec"));
  // A TIFF that is not one, among TIFFs: OpenCV's own warning lines stay off stderr too.
  fs::create_directories(dir + "/tiffs");
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(cv::imwrite(dir + "/tiffs/f" + std::to_string(i) + ".tif", frames[i]));
  test::writeFile(dir + "/tiffs/f2.tif", "II*\0garbage that is no TIFF directory");
  auto tif = test::runFlamectl({"convert", dir + "/tiffs", "--out", dir + "/t.flrec"});
  EXPECT_EQ(tif.exitCode, 1);
  EXPECT_NE(tif.err.find("f2.tif"), std::string::npos) << tif.err;
  EXPECT_EQ(std::count(tif.err.begin(), tif.err.end(), '\n'), 1) << tif.err;
  EXPECT_FALSE(fs::exists(dir + "/t.flrec"));
}

TEST(RecordCli, ConvertsAnImageFolderInNaturalOrder) {
  std::string dir = test::scratchDir();
  fs::create_directories(dir + "/imgs");
  for (int i = 1; i <= 12; ++i) {
    const std::string ext = i % 3 == 0 ? ".tif" : ".png";
    ASSERT_TRUE(cv::imwrite(dir + "/imgs/f" + std::to_string(i) + ext, cv::Mat(20, 30, CV_16UC1, cv::Scalar(i * 300))));
  }
  auto info = test::runFlamectl({"info", dir + "/imgs", "--json"});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["frames"], 12);
  auto r = test::runFlamectl({"convert", dir + "/imgs", "--out", dir + "/c.flrec"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto rec = capture::RecordingReader::open(dir + "/c.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  ASSERT_EQ((*rec)->size(), 12u);
  capture::Frame f;
  for (std::size_t i = 0; i < 12; ++i) {
    ASSERT_TRUE((*rec)->read(i, f).ok());
    EXPECT_EQ(f.image.at<uint16_t>(5, 5), (i + 1) * 300) << "frame " << i << " should be f" << i + 1;
  }

  ASSERT_TRUE(cv::imwrite(dir + "/imgs/f01.png", cv::Mat(20, 30, CV_16UC1, cv::Scalar(1))));
  auto bad = test::runFlamectl({"convert", dir + "/imgs", "--out", dir + "/d.flrec"});
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_EQ(bad.err, "flamectl: " + dir +
                         "/imgs: f01.png and f1.png differ only in leading zeros, so the frame order is unclear; "
                         "rename one of them\n");
  EXPECT_FALSE(fs::exists(dir + "/d.flrec"));
}

TEST(RecordCli, BadInputsGiveOneLineErrorsAndExitCodes) {
  std::string dir = test::scratchDir();
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string needle;
  };
  test::writeSyntheticRecording(dir + "/ok.flrec", 8, 8, 3);
  fs::create_directories(dir + "/empty");
  test::writeFile(dir + "/zero.tif", "");
  test::writeSyntheticRecording(dir + "/liar.flrec", 8, 8, 3);
  {
    nlohmann::json j = nlohmann::json::parse(test::readFile(dir + "/liar.flrec/recording.json"));
    j["frames_received"] = 1;
    test::writeFile(dir + "/liar.flrec/recording.json", j.dump());
  }
  const std::vector<Case> cases = {
      {{"info", dir + "/missing.flrec"}, 1, "missing.flrec: no such"},
      {{"info", dir + "/empty"}, 1, "empty: folder holds no PNG or TIFF images"},
      {{"info", dir + "/zero.tif"}, 1, "zero.tif: empty file"},
      {{"record", "--source", "replay:" + dir + "/missing.flrec", "--frames", "3", "--out", dir + "/o.flrec"},
       1,
       "missing.flrec"},
      {{"record", "--source", "replay:" + dir + "/ok.flrec", "--out", dir + "/o.flrec"}, 2, "--frames or --seconds"},
      {{"record", "--source", "replay:" + dir + "/ok.flrec", "--frames", "3", "--seconds", "1", "--out",
        dir + "/o.flrec"},
       2,
       "only one"},
      {{"record", "--source", "replay:" + dir + "/ok.flrec", "--frames", "3", "--roi", "1,2,x,4", "--out",
        dir + "/o.flrec"},
       2,
       "--roi"},
      {{"record", "--source", "replay:" + dir + "/ok.flrec", "--frames", "3", "--out", dir + "/ok.flrec"},
       1,
       "already exists"},
      {{"record", "--source", "replay:" + dir + "/ok.flrec", "--frames", "3", "--exposure-us", "100", "--out",
        dir + "/o2.flrec"},
       1,
       "exposure cannot be set"},
      {{"record", "--source", "nonsense:thing", "--frames", "3", "--out", dir + "/o3.flrec"}, 1, "unknown source"},
      {{"record", "--frames", "3"}, 2, "--source"},
      {{"record", "--source", "replay:" + dir + "/ok.flrec", "--frames", "3", "--sync-seconds", "-1", "--out",
        dir + "/o.flrec"},
       2,
       "--sync-seconds: must lie in [0, 86400] (0: no flush by time), got -1"},
      {{"record", "--source", "replay:" + dir + "/ok.flrec", "--frames", "3", "--incomplete", "sometimes", "--out",
        dir + "/o.flrec"},
       2,
       "--incomplete: 'sometimes' is neither keep nor drop"},
      {{"convert", dir + "/ok.flrec", "--out", dir + "/c.flrec", "--bit-depth", "14"}, 2, "--bit-depth"},
      // #17 item 12: a NaN or absurd rate is refused, not taken as "the input's".
      {{"convert", dir + "/ok.flrec", "--out", dir + "/c.flrec", "--fps", "nan"},
       2,
       "--fps: must lie in (0, 1000000], got nan"},
      {{"convert", dir + "/ok.flrec", "--out", dir + "/c.flrec", "--fps", "1e300"},
       2,
       "--fps: must lie in (0, 1000000], got 1e+300"},
      {{"info", dir + "/liar.flrec"}, 1, "liar.flrec/recording.json: frames_received 1 is fewer than frames_written 3"},
      {{"frobnicate"}, 2, "frobnicate"},
      // The demo's size is the demo camera's: checked before anything is made.
      {{"demo", "--out", dir + "/demo", "--size", "big"}, 2, "--size"},
      {{"demo", "--out", dir + "/demo", "--size", "4096x4096"}, 2, "--size: 4096x4096 must lie within 32x32"},
      {{"demo", "--out", dir + "/demo", "--size", "16x16"}, 2, "--size: 16x16 must lie within 32x32"},
      {{"demo", "--out", dir + "/demo", "--size", "256x256", "--source", "replay:" + dir + "/ok.flrec"},
       2,
       "--size: sets the demo camera's size; it cannot apply to --source"},
      {{"demo", "--out", dir + "/demo", "--scene-only", "--size", "128x128"}, 2, "--scene-only: at 128x128"},
      {{"demo", "--out", dir + "/demo", "--scene-only", "--source", "replay:" + dir + "/ok.flrec"},
       2,
       "--scene-only: makes the demo camera's scene"},
  };
  for (const Case& c : cases) {
    auto r = test::runFlamectl(c.args);
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exitCode, c.code) << joined << "\n" << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << joined << "\nstderr: " << r.err;
    EXPECT_EQ(r.err.find("flamectl: "), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir + "/o.flrec"));
  EXPECT_FALSE(fs::exists(dir + "/c.flrec"));
  EXPECT_FALSE(fs::exists(dir + "/demo"));
}

TEST(RecordCli, EveryCommandHasHelp) {
  auto top = test::runFlamectl({"--help"});
  ASSERT_EQ(top.exitCode, 0);
  for (const char* cmd : {"info", "record", "convert", "demo"}) {
    EXPECT_NE(top.out.find(cmd), std::string::npos) << cmd;
    auto r = test::runFlamectl({cmd, "--help"});
    EXPECT_EQ(r.exitCode, 0) << cmd;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << cmd;
  }
}

// The demo's scene is made once and streamed again; one whose fixture.json is damaged (a value of
// another type) or of another size is made again, never trusted and never a crash.
TEST(RecordCli, TheDemoSceneIsMadeOnceAndADamagedOneIsMadeAgain) {
  const std::string dir = test::scratchDir() + "/demo";
  auto first = test::runFlamectl({"demo", "--out", dir, "--scene-only", "--size", "48x64"});
  ASSERT_EQ(first.exitCode, 0) << first.err;
  EXPECT_NE(first.out.find("a candle simulated at 48x64"), std::string::npos) << first.out;
  EXPECT_TRUE(fs::exists(dir + "/scene/steady.flrec/recording.json"));
  EXPECT_TRUE(fs::exists(dir + "/scene/dark.flrec/recording.json"));
  auto again = test::runFlamectl({"demo", "--out", dir, "--scene-only", "--size", "48x64"});
  ASSERT_EQ(again.exitCode, 0) << again.err;
  EXPECT_NE(again.out.find("is already made"), std::string::npos) << again.out;
  std::string meta = test::readFile(dir + "/scene/steady.flrec/fixture.json");
  const std::size_t at = meta.find("\"width\": 48");
  ASSERT_NE(at, std::string::npos) << meta;
  meta.replace(at, std::string("\"width\": 48").size(), "\"width\": \"wide\"");
  test::writeFile(dir + "/scene/steady.flrec/fixture.json", meta);
  auto damaged = test::runFlamectl({"demo", "--out", dir, "--scene-only", "--size", "48x64"});
  ASSERT_EQ(damaged.exitCode, 0) << damaged.err;
  EXPECT_NE(damaged.out.find("a candle simulated at 48x64"), std::string::npos) << damaged.out;
  EXPECT_NE(test::readFile(dir + "/scene/steady.flrec/fixture.json").find("\"width\": 48"), std::string::npos);
  auto resized = test::runFlamectl({"demo", "--out", dir, "--scene-only", "--size", "64x48"});
  ASSERT_EQ(resized.exitCode, 0) << resized.err;
  EXPECT_NE(resized.out.find("a candle simulated at 64x48"), std::string::npos) << resized.out;
}
