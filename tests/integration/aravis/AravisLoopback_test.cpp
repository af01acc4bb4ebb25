// Aravis backend over the real GigE Vision protocol on loopback: the demo camera, packet loss, a killed camera,
// controls, recording from the live camera.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/Acquisition.h"
#include "capture/RecordingReader.h"
#include "capture/RecordingSession.h"
#include "capture/RecordingWriter.h"
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/DemoCamera.h"
#include "core/learning/LearningPeers.h"
#include "core/learning/TimeSeries.h"
#include "core/model/ModelFile.h"
#include "support/GigeFakes.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

namespace fs = std::filesystem;
using namespace flame::capture;
using flame::Status;
using flame::test::consecutive;
using flame::test::haveProgram;
using flame::test::recordedIds;
using flame::test::scratchDir;

namespace {

using flame::test::ExternalFake;
using flame::test::kFakeTool;
using flame::test::LoopbackLock;

// Opens the external fake, retrying while it starts up.
std::unique_ptr<AravisSource> openExternal(const AravisOptions& aravis, std::string* error) {
  for (int attempt = 0; attempt < 50; ++attempt) {
    auto source = AravisSource::open("127.0.0.1", {}, aravis);
    if (source) return std::move(source).value();
    *error = source.error();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return nullptr;
}

// A distinct 12-bit test image per index.
cv::Mat testImage(int index, int w, int h) {
  cv::Mat m(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<uint16_t>(y, x) = static_cast<uint16_t>((x * 7 + y * 13 + index * 101) % 4096);
  return m;
}

std::string writeDemoRecording(const std::string& dir, int frames, int w, int h) {
  std::string path = dir + "/source.flrec";
  RecordingWriter writer;
  RecordingInfo info;
  info.backend = "test";
  info.width = w;
  info.height = h;
  info.bitDepth = 12;
  info.fps = 40.0;
  info.pixelFormat = "Mono16";
  info.startTime = isoTimeNow();
  EXPECT_TRUE(writer.open(path, info).ok());
  for (int i = 0; i < frames; ++i) {
    Frame f;
    f.image = testImage(i, w, h);
    f.info.frameId = static_cast<uint64_t>(i);
    f.info.bitDepth = 12;
    EXPECT_TRUE(writer.write(f).ok());
  }
  EXPECT_TRUE(writer.close(static_cast<uint64_t>(frames), 0).ok());
  return path;
}

// Writes every frame and notes, for each, the source's drop counters at the moment it arrived.
class SnapshotRecorder : public FrameConsumer {
 public:
  SnapshotRecorder(RecordingWriter& writer, const AravisSource& source) : writer_(writer), source_(source) {}
  std::string name() const override { return "recorder"; }
  bool offer(const FrameRef& frame) override {
    std::lock_guard lock(mutex_);
    ids.push_back(frame->info.frameId);
    dropsAtFrame.push_back(source_.stats().droppedTransport);
    statuses.push_back(frame->info.status);
    return writer_.push(frame);
  }
  std::mutex mutex_;
  std::vector<uint64_t> ids;
  std::vector<uint64_t> dropsAtFrame;
  std::vector<FrameStatus> statuses;

 private:
  RecordingWriter& writer_;
  const AravisSource& source_;
};

}  // namespace

TEST(AravisLoopback, DemoCameraRecords200FramesAt40FpsWithNoDropsAndPagesEqualTheFramesSent) {
  LoopbackLock lock;
  std::string dir = scratchDir();
  const int w = 320, h = 240, n = 40;
  std::string source = writeDemoRecording(dir, n, w, h);
  RecordSettings settings;
  settings.source = "fake:itest?recording=" + source;
  settings.out = dir + "/out.flrec";
  settings.frames = 200;
  auto summary = record(settings);
  ASSERT_TRUE(summary.ok()) << summary.error();
  EXPECT_TRUE(summary->ended.ok()) << summary->ended.error();
  EXPECT_EQ(summary->written, 200u);
  EXPECT_EQ(summary->sourceStats.dropped(), 0u);
  EXPECT_EQ(summary->sourceStats.incomplete, 0u);
  EXPECT_EQ(summary->recorderDrops, 0u);
  EXPECT_EQ(summary->source.backend, "fake");
  EXPECT_EQ(summary->source.pixelFormat, "Mono12p");  // the deepest it offers, packed: nothing was asked
  EXPECT_EQ(summary->source.bitDepth, 12);

  auto reader = RecordingReader::open(settings.out);
  ASSERT_TRUE(reader.ok()) << reader.error();
  ASSERT_EQ((*reader)->size(), 200u);
  EXPECT_EQ((*reader)->frameIdGaps(), 0u);
  EXPECT_EQ((*reader)->width(), w);
  EXPECT_EQ((*reader)->height(), h);

  // The demo loops its recording from frame 0: find where the first page falls, then every page
  // must equal the source frame that followed it, bit for bit.
  Frame page;
  ASSERT_TRUE((*reader)->read(0, page).ok());
  int k0 = -1;
  for (int i = 0; i < n && k0 < 0; ++i)
    if (cv::countNonZero(page.image != testImage(i, w, h)) == 0) k0 = i;
  ASSERT_GE(k0, 0) << "the first page matches no source frame";
  int mismatched = 0;
  for (std::size_t k = 0; k < 200; ++k) {
    ASSERT_TRUE((*reader)->read(k, page).ok());
    if (cv::countNonZero(page.image != testImage(static_cast<int>((k0 + k) % n), w, h)) != 0) ++mismatched;
    EXPECT_EQ(page.info.bitDepth, 12);
  }
  EXPECT_EQ(mismatched, 0);
  const auto& frames = (*reader)->frames();
  double seconds = (frames.back().info.hostTimestampNs - frames.front().info.hostTimestampNs) * 1e-9;
  double fps = 199.0 / seconds;
  std::cout << "demo camera: 200 frames " << w << "x" << h << " at " << fps << " fps, 0 drops, first source frame "
            << k0 << "\n";
  EXPECT_NEAR(fps, 40.0, 3.0);
}

TEST(AravisLoopback, ControlsRefuseOutOfRangeWithTheRangeAndReadBackWhatWasApplied) {
  LoopbackLock lock;
  auto opened = openSource("fake:ctl");
  ASSERT_TRUE(opened.ok()) << opened.error();
  CaptureSource& s = **opened;
  SourceCapabilities caps = s.capabilities();
  EXPECT_FALSE(caps.pixelFormats.empty());
  EXPECT_GT(caps.exposureUs.max, caps.exposureUs.min);
  EXPECT_EQ(caps.maxWidth, 2048);

  Status bad = s.setExposureUs(caps.exposureUs.max * 10);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("fake:ctl"), std::string::npos) << bad.error();
  EXPECT_NE(bad.error().find("out of range ["), std::string::npos) << bad.error();
  double mid = std::min(caps.exposureUs.max, std::round(caps.exposureUs.min * 100 + 7));
  ASSERT_TRUE(s.setExposureUs(mid).ok());
  EXPECT_NEAR(s.info().exposureUs, mid, 1.0);

  if (caps.gainDb.max > caps.gainDb.min) {
    Status g = s.setGainDb(caps.gainDb.max + 100);
    EXPECT_FALSE(g.ok());
    EXPECT_NE(g.error().find("gain"), std::string::npos) << g.error();
  }
  if (caps.frameRate.max > caps.frameRate.min) {
    Status f = s.setFrameRate(caps.frameRate.max * 2);
    EXPECT_FALSE(f.ok());
    EXPECT_NE(f.error().find("frame rate"), std::string::npos) << f.error();
    ASSERT_TRUE(s.setFrameRate(20.0).ok());
    EXPECT_NEAR(s.info().fps, 20.0, 0.5);
  }
  Status roi = s.setRoi(Roi{0, 0, 4000, 4000});
  ASSERT_FALSE(roi.ok());
  EXPECT_NE(roi.error().find("--roi"), std::string::npos) << roi.error();
  ASSERT_TRUE(s.setRoi(Roi{16, 8, 160, 120}).ok());
  EXPECT_EQ(s.info().width, 160);
  EXPECT_EQ(s.info().height, 120);

  EXPECT_EQ(s.info().pixelFormat, "Mono12p");
  Status pf = s.setPixelFormat("Mono10");
  ASSERT_FALSE(pf.ok());
  EXPECT_NE(pf.error().find("allowed: Mono8, Mono12, Mono12Packed, Mono12p, Mono16"), std::string::npos) << pf.error();
  ASSERT_TRUE(s.setPixelFormat("Mono8").ok());
  EXPECT_EQ(s.info().pixelFormat, "Mono8");
  EXPECT_EQ(s.info().bitDepth, 8);
  ASSERT_TRUE(s.setPixelFormat("Mono16").ok());

  // Software trigger: one frame per trigger, none without.
  ASSERT_TRUE(s.setTriggerMode(TriggerMode::Software).ok());
  std::atomic<int> frames{0};
  ASSERT_TRUE(s.start(
                   [&](FrameRef f) {
                     if (f->info.status == FrameStatus::Complete) ++frames;
                   },
                   [](flame::Status) {})
                  .ok());
  EXPECT_FALSE(s.setRoi(Roi{}).ok());  // not while streaming
  // No frame without a trigger: the fake, free-running, would have sent 10 in this window.
  EXPECT_FALSE(flame::test::waitUntil([&] { return frames.load() > 0; }, 0.4));
  int before = frames.load();
  for (int i = 0; i < 3; ++i) {
    const int seen = frames.load();
    ASSERT_TRUE(s.softwareTrigger().ok());
    // Each trigger's frame, waited for (a trigger the fake polls past may bring none).
    (void)flame::test::waitUntil([&] { return frames.load() > seen; }, 2.0);
  }
  s.stop();
  EXPECT_EQ(before, 0);
  EXPECT_GE(frames.load(), 2);  // the fake polls its trigger register between frames
  std::cout << "software trigger: " << frames.load() << " frames for 3 triggers\n";
}

// Packet loss at several rates (per thousand packets, never resent by the GigE fake).
class PacketLoss : public ::testing::TestWithParam<int> {};

TEST_P(PacketLoss, ExternalFakeCountsEveryLostFrameAsAnIdGapAndAgreesWithAravis) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  const int perThousand = GetParam();
  ExternalFake fake(perThousand);
  AravisOptions aravis;
  aravis.keepIncomplete = false;  // a frame not received whole is dropped: it must leave an id gap
  std::string error;
  auto source = openExternal(aravis, &error);
  ASSERT_TRUE(source) << error;
  ASSERT_TRUE(source->setRoi(Roi{0, 0, 256, 64}).ok());
  // ~12 packets a frame, so that the loss rate loses frames and some survive whole: the fake's own
  // 1400 bytes rather than the largest packet a loopback camera is given (1-2 packets a frame, when
  // 0.5 % loses no packet at all in 120 frames about half the time).
  auto packet = source->setFeature("GevSCPSPacketSize", "1400");
  ASSERT_TRUE(packet.ok()) << packet.error();
  ASSERT_EQ(source->packetSize(), 1400u);

  std::string dir = scratchDir();
  RecordingWriter writer;
  RecordingInfo info;
  SourceInfo si = source->info();
  info.backend = si.backend;
  info.width = si.width;
  info.height = si.height;
  info.bitDepth = si.bitDepth;
  info.pixelFormat = si.pixelFormat;
  info.fps = si.fps;
  ASSERT_TRUE(writer.open(dir + "/loss.flrec", info).ok());
  SnapshotRecorder recorder(writer, *source);
  Acquisition acquisition(*source);
  acquisition.addConsumer(recorder);
  ASSERT_TRUE(acquisition.start().ok());
  flame::Status waited = acquisition.wait(120, 60.0);
  acquisition.stop();
  ASSERT_TRUE(waited.ok()) << waited.error();
  SourceStats stats = source->stats();
  AravisTransportStats t = source->transportStats();
  ASSERT_TRUE(writer.close(stats.received, stats.dropped()).ok());

  std::cout << "packet loss " << perThousand / 10.0 << "%: received " << stats.received << ", dropped in transport "
            << stats.droppedTransport << " (failed buffers " << t.failedBuffersDropped << ", id gaps " << t.idGapFrames
            << "); Aravis: completed " << t.completed << ", failures " << t.failures << ", missing packets "
            << t.missingPackets << ", resent " << t.resentPackets << "\n";
  EXPECT_GT(stats.droppedTransport, 0u) << perThousand / 10.0 << "% packet loss lost no frame";
  // Ours against Aravis's own statistics.
  EXPECT_EQ(stats.received + stats.droppedPipeline, t.completed);
  EXPECT_EQ(t.failedBuffersSeen, t.failures);
  EXPECT_EQ(t.failedBuffersDropped, t.failures);
  EXPECT_EQ(stats.droppedTransport, t.failedBuffersDropped + t.idGapFrames);
  EXPECT_GT(t.missingPackets, 0u);
  // The GigE fake never answers resend requests; a packet merely late under load can still count.
  EXPECT_EQ(stats.incomplete, 0u);

  // In the recording, every frame lost between two pages shows as exactly that many missing ids.
  auto reader = RecordingReader::open(dir + "/loss.flrec");
  ASSERT_TRUE(reader.ok()) << reader.error();
  const auto& frames = (*reader)->frames();
  ASSERT_EQ(frames.size(), recorder.ids.size());
  ASSERT_GE(frames.size(), 100u);
  uint64_t lostBetweenPages = 0;
  for (std::size_t k = 1; k < frames.size(); ++k) {
    uint64_t gap = frames[k].info.frameId - frames[k - 1].info.frameId - 1;
    uint64_t counted = recorder.dropsAtFrame[k] - recorder.dropsAtFrame[k - 1];
    EXPECT_EQ(gap, counted) << "between pages " << k - 1 << " and " << k;
    lostBetweenPages += counted;
  }
  EXPECT_EQ((*reader)->frameIdGaps(), lostBetweenPages);
  EXPECT_GT(lostBetweenPages, 0u);
}

INSTANTIATE_TEST_SUITE_P(AravisLoopback, PacketLoss, ::testing::Values(5, 20, 50),
                         [](const ::testing::TestParamInfo<int>& p) {
                           return std::to_string(p.param) + "PerThousand";
                         });

TEST(AravisLoopback, ExternalFakeWithPacketLossDeliversIncompleteFramesWhenAskedAndCountsThem) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(20);
  AravisOptions aravis;  // keepIncomplete: the default
  std::string error;
  auto source = openExternal(aravis, &error);
  ASSERT_TRUE(source) << error;
  std::atomic<uint64_t> incomplete{0}, complete{0};
  ASSERT_TRUE(source
                  ->start([&](FrameRef f) { (f->info.status == FrameStatus::Complete ? complete : incomplete) += 1; },
                          [](flame::Status) {})
                  .ok());
  // 60 frames of 16 packets (the largest a loopback camera is given) at 2 % lose about 19 packets.
  ASSERT_TRUE(flame::test::waitUntil([&] { return complete.load() + incomplete.load() >= 60; }, 30.0))
      << complete.load() + incomplete.load() << " frames in 30 s";
  source->stop();
  SourceStats stats = source->stats();
  AravisTransportStats t = source->transportStats();
  std::cout << "packet loss 2%, full 512x512 frames: complete " << complete.load() << ", incomplete "
            << incomplete.load() << "; Aravis completed " << t.completed << ", failures " << t.failures << "\n";
  EXPECT_GT(incomplete.load(), 0u);
  EXPECT_EQ(stats.incomplete, incomplete.load());
  EXPECT_EQ(stats.received, complete.load() + incomplete.load());
  EXPECT_EQ(complete.load() + stats.droppedPipeline, t.completed);
  EXPECT_EQ(t.failedBuffersSeen, t.failures);
  // Every failed buffer is delivered, marked, except one that lost its leader on its first use:
  // it carries no id to place it by and is counted as a transport drop, not as an id gap (ci34
  // lost the first frame's leader so: 29 failures, 28 delivered).
  EXPECT_EQ(t.failures, incomplete.load() + t.failedBuffersDropped);
  EXPECT_LE(t.failedBuffersDropped, 1u);
  EXPECT_EQ(stats.droppedTransport, t.idGapFrames + t.failedBuffersDropped);
}

// #18: at the fake's own 1400 bytes a 1000x1000 Mono16 frame was 1,430 datagrams, each waking the
// real-time stream thread, which preempted the camera's sender: with one core busy the camera sent
// 20 frames a second for 40 asked. A loopback camera now streams in the largest packet it allows
// (bench/live_rate_bench measures the rate; here, the setting and whole frames in it).
TEST(AravisLoopback, ALoopbackCameraStreamsInTheLargestPacketItAllowsAndEveryFrameIsWholeOrMarked) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  flame::test::GvcpClient gvcp;
  constexpr uint32_t kPacketSizeRegister = 0x0D04;  // GevSCPSPacketSize, stream channel 0 (low 16 bits)
  AravisOptions aravis;
  aravis.uri = "aravis:127.0.0.1";
  std::string error;
  {
    auto source = openExternal(aravis, &error);
    ASSERT_TRUE(source) << error;
    const std::optional<uint32_t> reg = gvcp.read(kPacketSizeRegister);
    ASSERT_TRUE(reg.has_value());
    std::cout << "packet size on the external fake: " << source->packetSize() << " bytes\n";
    // The camera holds what the source reports, and it is more than the fake's own 1400 (which
    // auto packet size kept: the fake has no test packet), within the fake's 16404.
    EXPECT_EQ(*reg & 0xFFFF, source->packetSize());
    EXPECT_GT(source->packetSize(), 1400u);
    EXPECT_LE(source->packetSize(), 16404u);
    const std::string dir = scratchDir();
    RecordSettings settings;
    settings.source = aravis.uri;
    settings.out = dir + "/big-packets.flrec";
    settings.frames = 20;
    settings.pixelFormat = "Mono16";
    settings.roi = Roi{0, 0, 1000, 1000};
    auto summary = record(*source, nullptr, settings);
    ASSERT_TRUE(summary.ok()) << summary.error();
    EXPECT_TRUE(summary->ended.ok()) << summary->ended.error();
    EXPECT_EQ(summary->written, 20u);
    EXPECT_EQ(summary->dropped(), 0u);
    // With both cores busy the fake's own sending thread (not real-time) can be held off past
    // Aravis's packet timeouts, and it never resends: such a frame is kept with the lines that
    // arrived, marked and counted as incomplete, never passed off as whole. Quiet, none is.
    EXPECT_LE(summary->incomplete, 2u) << "more than one frame in ten lost packets";
    auto reader = RecordingReader::open(settings.out);
    ASSERT_TRUE(reader.ok()) << reader.error();
    ASSERT_EQ((*reader)->frames().size(), 20u);
    EXPECT_TRUE(consecutive(recordedIds(settings.out)));
    uint64_t marked = 0;
    for (const FrameRecord& f : (*reader)->frames()) marked += f.info.status != FrameStatus::Complete ? 1 : 0;
    EXPECT_EQ(marked, summary->incomplete) << "every frame that lost packets is marked so in the recording";
    Frame last;
    ASSERT_TRUE((*reader)->read(19, last).ok());
    EXPECT_EQ(last.image.cols, 1000);
    EXPECT_EQ(last.image.rows, 1000);
  }
}

TEST(AravisLoopback, KillingTheExternalCameraEndsFlamectlRecordWithin3sNamingTheCamera) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  {
    std::string error;
    auto probe = openExternal({}, &error);  // wait until it answers
    ASSERT_TRUE(probe) << error;
  }
  std::string dir = scratchDir();
  std::string out = dir + "/killed.flrec";
  std::atomic<bool> killed{false};
  std::chrono::steady_clock::time_point killedAt;
  std::thread killer([&] {
    // Kill once frames are on disk.
    for (int i = 0; i < 1200; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (flame::test::readFile(out + "/frames.jsonl").size() > 2000) break;
    }
    // And once more have followed, so that the camera dies mid-stream.
    (void)flame::test::waitUntil([&] { return flame::test::readFile(out + "/frames.jsonl").size() > 4000; }, 30);
    killedAt = std::chrono::steady_clock::now();
    fake.kill();
    killed = true;
  });
  auto result = flame::test::runFlamectl({"record", "--source", "aravis:127.0.0.1", "--seconds", "60", "--out", out});
  auto endedAt = std::chrono::steady_clock::now();
  killer.join();
  ASSERT_TRUE(killed.load());
  double afterKill = std::chrono::duration<double>(endedAt - killedAt).count();
  std::cout << "camera killed: flamectl exited " << result.exitCode << " after " << afterKill << " s: " << result.err;
  EXPECT_EQ(result.exitCode, 1) << result.out << result.err;
  // 1.5 s of silence declares the loss; the lost camera's connection and stream are abandoned rather
  // than closed (closing waits out GVCP retries), so flamectl is gone about 1.6 s after the kill.
  EXPECT_LT(afterKill, 3.0);
  EXPECT_NE(result.err.find("aravis:127.0.0.1"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("camera lost"), std::string::npos) << result.err;

  auto reader = RecordingReader::open(out);
  ASSERT_TRUE(reader.ok()) << reader.error();
  EXPECT_GT((*reader)->size(), 10u);
  EXPECT_EQ((*reader)->size(), (*reader)->info().framesWritten);
  EXPECT_EQ((*reader)->info().framesReceived, (*reader)->size()) << "every frame received is in the recording";
  // #17 item 11: recording.json says how it ended.
  EXPECT_TRUE((*reader)->info().complete);
  EXPECT_EQ((*reader)->info().stopReason, "camera_lost");
  EXPECT_NE((*reader)->info().stopDetail.find("camera lost"), std::string::npos) << (*reader)->info().stopDetail;
  Frame last;
  EXPECT_TRUE((*reader)->read((*reader)->size() - 1, last).ok());
}

TEST(AravisLoopback, FlamectlDevicesListsTheDemoCameraFirst) {
  auto result = flame::test::runFlamectl({"devices", "--json"});
  ASSERT_EQ(result.exitCode, 0) << result.err;
  auto j = nlohmann::json::parse(result.out);
  ASSERT_FALSE(j["devices"].empty());
  EXPECT_EQ(j["devices"][0]["uri"], "fake:demo");
  EXPECT_TRUE(j["notes"].is_array());
  bool aravisAccounted = false;
  for (const auto& d : j["devices"]) aravisAccounted |= d["backend"] == "aravis";
  for (const auto& n : j["notes"]) aravisAccounted |= n.get<std::string>().rfind("aravis:", 0) == 0;
  EXPECT_TRUE(aravisAccounted) << result.out;
  auto text = flame::test::runFlamectl({"devices"});
  EXPECT_EQ(text.exitCode, 0);
  EXPECT_NE(text.out.find("fake:demo"), std::string::npos);
}

TEST(AravisLoopback, BadDemoNamesAndMissingRecordingsAreRefusedByName) {
  auto bad = openSource("fake:this-name-is-far-too-long");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("fake:this-name-is-far-too-long"), std::string::npos) << bad.error();
  auto missing = openSource("fake:demo?recording=/nonexistent/steady.flrec");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("fake:demo"), std::string::npos) << missing.error();
  EXPECT_NE(missing.error().find("no recording at /nonexistent/steady.flrec"), std::string::npos) << missing.error();
  for (const char* uri : {"fake:demo?", "fake:demo?recording=", "fake:demo?fps=40"}) {
    auto option = openSource(uri);
    ASSERT_FALSE(option.ok()) << uri;
    EXPECT_NE(option.error().find(uri), std::string::npos) << option.error();
    EXPECT_NE(option.error().find("?recording=PATH"), std::string::npos) << option.error();
  }
  // What the camera streams is an input: sourceFile() names it, so no output is written over it.
  EXPECT_EQ(sourceFile("fake:demo?recording=/data/take.flrec"), "/data/take.flrec");
  EXPECT_EQ(sourceFile("fake:demo"), "");
  auto noCamera = AravisSource::open("203.0.113.77");  // TEST-NET-3: nobody answers
  ASSERT_FALSE(noCamera.ok());
  EXPECT_NE(noCamera.error().find("aravis:203.0.113.77"), std::string::npos) << noCamera.error();
  AravisOptions few;
  few.streamBuffers = 4;
  auto tooFew = AravisSource::open("127.0.0.1", {}, few);
  ASSERT_FALSE(tooFew.ok());
  EXPECT_NE(tooFew.error().find("at least 16"), std::string::npos) << tooFew.error();
}

// Each pixel format of the demo camera, packed by its fill pattern, sent through GVSP, received by
// Aravis, unpacked by capture/formats: the pages equal the source frames, bit for bit.
class DemoFormat : public ::testing::TestWithParam<const char*> {};

TEST_P(DemoFormat, RecordsThroughGvspAndUnpacksToTheSourceBitForBit) {
  LoopbackLock lock;
  std::string dir = scratchDir();
  // An odd width: in the packed formats every other row then starts in the middle of a 3-byte group.
  const int w = 321, h = 240, n = 8;
  std::string source = writeDemoRecording(dir, n, w, h);
  RecordSettings settings;
  settings.source = "fake:fmt?recording=" + source;
  settings.out = dir + "/out.flrec";
  settings.frames = 24;
  settings.pixelFormat = GetParam();
  auto summary = record(settings);
  ASSERT_TRUE(summary.ok()) << summary.error();
  ASSERT_TRUE(summary->ended.ok()) << summary->ended.error();
  const bool mono8 = std::string(GetParam()) == "Mono8";
  EXPECT_EQ(summary->source.pixelFormat, GetParam());
  EXPECT_EQ(summary->source.bitDepth, mono8 ? 8 : 12);
  EXPECT_EQ(summary->written, 24u);

  auto reader = RecordingReader::open(settings.out);
  ASSERT_TRUE(reader.ok()) << reader.error();
  EXPECT_EQ((*reader)->info().pixelFormat, GetParam());
  EXPECT_EQ((*reader)->info().bitDepth, mono8 ? 8 : 12);
  auto expected = [&](int k) {
    cv::Mat m = testImage(k, w, h);
    if (mono8) m.forEach<uint16_t>([](uint16_t& v, const int*) { v = static_cast<uint16_t>(v >> 4); });
    return m;
  };
  std::vector<cv::Mat> sources;
  for (int i = 0; i < n; ++i) sources.push_back(expected(i));
  // Every page that arrived whole equals one of the source frames, bit for bit. (With both cores
  // busy a frame may still lose a packet on loopback; such a page is incomplete and not compared.)
  int complete = 0, unmatched = 0;
  Frame page;
  for (std::size_t k = 0; k < (*reader)->size(); ++k) {
    ASSERT_TRUE((*reader)->read(k, page).ok());
    if ((*reader)->frames()[k].info.status != FrameStatus::Complete) continue;
    ++complete;
    bool found = false;
    for (const cv::Mat& src : sources) found = found || cv::countNonZero(page.image != src) == 0;
    if (!found) ++unmatched;
  }
  std::cout << GetParam() << ": " << complete << " of " << (*reader)->size() << " frames " << w << "x" << h
            << " arrived whole through GVSP; differing from every source frame: " << unmatched << "\n";
  EXPECT_GE(complete, 12);
  EXPECT_EQ(unmatched, 0);
}

INSTANTIATE_TEST_SUITE_P(AravisLoopback, DemoFormat,
                         ::testing::Values("Mono8", "Mono12", "Mono12Packed", "Mono12p", "Mono16"),
                         [](const ::testing::TestParamInfo<const char*>& p) { return std::string(p.param); });

TEST(AravisLoopback, ACameraThatComesUpInMono8Records12Bit) {
  LoopbackLock lock;
  {
    // The demo camera left in Mono8, as a real camera keeps the format it was last set to.
    DemoOptions options;
    options.name = "mono8";
    options.pixelFormat = "Mono8";
    options.generate = true;
    options.width = 64;
    options.height = 64;
    auto demo = DemoCamera::start(options);
    ASSERT_TRUE(demo.ok()) << demo.error();
    AravisOptions aravis;
    aravis.uri = "fake:mono8";
    aravis.expectedSerial = "mono8";
    aravis.dataBitDepth = 12;
    auto source = AravisSource::open((*demo)->address(), {}, aravis);
    ASSERT_TRUE(source.ok()) << source.error();
    EXPECT_EQ((*source)->info().pixelFormat, "Mono12p");
    EXPECT_EQ((*source)->info().bitDepth, 12);
  }
  // Aravis's own fake camera described as a 12-bit camera (the demo's GenICam XML without Mono16):
  // it comes up in Mono8 and offers Mono12, Mono12Packed and Mono12p too. flamectl record, asked
  // for no format, records Mono12p and says so.
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  std::string dir = scratchDir();
  const std::string xml = dir + "/camera12-genicam.xml";
  {
    std::string text = DemoCamera::genicamXml();
    const std::size_t entry = text.find("<EnumEntry Name=\"Mono16\"");
    ASSERT_NE(entry, std::string::npos);
    text.erase(entry, text.find("</EnumEntry>", entry) + std::string("</EnumEntry>").size() - entry);
    flame::test::writeFile(xml, text);
  }
  ExternalFake fake(0, xml);
  {
    std::string error;
    auto probe = openExternal({}, &error);
    ASSERT_TRUE(probe) << error;
    auto caps = probe->capabilities().pixelFormats;
    EXPECT_EQ(caps, (std::vector<std::string>{"Mono8", "Mono12", "Mono12Packed", "Mono12p"}));
  }
  const std::string out = dir + "/mono8.flrec";
  auto result = flame::test::runFlamectl({"record", "--source", "aravis:127.0.0.1", "--frames", "5", "--out", out});
  ASSERT_EQ(result.exitCode, 0) << result.out << result.err;
  EXPECT_NE(result.out.find("pixel format Mono12p, 12-bit (the deepest the camera offers)"), std::string::npos)
      << result.out;
  auto j = nlohmann::json::parse(flame::test::readFile(out + "/recording.json"));
  EXPECT_EQ(j["pixel_format"], "Mono12p");
  EXPECT_EQ(j["bit_depth"], 12);
}

TEST(AravisLoopback, TheDemoCameraBesideAnExternalFakeRefusesNamingBothInsteadOfRecordingIt) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);  // serial GV01, on 127.0.0.1:3956
  {
    std::string error;
    auto probe = openExternal({}, &error);
    ASSERT_TRUE(probe) << error;
  }
  auto demo = openSource("fake:demo");
  ASSERT_FALSE(demo.ok()) << "fake:demo opened beside another GigE camera on its port";
  EXPECT_NE(demo.error().find("fake:demo"), std::string::npos) << demo.error();
  EXPECT_NE(demo.error().find("127.0.0.1:3956"), std::string::npos) << demo.error();
  EXPECT_NE(demo.error().find("taken"), std::string::npos) << demo.error();
  // Past the port (the other camera could take it between the check and the bind): the camera
  // that answers is checked by serial, and refused naming both.
  AravisOptions aravis;
  aravis.uri = "fake:demo";
  aravis.expectedSerial = "demo";
  auto wrong = AravisSource::open("127.0.0.1", {}, aravis);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().find("GV01"), std::string::npos) << wrong.error();
  EXPECT_NE(wrong.error().find("'demo'"), std::string::npos) << wrong.error();
  std::cout << wrong.error() << "\n";
  // The camera at that address, asked for by address or serial, is what it claims.
  EXPECT_TRUE(AravisSource::open("127.0.0.1").ok());
  // flamectl record says so and writes nothing.
  std::string dir = scratchDir();
  auto result =
      flame::test::runFlamectl({"record", "--source", "fake:demo", "--frames", "5", "--out", dir + "/x.flrec"});
  EXPECT_EQ(result.exitCode, 1) << result.out << result.err;
  EXPECT_NE(result.err.find("taken"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir + "/x.flrec"));
}

// Two GigE fakes on 127.0.0.1: the first holds the control port; the second binds only the
// broadcast socket, so it answers discovery under its own serial while every packet sent to the
// address reaches the first. Opening the second by its ID reaches the first camera, which must be
// refused naming both, before anything is written to it.
TEST(AravisLoopback, AnAravisIdIsCheckedAgainstTheCameraThatAnswers) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake holder(0, "", "GV02");
  {
    std::string error;
    auto probe = openExternal({}, &error);
    ASSERT_TRUE(probe) << error;
    EXPECT_EQ(probe->info().serial, "GV02");
  }
  ExternalFake deaf(0, "", "GV01");
  bool listed = flame::test::waitUntil(
      [] {
        for (const auto& d : AravisSource::list(nullptr))
          if (d.serial == "GV01") return true;
        return false;
      },
      10.0);
  ASSERT_TRUE(listed) << "the second fake never answered discovery";
  for (const char* id : {"GV01", "Aravis-Fake-GV01"}) {
    auto wrong = AravisSource::open(id);
    ASSERT_FALSE(wrong.ok()) << id << " opened the camera with serial GV02";
    EXPECT_NE(wrong.error().find(std::string("aravis:") + id), std::string::npos) << wrong.error();
    EXPECT_NE(wrong.error().find("'GV02'"), std::string::npos) << wrong.error();
    EXPECT_NE(wrong.error().find("refusing"), std::string::npos) << wrong.error();
    std::cout << wrong.error() << "\n";
  }
  // The camera that holds the address, asked for by serial, Aravis ID or address, is accepted; and
  // as the first camera found ("": the only one here), which the open watches at its address too.
  for (const char* id : {"GV02", "Aravis-Fake-GV02", "127.0.0.1", ""}) {
    auto right = AravisSource::open(id);
    ASSERT_TRUE(right.ok()) << id << ": " << right.error();
    EXPECT_EQ((*right)->info().serial, "GV02") << id;
  }
  // flamectl record says so in one line and writes nothing.
  std::string dir = scratchDir();
  auto result =
      flame::test::runFlamectl({"record", "--source", "aravis:GV01", "--frames", "5", "--out", dir + "/x.flrec"});
  EXPECT_EQ(result.exitCode, 1) << result.out << result.err;
  EXPECT_NE(result.err.find("aravis:GV01: the camera that answered"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir + "/x.flrec"));
}

// Every demo camera is named "demo" (its serial): one started at the same instant as another, in
// the gap between the port check and the fake's own bind, runs deaf while its client reaches the
// other. Each instance's token, in its user-defined-name register, tells them apart.
TEST(AravisLoopback, TwoDemoCamerasOfTheSameNameNeverAnswerForEachOther) {
  LoopbackLock lock;
  std::string dir = scratchDir();
  std::string source = writeDemoRecording(dir, 4, 64, 48);
  DemoOptions small;
  small.recording = source;
  {
    auto a = DemoCamera::start(small);
    ASSERT_TRUE(a.ok()) << a.error();
    EXPECT_EQ((*a)->token().rfind("fl", 0), 0u) << (*a)->token();
    AravisOptions other;
    other.uri = "fake:demo";
    other.expectedSerial = "demo";
    other.expectedUserName = "fl0-0";  // a demo camera of another process
    auto crossed = AravisSource::open("127.0.0.1", {}, other);
    ASSERT_FALSE(crossed.ok()) << "a client of another demo camera was accepted";
    EXPECT_NE(crossed.error().find("another demo camera"), std::string::npos) << crossed.error();
    EXPECT_NE(crossed.error().find((*a)->token()), std::string::npos) << crossed.error();
    EXPECT_NE(crossed.error().find("fl0-0"), std::string::npos) << crossed.error();
    std::cout << crossed.error() << "\n";
    AravisOptions own = other;
    own.expectedUserName = (*a)->token();
    EXPECT_TRUE(AravisSource::open("127.0.0.1", {}, own).ok());
  }
  // Two opened at the same instant, again and again: never both, and a refusal says why.
  int opened = 0, refusedAtPort = 0, refusedByToken = 0;
  for (int round = 0; round < 6; ++round) {
    std::atomic<int> ready{0};
    std::optional<flame::Result<std::unique_ptr<CaptureSource>>> results[2];
    std::thread threads[2];
    for (int i = 0; i < 2; ++i)
      threads[i] = std::thread([&, i] {
        ready.fetch_add(1);
        while (ready.load() < 2) {
        }
        results[i].emplace(openSource("fake:demo?recording=" + source));
      });
    for (auto& t : threads) t.join();
    int ok = 0;
    for (auto& slot : results) {
      auto& r = *slot;
      if (r.ok()) {
        ++ok;
        continue;
      }
      const bool port = r.error().find("is taken") != std::string::npos;
      const bool token = r.error().find("another demo camera") != std::string::npos;
      EXPECT_TRUE(port || token) << r.error();
      refusedAtPort += port;
      refusedByToken += token;
    }
    EXPECT_LE(ok, 1) << "round " << round << ": two demo cameras opened at once";
    opened += ok;
  }
  std::cout << "6 rounds of two demo cameras at once: " << opened << " opened, " << refusedAtPort
            << " refused at the port check, " << refusedByToken << " by the instance token\n";
  EXPECT_GE(opened, 1);
}

TEST(AravisLoopback, Fps1000FromASlowerCameraRecordsTheMeasuredRateAndWarns) {
  LoopbackLock lock;
  std::string dir = scratchDir();
  // 1024×1024 Mono12p: 1.5 MB a frame, far more than loopback carries 1000 times a second here.
  std::string source = writeDemoRecording(dir, 2, 1024, 1024);
  const std::string out = dir + "/rate.flrec";
  auto result = flame::test::runFlamectl(
      {"record", "--source", "fake:rate?recording=" + source, "--fps", "1000", "--frames", "40", "--out", out});
  ASSERT_EQ(result.exitCode, 0) << result.out << result.err;
  auto j = nlohmann::json::parse(flame::test::readFile(out + "/recording.json"));
  EXPECT_EQ(j["fps"].get<double>(), 1000.0);
  ASSERT_TRUE(j["fps_measured"].is_number()) << j.dump();
  const double measured = j["fps_measured"].get<double>();
  EXPECT_EQ(j["fps_clock"], "device");
  EXPECT_GT(measured, 1.0);
  EXPECT_LT(measured, 950.0);
  // The measured rate is what the device timestamps of the frames say.
  auto reader = RecordingReader::open(out);
  ASSERT_TRUE(reader.ok()) << reader.error();
  const auto& frames = (*reader)->frames();
  ASSERT_GE(frames.size(), 2u);
  const double span = (frames.back().info.deviceTimestampNs - frames.front().info.deviceTimestampNs) * 1e-9;
  EXPECT_NEAR(measured, (frames.size() - 1) / span, 1e-6 * measured);
  EXPECT_NE(result.err.find("warning"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("below 95% of the 1000 fps requested"), std::string::npos) << result.err;
  char figure[32];
  std::snprintf(figure, sizeof figure, "%.1f fps", measured);
  EXPECT_NE(result.err.find(figure), std::string::npos) << result.err;
  auto info = flame::test::runFlamectl({"info", out});
  EXPECT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("measured (device clock), 1000 requested"), std::string::npos) << info.out;
  std::cout << "--fps 1000 from the demo camera at 1024x1024: " << measured << " fps measured (device clock)\n";
}

// The external fake's diagonal ramp: Mono8 pixel (x, y) of a frame is (x + y + c) % 255.
static bool rowIsRamp(const cv::Mat& image, int y, int c) {
  const uint16_t* row = image.ptr<uint16_t>(y);
  for (int x = 0; x < image.cols; ++x)
    if (row[x] != (x + y + c) % 255) return false;
  return true;
}

static bool rowMissing(const FrameInfo& info, int y) {
  for (int i = 0; i < info.missingRows.count; ++i)
    if (y >= info.missingRows.ranges[i][0] && y <= info.missingRows.ranges[i][1]) return true;
  return false;
}

TEST(AravisLoopback, IncompleteFramesKeepTheLinesThatArrivedAndListTheOnesThatDidNot) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(20);  // 2 % of packets lost, never resent
  {
    std::string error;
    auto probe = openExternal({}, &error);
    ASSERT_TRUE(probe) << error;
  }
  std::string dir = scratchDir();
  const std::string out = dir + "/lossy.flrec";
  auto result = flame::test::runFlamectl(
      {"record", "--source", "aravis:127.0.0.1", "--pixel-format", "Mono8", "--frames", "60", "--json", "--out", out});
  ASSERT_EQ(result.exitCode, 0) << result.out << result.err;
  EXPECT_EQ(result.err.find("CRITICAL"), std::string::npos) << result.err;
  auto summary = nlohmann::json::parse(result.out);
  auto reader = RecordingReader::open(out);
  ASSERT_TRUE(reader.ok()) << reader.error();
  const RecordingInfo& info = (*reader)->info();
  // The summary and recording.json agree.
  EXPECT_EQ(summary["received"].get<uint64_t>(), info.framesReceived);
  EXPECT_EQ(summary["written"].get<uint64_t>(), info.framesWritten);
  EXPECT_EQ(summary["dropped"].get<uint64_t>(), info.framesDropped);
  EXPECT_EQ(summary["incomplete"].get<uint64_t>(), info.framesIncomplete);
  EXPECT_EQ(info.incompleteFrames, "keep");

  uint64_t incomplete = 0, withLines = 0, keptLines = 0, missingLines = 0, badRows = 0;
  Frame page;
  for (std::size_t k = 0; k < (*reader)->size(); ++k) {
    ASSERT_TRUE((*reader)->read(k, page).ok());
    const FrameInfo& fi = (*reader)->frames()[k].info;
    const int h = page.image.rows;
    int y0 = -1;
    for (int y = 0; y < h && y0 < 0; ++y)
      if (!rowMissing(fi, y)) y0 = y;
    if (fi.status == FrameStatus::Complete) {
      EXPECT_EQ(fi.missingLines, 0u);
    } else {
      ++incomplete;
      missingLines += fi.missingLines;
      uint32_t listed = 0;
      for (int y = 0; y < h; ++y) listed += rowMissing(fi, y);
      EXPECT_EQ(listed, fi.missingLines) << "page " << k;
    }
    if (y0 < 0) continue;  // nothing of this frame arrived
    const int c = ((page.image.at<uint16_t>(y0, 0) - y0) % 255 + 255) % 255;
    int kept = 0;
    for (int y = 0; y < h; ++y) {
      if (rowMissing(fi, y)) continue;
      ++kept;
      if (!rowIsRamp(page.image, y, c)) ++badRows;  // a row said to have arrived must be what was sent
    }
    if (fi.status != FrameStatus::Complete && kept > 0) {
      ++withLines;
      keptLines += static_cast<uint64_t>(kept);
    }
  }
  std::cout << "2% packet loss, 512x512 Mono8: " << incomplete << " of " << (*reader)->size() << " frames incomplete, "
            << withLines << " of them kept " << keptLines << " received lines (" << missingLines
            << " lines missing); rows marked received but wrong: " << badRows << "\n";
  EXPECT_EQ(info.framesIncomplete, incomplete);
  EXPECT_GT(incomplete, 0u);
  EXPECT_GT(withLines, 0u);
  EXPECT_EQ(badRows, 0u);
  EXPECT_GT(keptLines, 9 * missingLines) << "most lines of an incomplete frame arrive";

  // --incomplete drop: none recorded, each counted as dropped.
  const std::string dropped = dir + "/dropped.flrec";
  auto drop = flame::test::runFlamectl({"record", "--source", "aravis:127.0.0.1", "--pixel-format", "Mono8", "--frames",
                                        "30", "--incomplete", "drop", "--json", "--out", dropped});
  ASSERT_EQ(drop.exitCode, 0) << drop.out << drop.err;
  auto dropSummary = nlohmann::json::parse(drop.out);
  auto dropReader = RecordingReader::open(dropped);
  ASSERT_TRUE(dropReader.ok()) << dropReader.error();
  EXPECT_EQ((*dropReader)->info().framesIncomplete, 0u);
  EXPECT_EQ((*dropReader)->info().incompleteFrames, "drop");
  EXPECT_GT((*dropReader)->info().framesDropped, 0u);
  EXPECT_EQ(dropSummary["dropped"].get<uint64_t>(), (*dropReader)->info().framesDropped);
  for (const auto& f : (*dropReader)->frames()) EXPECT_EQ(f.info.status, FrameStatus::Complete);
}

// The first thing a new user runs (scripts/studio without a display runs it): the demo camera at
// 512x512 12-bit (issue #21), its scene simulated once, then recorded, darked, curated, fitted,
// learned, synthesized and judged, every step through flamectl. The closing summary says goal by
// goal what was met; its realism verdicts are evaluate's, word for word (checked against a separate
// `evaluate --json` of the same outputs), and the demo's 100 frames meet every one (issue #14).
TEST(AravisLoopback, FlamectlDemoRunsThePipelineAt512AndItsSummaryAgreesWithEvaluate) {
  LoopbackLock lock;
  const std::string dir = scratchDir() + "/demo";
  auto r = flame::test::runFlamectl({"demo", "--out", dir}, 900.0);
  ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("[1/10] the demo camera's scene: a candle simulated at 512x512"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[3/10] record 300 frames from fake:demo?recording=" + dir + "/scene/steady.flrec"),
            std::string::npos)
      << r.out;
  for (const char* f :
       {"scene/steady.flrec", "scene/dark.flrec", "capture.flrec", "dark.fldark", "selection.json", "flame.flmodel",
        "synthesized.mp4", "sidebyside.mp4", "realism.json", "plots/spectra.png", "plots/std_ratio.png",
        "plots/total_light.png", "plots/em_log_likelihood.png", "plots/contact_sheet.png"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  auto rec = RecordingReader::open(dir + "/capture.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->info().width, 512);
  EXPECT_EQ((*rec)->info().height, 512);
  EXPECT_EQ((*rec)->info().bitDepth, 12);
  EXPECT_EQ((*rec)->info().framesDropped, 0u);

  // The summary: one line a goal, "met", "MISSED" or "unknown", after its heading.
  const std::size_t heading = r.out.find("demo: summary, goal by goal\n");
  ASSERT_NE(heading, std::string::npos) << r.out;
  std::vector<std::pair<std::string, std::string>> verdicts;  // (verdict, text)
  std::istringstream lines(r.out.substr(heading));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line) && !line.empty()) {
    std::istringstream words(line);
    std::string verdict;
    words >> verdict;
    std::string text;
    std::getline(words >> std::ws, text);
    verdicts.emplace_back(verdict, text);
  }
  auto evaluate =
      flame::test::runFlamectl({"evaluate", "--model", dir + "/flame.flmodel", "--in", dir + "/capture.flrec",
                                "--selection", dir + "/selection.json", "--dark", dir + "/dark.fldark", "--json"},
                               600.0);
  ASSERT_EQ(evaluate.exitCode, 0) << evaluate.err;
  const auto report = nlohmann::json::parse(evaluate.out);
  std::vector<std::pair<std::string, std::string>> realism;
  for (const auto& [verdict, text] : verdicts)
    if (text.rfind("realism: ", 0) == 0) realism.emplace_back(verdict, text.substr(9));
  ASSERT_EQ(realism.size(), report["goal_details"].size()) << r.out;
  std::size_t missed = 0;
  for (std::size_t i = 0; i < realism.size(); ++i) {
    const auto& g = report["goal_details"][i];
    EXPECT_EQ(realism[i].second, g["description"].get<std::string>());
    EXPECT_EQ(realism[i].first, g["met"].get<bool>() ? "met" : "MISSED") << realism[i].second;
    missed += g["met"].get<bool>() ? 0 : 1;
  }
  EXPECT_EQ(missed, 0u) << r.out;
  auto verdictOf = [&](const std::string& start) {
    for (const auto& [verdict, text] : verdicts)
      if (text.rfind(start, 0) == 0) return verdict;
    return std::string("absent");
  };
  EXPECT_EQ(verdictOf("recorded 300 of 300 frames, 0 dropped"), "met") << r.out;
  EXPECT_EQ(verdictOf("camera rate"), "met") << r.out;
  EXPECT_EQ(verdictOf("curation: a clean run of 100 frames"), "met") << r.out;
  // Framed tightly, the candle's puffs leave the top now and then: curation has frames to reject.
  EXPECT_NE(r.out.find("cut_off"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("; 0 of 300 frames rejected"), std::string::npos) << r.out;
  EXPECT_NE(verdictOf("whole demo in"), "absent") << r.out;  // its 60 s goal is a Release figure (scripts/bench)
  EXPECT_EQ(r.err.find("goal missed") == std::string::npos, missed == 0 && verdictOf("whole demo in") == "met")
      << r.err;
  std::cout << r.out.substr(heading) << "\n";

  // #14's prediction goal on the demo's own 100-frame selection, for both EM learners with flamectl learn's defaults:
  // held-out one-step MSE (the last 20 rows, training-std units) <= 0.9x the better of persistence and ridge AR(2)
  // cross-validated on the 80 training rows (LearningPeers.h). The demo learned with em-kalman; em-condensation
  // learns a copy of its model, and its synthesized flames are judged by flamectl evaluate.
  {
    auto series = flame::learning::TimeSeries::readCsv(dir + "/flame.flmodel/params.csv", {"frame_id"});
    ASSERT_TRUE(series.ok()) << series.error();
    const Eigen::MatrixXd& y = series->values;
    ASSERT_EQ(y.rows(), 100);
    const flame::test::PeerScores peers = flame::test::peerScores(y, 80);
    const std::string copy = scratchDir() + "/demo-condensation.flmodel";
    fs::copy(dir + "/flame.flmodel", copy, fs::copy_options::recursive);
    auto learn = flame::test::runFlamectl({"--quiet", "learn", "--model", copy, "--method", "em-condensation"}, 900.0);
    ASSERT_EQ(learn.exitCode, 0) << learn.err;
    // And its flames meet every realism goal too, as the demo's em-kalman ones did above.
    auto judged = flame::test::runFlamectl({"evaluate", "--model", copy, "--in", dir + "/capture.flrec", "--selection",
                                            dir + "/selection.json", "--dark", dir + "/dark.fldark", "--json"},
                                           600.0);
    ASSERT_EQ(judged.exitCode, 0) << judged.err;
    const auto judgedReport = nlohmann::json::parse(judged.out);  // held: a range-for over a temporary's member dangles
    for (const auto& g : judgedReport["goal_details"])
      EXPECT_TRUE(g["met"].get<bool>()) << "em-condensation: " << g["description"].get<std::string>();
    for (const auto& [method, path] :
         {std::pair<std::string, std::string>{"em-kalman", dir + "/flame.flmodel"}, {"em-condensation", copy}}) {
      auto m = flame::model::ModelFile::load(path);
      ASSERT_TRUE(m.ok()) << m.error();
      ASSERT_TRUE(m->dynamics().has_value()) << path;
      const double mse = flame::test::heldOutMse(y, flame::test::processPredictions(*m->dynamics(), y), 80);
      std::cout << "demo selection, " << method << " at K = " << m->dynamics()->order() << ": held-out MSE " << mse
                << ", " << mse / peers.best() << "x the better peer (persistence " << peers.persistence << ", ridge "
                << peers.ridge << "; goal <= 0.9x)\n";
      EXPECT_LE(mse / peers.best(), 0.9) << method;
    }
  }

  // The scene is made once: a second demo in the same folder streams it again.
  auto again = flame::test::runFlamectl({"demo", "--out", dir, "--record-only", "--frames", "20"}, 300.0);
  ASSERT_EQ(again.exitCode, 0) << again.out << again.err;
  EXPECT_NE(again.out.find("[1/1] record 20 frames from fake:demo?recording="), std::string::npos) << again.out;
  EXPECT_EQ(again.out.find("simulated"), std::string::npos) << again.out;
  auto sceneOnly = flame::test::runFlamectl({"demo", "--out", dir, "--scene-only"}, 60.0);
  ASSERT_EQ(sceneOnly.exitCode, 0) << sceneOnly.err;
  EXPECT_NE(sceneOnly.out.find("is already made"), std::string::npos) << sceneOnly.out;
}

// The quick demo: --size 128x128 streams the bundled flame (nothing simulated) and still ends with
// its summary.
TEST(AravisLoopback, FlamectlDemoAt128StreamsTheBundledFlame) {
  LoopbackLock lock;
  const std::string dir = scratchDir() + "/demo128";
  auto r =
      flame::test::runFlamectl({"demo", "--out", dir, "--size", "128x128", "--record-only", "--frames", "40"}, 300.0);
  ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("[1/1] record 40 frames from fake:demo?recording="), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("steady.flrec"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/scene"));
  auto rec = RecordingReader::open(dir + "/capture.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->info().width, 128);
  EXPECT_NE(r.out.find("demo: summary, goal by goal"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("recorded 40 of 40 frames, 0 dropped"), std::string::npos) << r.out;
}

namespace {

/// flamectl started in the background, its stderr into `errFile`.
pid_t startFlamectl(const std::vector<std::string>& args, const std::string& errFile) {
  std::vector<std::string> all = {flame::test::flamectl()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    int err = ::open(errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(err, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int exitCodeOf(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

// #17 item 5: a camera that stops answering while flamectl opens it (SIGSTOP the moment flamectl
// holds it, seen in its control register) is reported in one line within seconds, inside Aravis's
// construction or after it: it took 48-51 s ("automatic packet size failed (read_register
// timeout)", then "cannot set pixel format"), then 13-18 s when the stop landed in arv_camera_new.
TEST(AravisLoopback, ACameraThatStopsAnsweringWhileBeingOpenedIsReportedWithinSecondsWhereverTheStopLands) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  // Where the stop lands, seen in the camera's registers: the moment flamectl takes control (inside
  // Aravis's construction of the device, or just after it), and the moment it points the stream
  // channel at itself (SCDA, 0x0D18: inside the stream's creation, before the acquisition starts;
  // CI once landed there and took 12.6 s, "cannot create the stream: No stream channel found").
  struct Landing {
    const char* what;
    uint32_t reg;
  };
  for (const Landing landing : {Landing{"taking control", 0x0A00}, Landing{"creating the stream", 0x0D18}}) {
    // By address, and by Aravis id (its address then comes from Aravis's device list).
    for (const std::string uri : {"aravis:127.0.0.1", "aravis:Aravis-Fake-GV01"}) {
      SCOPED_TRACE(uri + ", stopped when " + landing.what);
      ExternalFake fake(0);
      {
        std::string error;
        auto probe = openExternal({}, &error);  // wait until it answers (and let go of it)
        ASSERT_TRUE(probe) << error;
      }
      flame::test::GvcpClient other;
      ASSERT_TRUE(flame::test::waitUntil(
          [&] { return other.read(other.kControlChannelPrivilege) == 0u && other.read(0x0D18) == 0u; }, 10))
          << "the probe did not release the camera";
      const std::string dir = scratchDir(), out = dir + "/never.flrec", errFile = dir + "/stderr.txt";
      const pid_t pid = startFlamectl({"record", "--source", uri, "--frames", "20", "--out", out}, errFile);
      ASSERT_GT(pid, 0);
      const bool held = flame::test::waitUntil(
          [&] {
            auto value = other.read(landing.reg);
            return value && *value != 0;
          },
          30, 0.002);
      kill(fake.pid(), SIGSTOP);
      const auto stoppedAt = std::chrono::steady_clock::now();
      const int code = exitCodeOf(pid);
      const double after = secondsSince(stoppedAt);
      kill(fake.pid(), SIGCONT);
      ASSERT_TRUE(held) << "flamectl never got to " << landing.what << ": " << flame::test::readFile(errFile);
      const std::string err = flame::test::readFile(errFile);
      std::cout << uri << ": camera stopped when " << landing.what << ": flamectl exited " << code << " after " << after
                << " s: " << err;
      EXPECT_EQ(code, 1) << err;
      EXPECT_NE(err.find("flamectl: " + uri + ": the camera stopped answering (no reply to a GVCP request for 2.5 s"),
                std::string::npos)
          << err;
      EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
      // Aravis's own calls (building the device, creating the stream, starting the acquisition)
      // are watched by the source's GVCP probe, which ends them after 2.5 s of silence; between
      // them the first unanswered request does (2.8-5.9 s after the stop). Unwatched, a stop inside
      // them cost 12.6-18.4 s of Aravis's silent retries (48-51 s before #17).
      EXPECT_LT(after, 8.0) << "one line within 2.5 s of silence and a request's retries, whatever the moment";
      // The recording opened before the camera was started is taken back: nothing of it is left.
      EXPECT_FALSE(fs::exists(out));
    }
  }
}

namespace {

// The tests of a camera that stops after the open start with a source opened on the external fake
// once it answers ...
void openOnTheFake(ExternalFake& fake, std::unique_ptr<AravisSource>& source) {
  ASSERT_EQ(fake.waitUntilUp(), "");
  std::string error;
  source = openExternal({}, &error);
  ASSERT_TRUE(source) << error;
}

// ... and end with it released at once: a source that saw its camera stop does not wait out
// Aravis's retries on its way out.
void expectGoneAtOnce(std::unique_ptr<AravisSource>& source) {
  const auto gone = std::chrono::steady_clock::now();
  source.reset();
  EXPECT_LT(secondsSince(gone), 1.0);
}

}  // namespace

// A camera that stops after the open and before the start is refused by the start within seconds,
// and the source it leaves refuses again at once and goes without waiting out Aravis's retries.
// (The start's watch also counts the silence from its own beginning, since the camera answered the
// whole open: CI once stopped the camera after the start's first requests were answered and before
// its probe's first one was sent, and Aravis's retries took 13.4 s. That interleaving of two threads
// cannot be forced from here; the SCDA landing above is the nearest.)
TEST(AravisLoopback, ACameraThatStopsBetweenTheOpenAndTheStartIsReportedWithinSeconds) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  std::unique_ptr<AravisSource> source;
  ASSERT_NO_FATAL_FAILURE(openOnTheFake(fake, source));
  fake.stop();
  const auto stoppedAt = std::chrono::steady_clock::now();
  Status started = source->start([](const FrameRef&) {}, [](const Status&) {});
  const double after = secondsSince(stoppedAt);
  fake.resume();
  ASSERT_FALSE(started);
  std::cout << "stopped before the start: refused after " << after << " s: " << started.error() << "\n";
  EXPECT_NE(
      started.error().find("aravis:127.0.0.1: the camera stopped answering (no reply to a GVCP request for 2.5 s, "
                           "while starting the acquisition)"),
      std::string::npos)
      << started.error();
  EXPECT_LT(after, 5.0) << "2.5 s of silence, not Aravis's retries";
  // The source refuses again at once, and going away does not wait out Aravis's retries.
  const auto again = std::chrono::steady_clock::now();
  EXPECT_FALSE(source->start([](const FrameRef&) {}, [](const Status&) {}));
  source.reset();
  EXPECT_LT(secondsSince(again), 1.0);
}

// A recording asks the camera's capabilities between the open and the start. Of a camera that
// stopped there, the list ends at its first unanswered read (each read is 2.5 s of Aravis's
// retries: CI's recording took 10-20 s to say so), nothing more is asked of it, and the start
// refuses. (Aravis may answer a read from its cache of the registers, so which call waits is not
// known: at most one wait of 2.5 s in all is.)
TEST(AravisLoopback, TheCapabilitiesOfACameraThatStoppedCostOneRequestAndTheStartRefusesAtOnce) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  std::unique_ptr<AravisSource> source;
  ASSERT_NO_FATAL_FAILURE(openOnTheFake(fake, source));
  fake.stop();
  const auto stoppedAt = std::chrono::steady_clock::now();
  std::vector<double> listed;
  for (int i = 0; i < 3; ++i) {
    const auto t = std::chrono::steady_clock::now();
    (void)source->capabilities();
    listed.push_back(secondsSince(t));
  }
  const auto startAt = std::chrono::steady_clock::now();
  Status started = source->start([](const FrameRef&) {}, [](const Status&) {});
  const double refusedAfter = secondsSince(startAt);
  const double total = secondsSince(stoppedAt);
  fake.resume();
  std::cout << "capabilities of a stopped camera, three times: " << listed[0] << ", " << listed[1] << ", " << listed[2]
            << " s; the start refused after " << refusedAfter << " s; " << total << " s in all: " << started.error()
            << "\n";
  ASSERT_FALSE(started);
  EXPECT_NE(
      started.error().find("aravis:127.0.0.1: the camera stopped answering (no reply to a GVCP request for 2.5 s"),
      std::string::npos)
      << started.error();
  EXPECT_LT(total, 4.5) << "one unanswered read (2.5 s) in all, not one per capability and call";
  expectGoneAtOnce(source);
}

// A setting asked of a camera that stopped answering is named as that, after one unanswered request
// (2.5 s), and every setting after it is refused at once: before, a silent camera's availability check
// read as "no such control" (`record --auto-exposure` said "this camera has no exposure control") and a
// silent read-back of the trigger as "the camera reads back off".
TEST(AravisLoopback, SettingsAskedOfACameraThatStoppedNameItAfterOneRequest) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  std::unique_ptr<AravisSource> source;
  ASSERT_NO_FATAL_FAILURE(openOnTheFake(fake, source));
  // A value other than the one the camera holds: Aravis's register cache answers a write of the
  // value it holds without asking the camera.
  const double exposure = source->info().exposureUs;
  fake.stop();
  const auto stoppedAt = std::chrono::steady_clock::now();
  std::vector<std::pair<std::string, Status>> asked;
  asked.emplace_back("exposure", source->setExposureUs(exposure > 5000 ? exposure - 1000 : exposure + 1000));
  const double first = secondsSince(stoppedAt);
  asked.emplace_back("gain", source->setGainDb(1));
  asked.emplace_back("frame rate", source->setFrameRate(20));
  asked.emplace_back("ROI", source->setRoi(Roi{0, 0, 256, 256}));
  TriggerSettings software;
  software.mode = TriggerMode::Software;
  asked.emplace_back("trigger", source->setTrigger(software));
  const double total = secondsSince(stoppedAt);
  fake.resume();
  std::cout << "settings of a stopped camera: the first refused after " << first << " s, all five after " << total
            << " s\n";
  for (const auto& [what, st] : asked) {
    ASSERT_FALSE(st) << what;
    EXPECT_NE(st.error().find("aravis:127.0.0.1: the camera stopped answering (no reply to a GVCP request for 2.5 s"),
              std::string::npos)
        << what << ": " << st.error();
  }
  EXPECT_LT(total, 4.5) << "one unanswered request (2.5 s) in all, not one per setting";
  expectGoneAtOnce(source);
}

// #17 item 16: a camera another controller holds (as a killed flamectl's connection does until the
// camera's heartbeat times out) is named as held, with the holder's IP, and asked again each second:
// flamectl records once it is let go, and refuses in one line when it is not (every run had said
// "camera lost (no frame for 2.5 s)").
TEST(AravisLoopback, ACameraHeldByAnotherControllerIsNamedAndWaitedFor) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  {
    std::string error;
    auto probe = openExternal({}, &error);
    ASSERT_TRUE(probe) << error;
  }
  flame::test::GvcpClient holder;
  ASSERT_TRUE(flame::test::waitUntil([&] { return holder.write(holder.kControlChannelPrivilege, 2); }, 10))
      << "could not take control of the fake camera";
  // As a controller that streams does: the stream channel's destination is its own address.
  ASSERT_TRUE(holder.write(0x0D18, 0x7F000001));
  // Heartbeats (any request of the controller) keep it held.
  std::atomic<bool> beating{true};
  std::thread heartbeat([&] {
    while (beating.load()) {
      (void)holder.read(holder.kControlChannelPrivilege);
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
  });
  const std::string dir = scratchDir(), errFile = dir + "/held.txt";
  // Held throughout: refused after the wait, naming the holder.
  const auto t0 = std::chrono::steady_clock::now();
  const int refused = exitCodeOf(
      startFlamectl({"record", "--source", "aravis:127.0.0.1", "--frames", "5", "--out", dir + "/a.flrec"}, errFile));
  const double waited = secondsSince(t0);
  const std::string err = flame::test::readFile(errFile);
  std::cout << "held throughout: exit " << refused << " after " << waited << " s: " << err;
  EXPECT_EQ(refused, 1) << err;
  EXPECT_NE(err.find("held by another controller (IP 127.0.0.1)"), std::string::npos) << err;
  EXPECT_NE(err.find("flamectl: aravis:127.0.0.1: held by another controller (IP 127.0.0.1) for the 10 s waited"),
            std::string::npos)
      << err;
  EXPECT_LT(waited, 25.0);
  EXPECT_FALSE(fs::exists(dir + "/a.flrec"));
  EXPECT_EQ(holder.read(holder.kControlChannelPrivilege), 2u) << "the holder still holds it";
  // Let go once flamectl says it waits: it takes the camera and records.
  const std::string errFile2 = dir + "/released.txt";
  const pid_t pid =
      startFlamectl({"record", "--source", "aravis:127.0.0.1", "--frames", "5", "--out", dir + "/b.flrec"}, errFile2);
  const bool saidWaiting = flame::test::waitUntil(
      [&] { return flame::test::readFile(errFile2).find("waiting up to") != std::string::npos; }, 20);
  beating = false;  // the heartbeat's requests would share the socket with the release
  heartbeat.join();
  EXPECT_TRUE(saidWaiting);
  EXPECT_TRUE(holder.write(holder.kControlChannelPrivilege, 0));
  const int recorded = exitCodeOf(pid);
  const std::string err2 = flame::test::readFile(errFile2);
  EXPECT_EQ(recorded, 0) << err2;
  EXPECT_NE(err2.find("held by another controller (IP 127.0.0.1); waiting up to 10 s"), std::string::npos) << err2;
  auto rec = RecordingReader::open(dir + "/b.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->size(), 5u);
}

// The studio's case: the demo camera streams to a live view; record() joins that acquisition and
// leaves it, without closing or reopening the camera. The live view sees every frame throughout,
// and the recording is a run of those frames with no gap (its first frame follows one the live
// view saw before the switch), its counters counting from the switch.
TEST(AravisLoopback, RecordingFromTheLiveDemoCameraLosesNoFrameAtTheSwitchAndLeavesItLive) {
  LoopbackLock lock;
  const std::string dir = scratchDir();
  const std::string source = writeDemoRecording(dir, 40, 320, 240);
  const std::string uri = "fake:live?recording=" + source;
  auto opened = openSource(uri);  // the one open: a second of fake:live would find the port taken
  ASSERT_TRUE(opened.ok()) << opened.error();
  CaptureSource& camera = **opened;
  flame::test::IdLog live("live");
  Acquisition acquisition(camera);
  acquisition.addConsumer(live);
  ASSERT_TRUE(acquisition.start().ok());
  ASSERT_TRUE(flame::test::waitUntil([&] { return live.count() >= 40; }, 30.0, 0.005));

  RecordSettings settings;
  settings.source = uri;
  settings.out = dir + "/take.flrec";
  settings.frames = 80;
  const std::string before = isoTimeNow();
  auto summary = record(camera, &acquisition, settings);
  const std::string after = isoTimeNow();
  ASSERT_TRUE(summary.ok()) << summary.error();
  EXPECT_TRUE(summary->ended.ok()) << summary->ended.error();
  EXPECT_TRUE(camera.running()) << "recording stopped the live camera";
  const std::size_t seenAtReturn = live.count();
  ASSERT_TRUE(flame::test::waitUntil([&] { return live.count() >= seenAtReturn + 20; }, 30.0, 0.005))
      << "the live view stopped with the recording";
  acquisition.stop();

  const std::vector<uint64_t> all = live.ids();
  const std::vector<uint64_t> rec = recordedIds(settings.out);
  ASSERT_EQ(rec.size(), 80u);
  EXPECT_TRUE(consecutive(all)) << "the live view missed frames (transport drops: " << camera.stats().droppedTransport
                                << ")";
  EXPECT_TRUE(consecutive(rec)) << "the recording has a gap";
  auto at = std::find(all.begin(), all.end(), rec.front());
  ASSERT_NE(at, all.end()) << "the recording's first frame never reached the live view";
  ASSERT_NE(at, all.begin()) << "the live view saw no frame before the recording's first";
  EXPECT_EQ(*(at - 1) + 1, rec.front()) << "a frame between the live view's and the recording's is missing";
  ASSERT_GE(static_cast<std::size_t>(all.end() - at), rec.size());
  EXPECT_TRUE(std::equal(rec.begin(), rec.end(), at)) << "the recording is not the run of frames the live view saw";
  EXPECT_GT(all.back(), rec.back()) << "no live frame after the recording";
  std::cout << "live view " << all.front() << "…" << all.back() << ", recording " << rec.front() << "…" << rec.back()
            << " (" << (at - all.begin()) << " live frames before it)\n";

  // recording.json: the camera's identity, a start time within the call, counters from the switch.
  EXPECT_EQ(summary->received, 80u);
  EXPECT_EQ(summary->written, 80u);
  EXPECT_EQ(summary->dropped(), 0u);
  EXPECT_EQ(summary->stopReason, kStopFrameCount);
  auto reader = RecordingReader::open(settings.out);
  ASSERT_TRUE(reader.ok()) << reader.error();
  const RecordingInfo& info = (*reader)->info();
  EXPECT_EQ(info.backend, "fake");
  EXPECT_EQ(info.serial, camera.info().serial);
  EXPECT_EQ(info.deviceId, camera.info().deviceId);
  EXPECT_EQ(info.pixelFormat, camera.info().pixelFormat);
  EXPECT_GE(info.startTime, before);
  EXPECT_LE(info.startTime, after);
  EXPECT_EQ(info.framesReceived, 80u);
  EXPECT_EQ(info.framesWritten, 80u);
  EXPECT_EQ(info.framesDropped, 0u);
  EXPECT_EQ(info.stopReason, kStopFrameCount);
  EXPECT_TRUE(info.complete);

  // Stopped but still open, the same camera records again under an acquisition of record()'s own,
  // and is left open: live view starts again on it.
  settings.out = dir + "/again.flrec";
  settings.frames = 20;
  auto again = record(camera, nullptr, settings);
  ASSERT_TRUE(again.ok()) << again.error();
  EXPECT_EQ(again->written, 20u);
  EXPECT_FALSE(camera.running());
  EXPECT_TRUE(consecutive(recordedIds(settings.out)));
  flame::test::IdLog relive("live");
  Acquisition second(camera);
  second.addConsumer(relive);
  ASSERT_TRUE(second.start().ok());
  EXPECT_TRUE(flame::test::waitUntil([&] { return relive.count() >= 5; }, 30.0, 0.005));
  second.stop();
}

// What record() cannot do to a streaming source is refused naming the option or the source, with
// no file left behind and the stream untouched.
TEST(AravisLoopback, RecordingFromAStreamingSourceRefusesOpenTimeSettingsAndAStrangeAcquisition) {
  LoopbackLock lock;
  const std::string dir = scratchDir();
  const std::string source = writeDemoRecording(dir, 10, 160, 120);
  auto opened = openSource("fake:refuse?recording=" + source);
  ASSERT_TRUE(opened.ok()) << opened.error();
  CaptureSource& camera = **opened;
  ASSERT_EQ(camera.info().pixelFormat, "Mono12p");
  flame::test::IdLog live("live");
  Acquisition acquisition(camera);
  acquisition.addConsumer(live);
  RecordSettings settings;
  settings.out = dir + "/x.flrec";
  settings.frames = 5;
  auto notStreaming = record(camera, &acquisition, settings);
  ASSERT_FALSE(notStreaming.ok());
  EXPECT_NE(notStreaming.error().find("fake:refuse: is not streaming"), std::string::npos) << notStreaming.error();
  ASSERT_TRUE(acquisition.start().ok());
  ASSERT_TRUE(flame::test::waitUntil([&] { return live.count() >= 3; }, 30.0, 0.005));

  struct Case {
    std::function<void(RecordSettings&)> set;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {[](RecordSettings& s) { s.pixelFormat = "Mono8"; }, "--pixel-format: fake:refuse is streaming with Mono12p"},
      {[](RecordSettings& s) {
         s.roi = Roi{0, 0, 32, 24};
       },
       "--roi: fake:refuse is streaming"},
      {[](RecordSettings& s) { s.fps = 10.0; }, "--fps: fake:refuse is streaming"},
      {[&](RecordSettings& s) { s.exposureUs = camera.info().exposureUs + 100.0; }, "--exposure-us: fake:refuse"},
      {[&](RecordSettings& s) { s.gainDb = camera.info().gainDb + 1.0; }, "--gain-db: fake:refuse"},
      {[](RecordSettings& s) {
         TriggerSettings t;
         t.mode = TriggerMode::Software;
         s.trigger = t;
       },
       "--trigger: fake:refuse is streaming with trigger free-run, not software"},
  };
  for (const Case& c : cases) {
    RecordSettings s = settings;
    c.set(s);
    auto refused = record(camera, &acquisition, s);
    ASSERT_FALSE(refused.ok()) << c.expect;
    EXPECT_NE(refused.error().find(c.expect), std::string::npos) << refused.error();
    EXPECT_FALSE(fs::exists(settings.out)) << c.expect << ": a file was left";
  }
  // What it streams with already is accepted as asked.
  RecordSettings same = settings;
  same.pixelFormat = camera.info().pixelFormat;
  if (camera.info().exposureUs > 0) same.exposureUs = camera.info().exposureUs;
  auto withSame = record(camera, &acquisition, same);
  ASSERT_TRUE(withSame.ok()) << withSame.error();
  EXPECT_EQ(withSame->written, 5u);

  settings.out = dir + "/y.flrec";
  auto alone = record(camera, nullptr, settings);
  ASSERT_FALSE(alone.ok());
  EXPECT_NE(alone.error().find("fake:refuse: is already streaming"), std::string::npos) << alone.error();
  auto replay = openSource(source);
  ASSERT_TRUE(replay.ok()) << replay.error();
  Acquisition strange(**replay);
  auto mismatched = record(camera, &strange, settings);
  ASSERT_FALSE(mismatched.ok());
  EXPECT_NE(mismatched.error().find("another source"), std::string::npos) << mismatched.error();
  EXPECT_FALSE(fs::exists(settings.out));
  const std::size_t seen = live.count();
  EXPECT_TRUE(flame::test::waitUntil([&] { return live.count() >= seen + 5; }, 30.0, 0.005))
      << "a refused recording disturbed the stream";
  acquisition.stop();
  EXPECT_TRUE(consecutive(live.ids()));
}

// The demo camera's GenICam tree through CaptureSource: categories before their features, types,
// ranges, units and entries; writes range-checked and read back, info() following them.
TEST(AravisLoopback, TheFeatureTreeListsEveryFeatureWithItsRangeAndWritesAreCheckedAndReadBack) {
  LoopbackLock lock;
  auto opened = openSource("fake:feat");
  ASSERT_TRUE(opened.ok()) << opened.error();
  CaptureSource& s = **opened;
  auto tree = s.features();
  ASSERT_TRUE(tree.ok()) << tree.error();
  ASSERT_GT(tree->size(), 20u);
  const Feature* width = findFeature(*tree, "Width");
  ASSERT_NE(width, nullptr);
  EXPECT_EQ(width->type, FeatureType::Integer);
  EXPECT_EQ(width->access, FeatureAccess::ReadWrite);
  ASSERT_TRUE(width->min && width->max);
  EXPECT_EQ(*width->max, 2048.0);
  EXPECT_EQ(width->value, std::to_string(s.info().width));
  // Width is listed under its category, which comes first and is one level up.
  const Feature* category = findFeature(*tree, width->category);
  ASSERT_NE(category, nullptr) << width->category;
  EXPECT_EQ(category->type, FeatureType::Category);
  EXPECT_EQ(category->depth + 1, width->depth);
  EXPECT_LT(category - tree->data(), width - tree->data());
  const Feature* format = findFeature(*tree, "PixelFormat");
  ASSERT_NE(format, nullptr);
  EXPECT_EQ(format->type, FeatureType::Enumeration);
  EXPECT_NE(std::find(format->entries.begin(), format->entries.end(), "Mono16"), format->entries.end());
  EXPECT_EQ(format->value, s.info().pixelFormat);
  const Feature* sensor = findFeature(*tree, "SensorWidth");
  ASSERT_NE(sensor, nullptr);
  EXPECT_EQ(sensor->access, FeatureAccess::ReadOnly);
  const Feature* trigger = findFeature(*tree, "TriggerSoftware");
  ASSERT_NE(trigger, nullptr);
  EXPECT_EQ(trigger->type, FeatureType::Command);
  const Feature* exposure = findFeature(*tree, "ExposureTimeAbs");
  ASSERT_NE(exposure, nullptr);
  EXPECT_EQ(exposure->type, FeatureType::Float);

  auto set = s.setFeature("Width", "160");
  ASSERT_TRUE(set.ok()) << set.error();
  EXPECT_EQ(set->value, "160");
  EXPECT_EQ(s.info().width, 160);
  set = s.setFeature("PixelFormat", "Mono8");
  ASSERT_TRUE(set.ok()) << set.error();
  EXPECT_EQ(s.info().pixelFormat, "Mono8");

  auto refused = s.setFeature("Width", "100000");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("fake:feat: Width: 100000 is out of range ["), std::string::npos) << refused.error();
  EXPECT_EQ(s.info().width, 160);
  refused = s.setFeature("SensorWidth", "8");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("SensorWidth is read-only"), std::string::npos) << refused.error();
  refused = s.setFeature("PixelFormat", "Mono10");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("is not one of its entries"), std::string::npos) << refused.error();
  refused = s.setFeature("NoSuchFeature", "1");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("has no feature 'NoSuchFeature'"), std::string::npos) << refused.error();
}

// flamectl features: the tree, one feature read, NAME=VALUE set and read back in one run, and each
// bad request a one-line error with a non-zero exit.
TEST(AravisLoopback, FlamectlFeaturesListsReadsAndSetsAndRefusesBadWritesInOneLine) {
  LoopbackLock lock;
  auto list = flame::test::runFlamectl({"features", "fake:feat", "--json"});
  ASSERT_EQ(list.exitCode, 0) << list.err;
  const auto j = nlohmann::json::parse(list.out);
  bool sawWidth = false;
  for (const auto& f : j["features"])
    if (f["name"] == "Width") {
      sawWidth = true;
      EXPECT_EQ(f["type"], "integer");
      EXPECT_EQ(f["access"], "RW");
      EXPECT_EQ(f["max"], 2048);
    }
  EXPECT_TRUE(sawWidth) << list.out;
  auto text = flame::test::runFlamectl({"features", "fake:feat"});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("\n  Width  integer RW  "), std::string::npos) << text.out;

  auto rw = flame::test::runFlamectl({"features", "fake:feat", "Width=160", "Width", "--json"});
  ASSERT_EQ(rw.exitCode, 0) << rw.err;
  const auto k = nlohmann::json::parse(rw.out);
  ASSERT_EQ(k["features"].size(), 2u);
  EXPECT_EQ(k["features"][0]["value"], "160");
  EXPECT_EQ(k["features"][1]["value"], "160");

  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{"features", "fake:feat", "SensorWidth=8"}, "SensorWidth is read-only"},
      {{"features", "fake:feat", "Width=100000"}, "Width: 100000 is out of range ["},
      {{"features", "fake:feat", "Width=wide"}, "Width: 'wide' is not an integer"},
      {{"features", "fake:feat", "Nope"}, "has no feature 'Nope'"},
      {{"features", "fake:feat", "=3"}, "expected NAME or NAME=VALUE"},
      {{"features", "replay:" + flame::test::sourceDir() + "/fixtures/data/steady.flrec"},
       "this source has no camera features"},
  };
  for (const auto& [args, message] : bad) {
    auto r = flame::test::runFlamectl(args);
    EXPECT_NE(r.exitCode, 0) << args.back();
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

// flamectl features on arv-fake-gv-camera-0.8 (Aravis's own GigE fake, in its own process): the
// tree and --json, a read, a write read back in the same run, and a read-only and an out-of-range
// write refused in one line each, with a non-zero exit.
TEST(AravisLoopback, FlamectlFeaturesOnTheExternalFakeListsReadsSetsAndRefusesBadWritesInOneLine) {
  if (!haveProgram(kFakeTool)) GTEST_SKIP() << kFakeTool << " not installed";
  LoopbackLock lock;
  ExternalFake fake(0);
  ASSERT_EQ(fake.waitUntilUp(), "");
  const std::string uri = "aravis:127.0.0.1";
  auto text = flame::test::runFlamectl({"features", uri});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("ImageFormatControl\n"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("\n  Width  integer RW  "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("\n  SensorWidth  integer RO  2048"), std::string::npos) << text.out;

  auto list = flame::test::runFlamectl({"features", uri, "--json"});
  ASSERT_EQ(list.exitCode, 0) << list.err;
  const auto j = nlohmann::json::parse(list.out);
  std::map<std::string, nlohmann::json> byName;
  for (const auto& f : j["features"]) byName[f["name"].get<std::string>()] = f;
  std::cout << kFakeTool << ": " << byName.size() << " features\n";
  ASSERT_TRUE(byName.count("Width")) << list.out;
  EXPECT_EQ(byName["Width"]["type"], "integer");
  EXPECT_EQ(byName["Width"]["access"], "RW");
  EXPECT_EQ(byName["Width"]["max"], 2048);
  ASSERT_TRUE(byName.count("ExposureTimeAbs")) << list.out;
  EXPECT_EQ(byName["ExposureTimeAbs"]["type"], "float");
  EXPECT_FALSE(byName.count("GainRaw") || byName.count("Gain")) << "the external fake lists no gain";
  EXPECT_EQ(byName["PixelFormat"]["value"], "Mono16");
  EXPECT_EQ(byName["SensorWidth"]["access"], "RO");

  auto read = flame::test::runFlamectl({"features", uri, "Width", "--json"});
  ASSERT_EQ(read.exitCode, 0) << read.err;
  const auto r = nlohmann::json::parse(read.out);
  ASSERT_EQ(r["features"].size(), 1u);
  EXPECT_EQ(r["features"][0]["name"], "Width");
  EXPECT_EQ(r["features"][0]["value"], byName["Width"]["value"]);

  auto rw = flame::test::runFlamectl({"features", uri, "Width=160", "Width", "--json"});
  ASSERT_EQ(rw.exitCode, 0) << rw.err;
  const auto k = nlohmann::json::parse(rw.out);
  ASSERT_EQ(k["features"].size(), 2u);
  EXPECT_EQ(k["features"][0]["value"], "160");
  EXPECT_EQ(k["features"][1]["value"], "160");
  // A GigE camera keeps a value until it is reset: a later run reads it back.
  auto again = flame::test::runFlamectl({"features", uri, "Width"});
  ASSERT_EQ(again.exitCode, 0) << again.err;
  EXPECT_NE(again.out.find("Width  integer RW  160"), std::string::npos) << again.out;

  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{"features", uri, "SensorWidth=8"}, uri + ": SensorWidth is read-only (its value is 2048)"},
      {{"features", uri, "Width=100000"}, uri + ": Width: 100000 is out of range [1, 2048]"},
  };
  for (const auto& [args, message] : bad) {
    auto b = flame::test::runFlamectl(args);
    EXPECT_EQ(b.exitCode, 1) << args.back();
    EXPECT_NE(b.err.find(message), std::string::npos) << b.err;
    EXPECT_EQ(std::count(b.err.begin(), b.err.end(), '\n'), 1) << b.err;
  }
  auto unchanged = flame::test::runFlamectl({"features", uri, "Width", "SensorWidth"});
  ASSERT_EQ(unchanged.exitCode, 0) << unchanged.err;
  EXPECT_NE(unchanged.out.find("Width  integer RW  160"), std::string::npos) << "a refused write changed the camera";
  EXPECT_NE(unchanged.out.find("SensorWidth  integer RO  2048"), std::string::npos) << unchanged.out;
}
