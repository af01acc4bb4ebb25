// Aravis backend over the real GigE Vision protocol on loopback: the demo camera, packet loss, a killed camera, controls.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <mutex>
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
#include "support/TestSupport.h"

namespace fs = std::filesystem;
using namespace flame::capture;
using flame::Status;
using flame::test::haveProgram;
using flame::test::scratchDir;

namespace {

constexpr const char* kFakeTool = "arv-fake-gv-camera-0.8";

// Every GigE fake on this host binds 127.0.0.1:3956: tests that start one take this lock so that
// ctest -j cannot run two at once.
class LoopbackLock {
 public:
  LoopbackLock() {
    fd_ = ::open("/tmp/flame-gige-loopback.lock", O_CREAT | O_RDWR, 0666);
    if (fd_ >= 0) ::flock(fd_, LOCK_EX);
  }
  ~LoopbackLock() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  int fd_ = -1;
};

// arv-fake-gv-camera-0.8 as a child process.
class ExternalFake {
 public:
  explicit ExternalFake(int lostPerThousand) {
    pid_ = fork();
    if (pid_ == 0) {
      int null = ::open("/dev/null", O_RDWR);
      dup2(null, 1);
      dup2(null, 2);
      std::string ratio = std::to_string(lostPerThousand);
      execlp(kFakeTool, kFakeTool, "-i", "127.0.0.1", "-r", ratio.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~ExternalFake() { kill(); }
  void kill() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
};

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
  setenv("FLAME_DEMO_RECORDING", source.c_str(), 1);

  RecordSettings settings;
  settings.source = "fake:itest";
  settings.out = dir + "/out.flrec";
  settings.frames = 200;
  auto summary = record(settings);
  unsetenv("FLAME_DEMO_RECORDING");
  ASSERT_TRUE(summary.ok()) << summary.error();
  EXPECT_TRUE(summary->ended.ok()) << summary->ended.error();
  EXPECT_EQ(summary->written, 200u);
  EXPECT_EQ(summary->sourceStats.dropped(), 0u);
  EXPECT_EQ(summary->sourceStats.incomplete, 0u);
  EXPECT_EQ(summary->recorderDrops, 0u);
  EXPECT_EQ(summary->source.backend, "fake");
  EXPECT_EQ(summary->source.pixelFormat, "Mono16");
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

  Status pf = s.setPixelFormat("Mono12p");
  ASSERT_FALSE(pf.ok());
  EXPECT_NE(pf.error().find("allowed:"), std::string::npos) << pf.error();
  ASSERT_TRUE(s.setPixelFormat("Mono8").ok());
  EXPECT_EQ(s.info().pixelFormat, "Mono8");
  EXPECT_EQ(s.info().bitDepth, 8);
  ASSERT_TRUE(s.setPixelFormat("Mono16").ok());

  // Software trigger: one frame per trigger, none without.
  ASSERT_TRUE(s.setTriggerMode(TriggerMode::Software).ok());
  std::atomic<int> frames{0};
  ASSERT_TRUE(s.start([&](FrameRef f) { if (f->info.status == FrameStatus::Complete) ++frames; }, [](flame::Status) {}).ok());
  EXPECT_FALSE(s.setRoi(Roi{}).ok());  // not while streaming
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  int before = frames.load();
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(s.softwareTrigger().ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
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
  ASSERT_TRUE(source->setRoi(Roi{0, 0, 256, 64}).ok());  // ~12 packets a frame: some frames survive whole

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

  std::cout << "packet loss " << perThousand / 10.0 << "%: received " << stats.received << ", dropped in transport " << stats.droppedTransport
            << " (failed buffers " << t.failedBuffersDropped << ", id gaps " << t.idGapFrames << "); Aravis: completed "
            << t.completed << ", failures " << t.failures << ", missing packets " << t.missingPackets
            << ", resent " << t.resentPackets << "\n";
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
                         [](const ::testing::TestParamInfo<int>& p) { return std::to_string(p.param) + "PerThousand"; });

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
  std::this_thread::sleep_for(std::chrono::seconds(3));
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
  EXPECT_EQ(stats.droppedTransport, t.idGapFrames);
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
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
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
  setenv("FLAME_DEMO_RECORDING", "/nonexistent/steady.flrec", 1);
  auto missing = openSource("fake:demo");
  unsetenv("FLAME_DEMO_RECORDING");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("FLAME_DEMO_RECORDING"), std::string::npos) << missing.error();
  auto noCamera = AravisSource::open("203.0.113.77");  // TEST-NET-3: nobody answers
  ASSERT_FALSE(noCamera.ok());
  EXPECT_NE(noCamera.error().find("aravis:203.0.113.77"), std::string::npos) << noCamera.error();
  AravisOptions few;
  few.streamBuffers = 4;
  auto tooFew = AravisSource::open("127.0.0.1", {}, few);
  ASSERT_FALSE(tooFew.ok());
  EXPECT_NE(tooFew.error().find("at least 16"), std::string::npos) << tooFew.error();
}
