// Auto exposure over the real GigE Vision protocol: the demo camera's brightness follows exposure and gain, the
// controller converges and never saturates, re-converges when a replayed recording's brightness steps; flamectl, also
// on arv-fake-gv-camera-0.8.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/Acquisition.h"
#include "capture/AutoExposureConsumer.h"
#include "capture/FrameSequence.h"
#include "capture/RecordingReader.h"
#include "capture/RecordingWriter.h"
#include "capture/aravis/AravisSource.h"
#include "capture/aravis/DemoCamera.h"
#include "support/GigeFakes.h"
#include "support/TestSupport.h"

using namespace flame::capture;
using flame::test::LoopbackLock;
using flame::test::scratchDir;

namespace {

std::string steady() { return flame::test::sourceDir() + "/fixtures/data/steady.flrec"; }

// Every frame's number (as the auto-exposure consumer counts them), id and pixels, copied on the
// source's thread (the frames are 128x128: a copy is cheap), and whether it shows a saturated flame pixel.
class FrameLog : public FrameConsumer {
 public:
  std::string name() const override { return "log"; }
  bool offer(const FrameRef& frame) override {
    std::lock_guard lock(mutex);
    ++count;
    ids.push_back(frame->info.frameId);
    images.push_back(frame->image.clone());
    saturated.push_back(AutoExposure::measure(*frame, {}, 1).saturated > 0);
    return true;
  }
  std::mutex mutex;
  uint64_t count = 0;
  std::vector<uint64_t> ids;
  std::vector<cv::Mat> images;
  std::vector<bool> saturated;
};

// The ratio of a frame to the source frame it was sent from, over the flame (source pixels > 400).
double brightnessRatio(const DemoCamera& demo, uint64_t frameId, const cv::Mat& image) {
  auto index = demo.sourceIndexOfId(static_cast<uint16_t>(frameId & 0xFFFF));
  if (!index) return -1.0;
  Frame src;
  if (!demo.sourceFrame(*index, src).ok()) return -1.0;
  cv::Mat mask = src.image > 400;
  return cv::mean(image, mask)[0] / cv::mean(src.image, mask)[0];
}

// The steady flame with its brightness stepping ×2 half-way: frames 0-99 at half, 100-199 as filmed.
std::string writeSteppedRecording(const std::string& dir) {
  auto seq = FrameSequence::open(steady());
  EXPECT_TRUE(seq.ok()) << seq.error();
  if (!seq) return "";
  RecordingInfo info;
  info.backend = "test";
  info.deviceId = "stepped";
  info.pixelFormat = "Mono16";
  info.bitDepth = 12;
  info.width = (*seq)->width();
  info.height = (*seq)->height();
  info.fps = 40;
  RecordingWriter w;
  RecordingOptions o;
  o.overwrite = true;
  const std::string path = dir + "/stepped.flrec";
  EXPECT_TRUE(w.open(path, info, o).ok());
  const std::size_t n = (*seq)->size();
  for (std::size_t i = 0; i < n; ++i) {
    Frame f;
    EXPECT_TRUE((*seq)->read(i, f).ok());
    if (i < n / 2) f.image /= 2;
    f.info.frameId = i;
    EXPECT_TRUE(w.write(f).ok());
  }
  EXPECT_TRUE(w.close(n, 0).ok());
  return path;
}

}  // namespace

TEST(AutoExposureDemo, TheDemoCamerasBrightnessFollowsExposureAndGainAndANewExposureShowsWithinTheLatencyAssumed) {
  LoopbackLock lock;
  auto opened = openSource("fake:aedemo");
  ASSERT_TRUE(opened.ok()) << opened.error();
  auto& source = dynamic_cast<AravisSource&>(**opened);
  const DemoCamera& demo = *source.demoCamera();
  EXPECT_DOUBLE_EQ(source.info().exposureUs, DemoCamera::kDefaultExposureUs);
  EXPECT_DOUBLE_EQ(source.info().gainDb, 0.0);
  const SourceCapabilities caps = source.capabilities();
  ASSERT_GT(caps.gainDb.max, caps.gainDb.min) << "the demo camera offers a gain";

  FrameLog log;
  Acquisition acq(source);
  acq.addConsumer(log);
  ASSERT_TRUE(acq.start().ok());
  ASSERT_TRUE(flame::test::waitUntil([&] { return acq.delivered() >= 10; }, 20.0));
  int maxLatency = 0;
  // Alternate 10 ms at 0 dB (×1), 10 ms at 6 dB (×2) and 20 ms at 0 dB (×2): count the frames
  // after each change that still show the old brightness.
  struct Step {
    double exposureUs, gainDb, ratio;
  };
  const Step steps[] = {{20000, 0, 2.0}, {10000, 0, 1.0}, {10000, 6, 1.995}, {10000, 0, 1.0}, {20000, 0, 2.0}};
  for (const Step& step : steps) {
    ASSERT_TRUE(source.setExposureUs(step.exposureUs).ok());
    ASSERT_TRUE(source.setGainDb(step.gainDb).ok());
    EXPECT_NEAR(source.info().gainDb, step.gainDb, 1e-9);
    uint64_t at = 0;
    {
      std::lock_guard l(log.mutex);
      at = log.count;
    }
    ASSERT_TRUE(flame::test::waitUntil(
        [&] {
          std::lock_guard l(log.mutex);
          return log.count >= at + 8;
        },
        20.0));
    std::lock_guard l(log.mutex);
    int stale = 0;
    for (uint64_t k = at; k < at + 8; ++k) {
      const double r = brightnessRatio(demo, log.ids[k], log.images[k]);
      ASSERT_GT(r, 0) << "frame " << log.ids[k] << " matches no source frame";
      if (std::abs(r - step.ratio) > 0.02 * step.ratio) {
        EXPECT_EQ(stale, static_cast<int>(k - at)) << "a frame with the old brightness after one with the new";
        ++stale;
      }
    }
    maxLatency = std::max(maxLatency, stale);
  }
  acq.stop();
  std::printf("demo camera: a new exposure or gain shows at most %d frame(s) after it was applied (assumed: %d)\n",
              maxLatency, AutoExposureOptions{}.latencyFrames);
  EXPECT_LE(maxLatency, AutoExposureOptions{}.latencyFrames);

  // Brighter than full scale: clipped at 4095, as a sensor saturates.
  std::lock_guard l(log.mutex);
  double top = 0;
  cv::minMaxLoc(log.images.back(), nullptr, &top);
  EXPECT_LE(top, 4095.0);
}

TEST(AutoExposureDemo, OnTheDemoCameraItConvergesWithinAFewFramesAndNoFlamePixelSaturatesAfterwards) {
  LoopbackLock lock;
  auto opened = openSource("fake:aedemo");
  ASSERT_TRUE(opened.ok()) << opened.error();
  CaptureSource& source = **opened;
  auto options = autoExposureOptionsFor(source);
  ASSERT_TRUE(options.ok()) << options.error();
  EXPECT_DOUBLE_EQ(options->exposureUs.max, 25000.0);  // one frame period at 40 fps
  AutoExposureConsumer ae(*options);
  FrameLog log;
  Acquisition acq(source);
  ae.start(source);
  acq.addConsumer(ae);
  acq.addConsumer(log);
  ASSERT_TRUE(acq.start().ok());
  auto settled = ae.runUntil(
      source, [](const AutoExposureReport& r) { return r.settled(); }, 60.0);
  ASSERT_TRUE(settled.ok()) << settled.error();
  ASSERT_EQ(settled->state, AutoExposureState::Converged) << toString(settled->state);
  uint64_t convergedAt = 0;
  {
    std::lock_guard l(log.mutex);
    convergedAt = log.count;
  }
  // Hold for 120 frames more (3 s): no change, no saturated flame pixel.
  auto held = ae.runUntil(
      source, [&](const AutoExposureReport& r) { return r.framesSeen >= settled->framesSeen + 120; }, 60.0);
  ASSERT_TRUE(held.ok()) << held.error();
  acq.stop();
  std::printf(
      "demo camera: converged after %llu frames (%llu changes) at %.0f us, %.1f dB, peak %.3f of full scale; then "
      "%llu changes in %llu frames\n",
      static_cast<unsigned long long>(settled->framesNeeded), static_cast<unsigned long long>(settled->changes),
      settled->setting.exposureUs, settled->setting.gainDb, settled->peak,
      static_cast<unsigned long long>(held->changes - settled->changes),
      static_cast<unsigned long long>(held->framesSeen - settled->framesSeen));
  EXPECT_LE(settled->framesNeeded, 40u);
  EXPECT_NEAR(settled->peak, 0.85, 0.85 * 0.05);
  EXPECT_GT(source.info().exposureUs, DemoCamera::kDefaultExposureUs * 1.5);
  EXPECT_EQ(held->changes, settled->changes);
  EXPECT_EQ(held->saturatedFrames, settled->saturatedFrames);
  std::lock_guard l(log.mutex);
  // Frames in flight at convergence aside, none shows a saturated pixel (hot ones aside).
  const uint64_t from = convergedAt + 4;
  EXPECT_EQ(std::count(log.saturated.begin() + static_cast<std::ptrdiff_t>(from), log.saturated.end(), true), 0);
}

TEST(AutoExposureDemo,
     AReplayedRecordingWhoseBrightnessStepsIsConvergedOnAgainAndOnlyTheFramesOfEachBrighteningSaturate) {
  LoopbackLock lock;
  const std::string dir = scratchDir();
  const std::string stepped = writeSteppedRecording(dir);
  ASSERT_FALSE(stepped.empty());
  auto opened = openSource("fake:aestep?recording=" + stepped);
  ASSERT_TRUE(opened.ok()) << opened.error();
  CaptureSource& source = **opened;
  auto options = autoExposureOptionsFor(source);
  ASSERT_TRUE(options.ok()) << options.error();
  AutoExposureConsumer ae(*options);
  Acquisition acq(source);
  ae.start(source);
  acq.addConsumer(ae);
  ASSERT_TRUE(acq.start().ok());
  // The demo loops the recording: the brightness doubles at frame 100 and halves at 200, 300, …
  // Follow it through two steps up and the step down between them.
  std::vector<AutoExposureReport> settledAt;
  uint64_t lastChanges = ~0ull;
  auto r = ae.runUntil(
      source,
      [&](const AutoExposureReport& rep) {
        if (rep.state == AutoExposureState::Converged && rep.changes != lastChanges) {
          lastChanges = rep.changes;
          settledAt.push_back(rep);
        }
        return rep.framesSeen >= 460;
      },
      90.0);
  ASSERT_TRUE(r.ok()) << r.error();
  acq.stop();
  for (const AutoExposureReport& s : settledAt)
    std::printf("stepped replay: converged after %llu frames at %.0f us, %.1f dB, peak %.3f (frame %llu)\n",
                static_cast<unsigned long long>(s.framesNeeded), s.setting.exposureUs, s.setting.gainDb, s.peak,
                static_cast<unsigned long long>(s.framesSeen));
  std::printf(
      "stepped replay: %llu frames with a saturated flame pixel in %llu (each brightening saturates "
      "until it is seen)\n",
      static_cast<unsigned long long>(r->saturatedFrames), static_cast<unsigned long long>(r->framesSeen));
  ASSERT_GE(settledAt.size(), 3u) << "converged " << settledAt.size() << " times";
  // The dim half needs gain on top of the longest exposure; the bright half none.
  bool sawGain = false, sawNoGain = false;
  for (const AutoExposureReport& s : settledAt) {
    EXPECT_NEAR(s.peak, 0.85, 0.85 * 0.12);
    EXPECT_LE(s.framesNeeded, 60u);
    (s.setting.gainDb > 0 ? sawGain : sawNoGain) = true;
  }
  EXPECT_TRUE(sawGain);
  EXPECT_TRUE(sawNoGain);
  // Only the frames around each brightening (seen, then in flight) saturate.
  EXPECT_LE(r->saturatedFrames, 3u * (options->latencyFrames + 3u));
}

TEST(AutoExposureDemo, FlamectlRecordSettlesFirstThenRecordsEveryFrameAtTheSettingFoundAndNotesIt) {
  LoopbackLock lock;
  const std::string dir = scratchDir();
  const std::string out = dir + "/ae.flrec";
  auto r = flame::test::runFlamectl(
      {"record", "--source", "fake:aecli", "--auto-exposure", "--frames", "40", "--out", out, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& ae = j["auto_exposure"];
  std::printf("flamectl record --auto-exposure: %s after %d frames at %.0f us, %.1f dB\n",
              ae["state"].get<std::string>().c_str(), ae["frames_needed"].get<int>(), ae["exposure_us"].get<double>(),
              ae["gain_db"].get<double>());
  EXPECT_EQ(ae["state"], "converged");
  EXPECT_LE(ae["frames_needed"].get<int>(), 40);
  EXPECT_EQ(j["written"], 40);
  const auto info = nlohmann::json::parse(flame::test::readFile(out + "/recording.json"));
  EXPECT_EQ(info["auto_exposure"]["exposure_us"], ae["exposure_us"]);
  EXPECT_EQ(info["auto_exposure"]["state"], "converged");
  EXPECT_DOUBLE_EQ(info["auto_exposure"]["target"].get<double>(), 0.85);
  auto reader = RecordingReader::open(out);
  ASSERT_TRUE(reader.ok()) << reader.error();
  ASSERT_EQ((*reader)->size(), 40u);
  int saturated = 0;
  for (std::size_t k = 0; k < 40; ++k) {
    Frame page;
    ASSERT_TRUE((*reader)->read(k, page).ok());
    EXPECT_DOUBLE_EQ(page.info.exposureUs, ae["exposure_us"].get<double>()) << "page " << k;
    EXPECT_DOUBLE_EQ(page.info.gainDb, ae["gain_db"].get<double>()) << "page " << k;
    if (AutoExposure::measure(page, {}, 1).saturated > 0) ++saturated;
  }
  EXPECT_EQ(saturated, 0);
  // The text form says the same in one line.
  auto text = flame::test::runFlamectl({"record", "--source", "fake:aecli", "--auto-exposure", "--ae-target", "0.5",
                                        "--frames", "5", "--out", dir + "/half.flrec"});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("auto exposure: converged after"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("target 0.5"), std::string::npos) << text.out;
}

TEST(AutoExposureDemo, FlamectlRecordRefusesADarkOfAnotherSizeAndAnUnsettledExposureRecordingNothing) {
  LoopbackLock lock;
  const std::string dir = scratchDir();
  auto dark =
      flame::test::runFlamectl({"dark", "--source", "replay:" + flame::test::sourceDir() + "/fixtures/data/dark.flrec",
                                "--frames", "32", "--out", dir + "/d.fldark"});
  ASSERT_EQ(dark.exitCode, 0) << dark.err;
  auto r = flame::test::runFlamectl({"record", "--source", "fake:aecli", "--auto-exposure", "--dark", dir + "/d.fldark",
                                     "--roi", "0,0,64,64", "--frames", "5", "--out", dir + "/x.flrec"});
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("--dark: its hot-pixel map is 128x128, fake:aecli sends 64x64 frames"), std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.flrec"));

  r = flame::test::runFlamectl({"record", "--source", "fake:aecli", "--auto-exposure", "--ae-max-frames", "3",
                                "--frames", "5", "--out", dir + "/x.flrec"});
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("did not settle within 3 frames"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing was recorded"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.flrec"));

  // A dark of the same size: its hot pixels are ignored, and it converges.
  r = flame::test::runFlamectl({"record", "--source", "fake:aecli", "--auto-exposure", "--dark", dir + "/d.fldark",
                                "--frames", "5", "--out", dir + "/m.flrec", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["auto_exposure"]["state"], "converged");
}

// arv-fake-gv-camera-0.8 has an exposure (ExposureTimeAbs) and no gain feature, and its diagonal
// ramp does follow exposure, but as 1 + log10(E / 10 ms) (Aravis's arv_fake_camera_diagonal_ramp),
// not in proportion as a sensor does. The controller, which assumes proportion, still converges
// on it within its ±5 % (measured: 7819 µs, peak 0.890 of 0.85, in 2 steps); the test holds it to
// that, and checks on the recorded pages that the brightness is the logarithmic law's, not the
// linear one's.
TEST(AutoExposureDemo, FlamectlRecordOnTheExternalFakeConvergesAlthoughItsImageFollowsExposureLogarithmically) {
  if (!flame::test::haveProgram(flame::test::kFakeTool)) GTEST_SKIP() << flame::test::kFakeTool << " not installed";
  LoopbackLock lock;
  flame::test::ExternalFake fake(0);
  ASSERT_EQ(fake.waitUntilUp(), "");
  const std::string dir = scratchDir();
  auto peakOf = [](const std::string& out, double* exposureUs) {
    auto reader = RecordingReader::open(out);
    EXPECT_TRUE(reader.ok()) << reader.error();
    if (!reader.ok()) return 0.0;
    double peak = 0.0;
    for (std::size_t k = 0; k < (*reader)->size(); ++k) {
      Frame page;
      EXPECT_TRUE((*reader)->read(k, page).ok());
      peak = std::max(peak, AutoExposure::measure(page, {}, 1).peak);
      *exposureUs = page.info.exposureUs;
    }
    return peak;
  };
  // At 10 ms, the fake's own default: the ramp at scale 1.
  const std::string plain = dir + "/plain.flrec";
  auto r0 = flame::test::runFlamectl(
      {"record", "--source", "aravis:127.0.0.1", "--exposure-us", "10000", "--frames", "5", "--out", plain});
  ASSERT_EQ(r0.exitCode, 0) << r0.err;
  double e0 = 0.0;
  const double p0 = peakOf(plain, &e0);
  EXPECT_DOUBLE_EQ(e0, 10000.0);

  const std::string out = dir + "/ae.flrec";
  auto r = flame::test::runFlamectl(
      {"record", "--source", "aravis:127.0.0.1", "--auto-exposure", "--frames", "5", "--out", out, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto ae = nlohmann::json::parse(r.out)["auto_exposure"];
  const double e1 = ae["exposure_us"].get<double>();
  std::printf("external fake: auto exposure %s after %d frames at %.0f us, %.1f dB, peak %.3f (target 0.85)\n",
              ae["state"].get<std::string>().c_str(), ae["frames_needed"].get<int>(), e1, ae["gain_db"].get<double>(),
              ae["peak"].get<double>());
  EXPECT_EQ(ae["state"], "converged");
  EXPECT_NEAR(ae["peak"].get<double>(), 0.85, 0.85 * 0.05);
  EXPECT_EQ(ae["gain_db"], 0.0) << "the external fake has no gain to set";
  EXPECT_LT(e1, 10000.0) << "its ramp at 10 ms is nearly full scale: the exposure must come down";
  double recorded = 0.0;
  const double p1 = peakOf(out, &recorded);
  EXPECT_DOUBLE_EQ(recorded, e1) << "the recording does not hold the setting found";
  const double logLaw = 1.0 + std::log10(e1 / 10000.0), linearLaw = e1 / 10000.0;
  std::printf("external fake: peak %.3f at 10 ms, %.3f at %.0f us: ratio %.3f (log law %.3f, linear %.3f)\n", p0, p1,
              e1, p1 / p0, logLaw, linearLaw);
  EXPECT_NEAR(p1 / p0, logLaw, 0.03);
  EXPECT_GT(std::abs(p1 / p0 - linearLaw), 0.05) << "the fake's image followed exposure in proportion after all";
}
