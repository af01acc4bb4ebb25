// Binning and decimation over GigE Vision on loopback: the demo camera sums and skips as a sensor does, flamectl
// record sets and reads them back into recording.json, bad values are refused by name; arv-fake-gv-camera-0.8 too.
#include <algorithm>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/Acquisition.h"
#include "capture/RecordingReader.h"
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/DemoCamera.h"
#include "support/GigeFakes.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

namespace fs = std::filesystem;
using namespace flame::capture;
using flame::test::ExternalFake;
using flame::test::kFakeTool;
using flame::test::LoopbackLock;
using flame::test::runFlamectl;

namespace {

// 256x192: binned and decimated frames stay above the ~8 KB below which the demo camera loses the
// last packet of every frame (a fault of the loopback fake seen at any small ROI, not of binning).
constexpr int kW = 256, kH = 192;

std::string demoUri(const std::string& dir, const std::string& name) {
  const std::string source = dir + "/demo-source.flrec";
  if (!fs::exists(source)) flame::test::writeSyntheticRecording(source, kW, kH, 20, 40.0);
  return "fake:" + name + "?recording=" + source;
}

std::size_t lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// The frames that arrive, copied with their ids on the source's thread (they are small).
class FrameLog : public FrameConsumer {
 public:
  std::string name() const override { return "log"; }
  bool offer(const FrameRef& frame) override {
    std::lock_guard lock(mutex);
    ids.push_back(frame->info.frameId);
    images.push_back(frame->image.clone());
    return true;
  }
  std::size_t size() {
    std::lock_guard lock(mutex);
    return ids.size();
  }
  std::mutex mutex;
  std::vector<uint64_t> ids;
  std::vector<cv::Mat> images;
};

// Streams until `n` frames have come, and returns the last with its id.
std::pair<uint64_t, cv::Mat> streamed(CaptureSource& source, std::size_t n) {
  FrameLog log;
  Acquisition acq(source);
  acq.addConsumer(log);
  EXPECT_TRUE(acq.start().ok());
  EXPECT_TRUE(flame::test::waitUntil([&] { return log.size() >= n; }, 30.0)) << "no frames";
  acq.stop();
  std::lock_guard lock(log.mutex);
  if (log.ids.empty()) return {0, cv::Mat()};
  return {log.ids.back(), log.images.back()};
}

// Written here, apart from DemoCamera::binAndDecimate: the sum of each b.h x b.v block of the
// source at every (d.h, d.v)-th binned pixel, clipped at 4095.
cv::Mat expected(const cv::Mat& src, PixelFactor b, PixelFactor d) {
  cv::Mat out(src.rows / (b.v * d.v), src.cols / (b.h * d.h), CV_16UC1);
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      int sum = 0;
      for (int i = 0; i < b.v; ++i)
        for (int j = 0; j < b.h; ++j) sum += src.at<uint16_t>((y * d.v) * b.v + i, (x * d.h) * b.h + j);
      out.at<uint16_t>(y, x) = static_cast<uint16_t>(std::min(sum, 4095));
    }
  return out;
}

}  // namespace

TEST(Binning, ParsesHxVAndNAndRefusesEverythingElseNamingTheOption) {
  auto two = parsePixelFactor("2x1", "--binning");
  ASSERT_TRUE(two.ok()) << two.error();
  EXPECT_EQ(*two, (PixelFactor{2, 1}));
  EXPECT_EQ(*parsePixelFactor("4", "--binning"), (PixelFactor{4, 4}));
  EXPECT_EQ(*parsePixelFactor("3X2", "--decimation"), (PixelFactor{3, 2}));
  for (const char* bad : {"", "x", "2x", "x2", "2y2", "-2", "2x-1", "2.5", "2x2x2", "abc", "100"}) {
    auto r = parsePixelFactor(bad, "--binning");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().rfind("--binning: ", 0), 0u) << r.error();
  }
  for (const char* zero : {"0", "0x2", "2x0", "65x1"}) {
    auto r = parsePixelFactor(zero, "--decimation");
    ASSERT_FALSE(r.ok()) << zero;
    EXPECT_NE(r.error().find("each factor must be a whole number in 1..64"), std::string::npos) << r.error();
  }
}

TEST(Binning, TheDemoCameraSumsEachBinSkipsDecimatedPixelsAndItsFramesShrinkByTheFactor) {
  LoopbackLock lock;
  const std::string dir = flame::test::scratchDir();
  auto opened = openSource(demoUri(dir, "bindemo"));
  ASSERT_TRUE(opened.ok()) << opened.error();
  auto& source = dynamic_cast<AravisSource&>(**opened);
  const DemoCamera& demo = *source.demoCamera();
  const SourceCapabilities caps = source.capabilities();
  ASSERT_TRUE(caps.binningSupported());
  ASSERT_TRUE(caps.decimationSupported());
  EXPECT_EQ(caps.binningH.max, 16);
  EXPECT_EQ(caps.decimationV.min, 1);
  EXPECT_EQ(caps.decimationV.max, 8);
  EXPECT_EQ(source.info().binning, (PixelFactor{1, 1}));
  EXPECT_EQ(source.info().decimation, (PixelFactor{1, 1})) << "a decimation register never written reads 1";
  EXPECT_EQ(source.info().width, kW);

  const struct { PixelFactor binning, decimation; } cases[] = {{{2, 2}, {1, 1}}, {{2, 1}, {1, 2}}, {{1, 1}, {2, 2}}};
  for (const auto& c : cases) {
    SCOPED_TRACE("binning " + c.binning.toString() + ", decimation " + c.decimation.toString());
    ASSERT_TRUE(source.setBinning(c.binning).ok());
    ASSERT_TRUE(source.setDecimation(c.decimation).ok());
    EXPECT_EQ(source.info().binning, c.binning);
    EXPECT_EQ(source.info().decimation, c.decimation);
    EXPECT_EQ(source.info().width, kW / (c.binning.h * c.decimation.h));
    EXPECT_EQ(source.info().height, kH / (c.binning.v * c.decimation.v));
    auto [id, image] = streamed(source, 4);
    ASSERT_FALSE(image.empty());
    ASSERT_EQ(image.cols, source.info().width);
    ASSERT_EQ(image.rows, source.info().height);
    auto index = demo.sourceIndexOfId(static_cast<uint16_t>(id & 0xFFFF));
    ASSERT_TRUE(index.has_value());
    Frame src;
    ASSERT_TRUE(demo.sourceFrame(*index, src).ok());
    const cv::Mat want = expected(src.image, c.binning, c.decimation);
    EXPECT_EQ(cv::countNonZero(image != want), 0) << "the frame is not the source summed and decimated";
    if (c.binning.h * c.binning.v > 1) {
      double srcMax = 0, outMax = 0;
      cv::minMaxLoc(src.image, nullptr, &srcMax);
      cv::minMaxLoc(image, nullptr, &outMax);
      EXPECT_GT(outMax, srcMax) << "binned pixels are sums: brighter";
    }
  }
  ASSERT_TRUE(source.setBinning({1, 1}).ok());
  ASSERT_TRUE(source.setDecimation({1, 1}).ok());
  EXPECT_EQ(source.info().width, kW) << "back to the whole sensor";
  EXPECT_EQ(source.info().height, kH);

  // Out of range: refused before anything is written, naming the option, the feature and the range.
  flame::Status bad = source.setBinning({32, 2});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("fake:bindemo: --binning 32x2: BinningHorizontal 32 is out of the camera's range 1..16"),
            std::string::npos)
      << bad.error();
  bad = source.setDecimation({1, 9});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("--decimation 1x9: DecimationVertical 9 is out of the camera's range 1..8"),
            std::string::npos)
      << bad.error();
  EXPECT_EQ(source.info().binning, (PixelFactor{1, 1}));
  EXPECT_EQ(source.info().width, kW);
}

TEST(Binning, FlamectlRecordsTheBinnedFramesAndRecordingJsonAndInfoSayTheFactors) {
  LoopbackLock lock;
  const std::string dir = flame::test::scratchDir();
  const std::string out = dir + "/binned.flrec";
  auto r = runFlamectl({"record", "--source", demoUri(dir, "binrec"), "--binning", "2x1", "--decimation", "1x2",
                        "--frames", "5", "--out", out, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["width"], kW / 2);
  EXPECT_EQ(j["height"], kH / 2);
  EXPECT_EQ(j["binning"], (nlohmann::json{{"h", 2}, {"v", 1}}));
  EXPECT_EQ(j["decimation"], (nlohmann::json{{"h", 1}, {"v", 2}}));
  EXPECT_EQ(j["written"], 5);
  EXPECT_EQ(j["incomplete"], 0);
  auto rec = RecordingReader::open(out);
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->info().width, kW / 2);
  EXPECT_EQ((*rec)->info().height, kH / 2);
  EXPECT_EQ((*rec)->info().binning, (PixelFactor{2, 1}));
  EXPECT_EQ((*rec)->info().decimation, (PixelFactor{1, 2}));
  auto stored = nlohmann::json::parse(flame::test::readFile(out + "/recording.json"));
  EXPECT_EQ(stored["binning"], (nlohmann::json{{"h", 2}, {"v", 1}}));
  EXPECT_EQ(stored["decimation"], (nlohmann::json{{"h", 1}, {"v", 2}}));
  auto info = runFlamectl({"info", out});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("binning 2x1, decimation 1x2"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("128x96"), std::string::npos) << info.out;
  auto infoJson = runFlamectl({"info", out, "--json"});
  ASSERT_EQ(infoJson.exitCode, 0) << infoJson.err;
  EXPECT_EQ(nlohmann::json::parse(infoJson.out)["binning"], (nlohmann::json{{"h", 2}, {"v", 1}}));

  // Without the options: off, and recording.json says so.
  const std::string plain = dir + "/plain.flrec";
  ASSERT_EQ(runFlamectl({"record", "--source", demoUri(dir, "binrec"), "--frames", "2", "--out", plain}).exitCode, 0);
  EXPECT_EQ(nlohmann::json::parse(flame::test::readFile(plain + "/recording.json"))["binning"],
            (nlohmann::json{{"h", 1}, {"v", 1}}));
}

TEST(Binning, EveryBadBinningOrDecimationGetsOneLineNamingTheOptionAndNothingIsWritten) {
  LoopbackLock lock;
  const std::string dir = flame::test::scratchDir();
  const std::string replay = dir + "/replay.flrec";
  flame::test::writeSyntheticRecording(replay, 32, 32, 4);
  const struct {
    std::vector<std::string> args;
    int code;
    std::string says;
  } cases[] = {
      {{"--source", demoUri(dir, "binbad"), "--binning", "2y2"}, 2, "--binning: '2y2' is not HxV (2x2, 2x1) or N"},
      {{"--source", demoUri(dir, "binbad"), "--binning", "0"}, 2, "--binning: 0x0: each factor must be"},
      {{"--source", demoUri(dir, "binbad"), "--decimation", "2x"}, 2, "--decimation: '2x' is not HxV"},
      {{"--source", demoUri(dir, "binbad"), "--binning", "32x2"},
       1,
       "fake:binbad: --binning 32x2: BinningHorizontal 32 is out of the camera's range 1..16"},
      {{"--source", demoUri(dir, "binbad"), "--decimation", "9"},
       1,
       "--decimation 9x9: DecimationHorizontal 9 is out of the camera's range 1..8"},
      {{"--source", "replay:" + replay, "--binning", "2x2"},
       1,
       "--binning 2x2: a replay plays the frames as they were recorded"},
      {{"--source", "replay:" + replay, "--decimation", "2x1"}, 1, "--decimation 2x1: a replay plays the frames"},
  };
  int k = 0;
  for (const auto& c : cases) {
    const std::string out = dir + "/bad" + std::to_string(k++) + ".flrec";
    std::vector<std::string> args{"record", "--frames", "2", "--out", out};
    args.insert(args.end(), c.args.begin(), c.args.end());
    auto r = runFlamectl(args);
    EXPECT_EQ(r.exitCode, c.code) << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << out;
  }
  // A replay asked for what it does (off) records.
  const std::string off = dir + "/off.flrec";
  auto r = runFlamectl({"record", "--source", "replay:" + replay, "--binning", "1x1", "--frames", "2", "--out", off});
  EXPECT_EQ(r.exitCode, 0) << r.err;
}

// Aravis's own fake (arv-fake-gv-camera-0.8) has BinningHorizontal/Vertical registers (1..16) but no
// decimation, and its pixels ignore binning: it fills whatever Width x Height says with its
// diagonal ramp. flamectl sets binning, reads it back, and sets the region to the same sensor area
// in binned pixels (Width 512 -> 256), which the fake then streams.
TEST(Binning, TheExternalFakeReadsBackBinningStreamsTheHalvedRegionAndHasNoDecimation) {
  if (!flame::test::haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  ASSERT_EQ(fake.waitUntilUp(), "");
  {
    auto opened = AravisSource::open("127.0.0.1");
    ASSERT_TRUE(opened.ok()) << opened.error();
    AravisSource& s = **opened;
    const SourceCapabilities caps = s.capabilities();
    EXPECT_TRUE(caps.binningSupported());
    EXPECT_EQ(caps.binningH.max, 16);
    EXPECT_FALSE(caps.decimationSupported());
    const int w = s.info().width, h = s.info().height;
    auto [id0, unbinned] = streamed(s, 2);
    ASSERT_FALSE(unbinned.empty());
    ASSERT_TRUE(s.setBinning({2, 2}).ok());
    EXPECT_EQ(s.info().binning, (PixelFactor{2, 2}));
    EXPECT_EQ(s.info().width, w / 2);
    EXPECT_EQ(s.info().height, h / 2);
    auto [id1, binned] = streamed(s, 2);
    ASSERT_EQ(binned.cols, w / 2);
    ASSERT_EQ(binned.rows, h / 2);
    // The ramp rises by the same step from one pixel to the next with and without binning: the
    // fake does not bin its pixels.
    auto step = [](const cv::Mat& m) { return int(m.at<uint16_t>(1, 2)) - int(m.at<uint16_t>(1, 1)); };
    EXPECT_EQ(step(binned), step(unbinned)) << "the fake bins after all: update docs/capture.md";
    flame::Status none = s.setDecimation({2, 2});
    ASSERT_FALSE(none.ok());
    EXPECT_NE(none.error().find("--decimation: the camera has no DecimationHorizontal feature"), std::string::npos)
        << none.error();
    EXPECT_TRUE(s.setDecimation({1, 1}).ok()) << "off is what a camera without the feature does";
    ASSERT_TRUE(s.setBinning({1, 1}).ok());
    EXPECT_EQ(s.info().width, w);
  }
  const std::string dir = flame::test::scratchDir();
  const std::string out = dir + "/external.flrec";
  auto r = runFlamectl(
      {"record", "--source", "aravis:127.0.0.1", "--binning", "2x1", "--frames", "3", "--out", out, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["binning"], (nlohmann::json{{"h", 2}, {"v", 1}}));
  EXPECT_EQ(j["width"], 256);
  EXPECT_EQ(j["height"], 512);
  auto bad = runFlamectl({"record", "--source", "aravis:127.0.0.1", "--decimation", "2x2", "--frames", "3", "--out",
                          dir + "/refused.flrec"});
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_EQ(lines(bad.err), 1u) << bad.err;
  EXPECT_NE(bad.err.find("aravis:127.0.0.1: --decimation: the camera has no DecimationHorizontal feature"),
            std::string::npos)
      << bad.err;
  EXPECT_FALSE(fs::exists(dir + "/refused.flrec"));
}
