// AutoExposure: the controller against a simulated camera (the bundled flame, scaled by exposure and gain, with
// latency).
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "capture/AutoExposure.h"
#include "capture/FrameSequence.h"
#include "support/TestSupport.h"

using namespace flame::capture;

namespace {

constexpr double kReferenceUs = 10000.0;  // the exposure the bundled flame was filmed at, as on the demo camera
constexpr int kFull = 4095;

// The bundled flame's frames, made brighter or darker by exposure × 10^(gain/20) and clipped at
// full scale, as a sensor does; a setting shows in the frames `latency` frames after it is applied.
class SimulatedCamera {
 public:
  explicit SimulatedCamera(int latency = 2) : latency_(latency) {
    auto seq = FrameSequence::open(flame::test::sourceDir() + "/fixtures/data/steady.flrec");
    if (!seq) {
      ADD_FAILURE() << seq.error();
      return;
    }
    for (std::size_t i = 0; i < (*seq)->size(); ++i) {
      Frame f;
      if (!(*seq)->read(i, f).ok()) break;
      base_.push_back(f.image.clone());
    }
  }
  bool ok() const { return !base_.empty(); }
  std::function<double(uint64_t)> flicker = [](uint64_t) { return 1.0; };
  std::vector<cv::Point> hotPixels;  // always full scale, whatever the exposure

  // Frame number `seq` (1, 2, …).
  Frame frame(uint64_t seq) {
    while (!changes_.empty() && changes_.front().first < seq) {
      shown_ = changes_.front().second;
      changes_.pop_front();
    }
    Frame f;
    const double scale = shown_.brightness() / kReferenceUs * flicker(seq);
    base_[(seq - 1) % base_.size()].convertTo(f.image, CV_16U, scale);
    cv::min(f.image, kFull, f.image);
    for (const cv::Point& p : hotPixels) f.image.at<uint16_t>(p) = kFull;
    f.info.bitDepth = 12;
    f.info.exposureUs = set_.exposureUs;
    f.info.gainDb = set_.gainDb;
    return f;
  }
  // Applied after frame `seq` was delivered: frames seq+latency+1 on show it. The gain is whole dB,
  // as on the demo camera.
  ExposureSetting apply(ExposureSetting s, uint64_t seq) {
    s.gainDb = std::round(s.gainDb);
    set_ = s;
    changes_.emplace_back(seq + static_cast<uint64_t>(latency_), s);
    return s;
  }
  ExposureSetting setting() const { return set_; }

 private:
  int latency_;
  std::vector<cv::Mat> base_;
  ExposureSetting set_{kReferenceUs, 0.0};
  ExposureSetting shown_{kReferenceUs, 0.0};
  std::deque<std::pair<uint64_t, ExposureSetting>> changes_;
};

AutoExposureOptions simOptions() {
  AutoExposureOptions o;
  o.exposureUs = {10.0, 25000.0};  // at most one frame period at 40 fps
  o.gainDb = {0.0, 10.0};
  return o;
}

struct ControlRun {
  AutoExposureReport atConvergence;  // the report when it first settled (state Converging if never)
  uint64_t convergedAt = 0;          // frame number (0: never)
  uint64_t saturatedAfter = 0;       // frames with a saturated flame pixel after convergence
  uint64_t changesAfter = 0;         // setting changes after convergence
};

// Runs the controller for `frames` frames on the camera.
ControlRun runController(AutoExposure& ae, SimulatedCamera& cam, uint64_t frames, const cv::Mat& truthMask = {}) {
  ControlRun r;
  ae.start(cam.setting(), 0);
  for (uint64_t seq = 1; seq <= frames; ++seq) {
    const Frame f = cam.frame(seq);
    if (r.convergedAt != 0 && AutoExposure::measure(f, truthMask, 1).saturated > 0) ++r.saturatedAfter;
    if (auto next = ae.feed(f, seq)) ae.applied(cam.apply(*next, seq), seq);
    if (r.convergedAt == 0 && ae.report().state == AutoExposureState::Converged) {
      r.convergedAt = seq;
      r.atConvergence = ae.report();
    }
  }
  if (r.convergedAt != 0) r.changesAfter = ae.report().changes - r.atConvergence.changes;
  return r;
}

}  // namespace

TEST(AutoExposure, ItPutsTheSteadyFlamesPeakAtTheTargetWithinAFewFramesAndHoldsThere) {
  SimulatedCamera cam;
  ASSERT_TRUE(cam.ok());
  AutoExposure ae(simOptions());
  const ControlRun r = runController(ae, cam, 200);
  ASSERT_NE(r.convergedAt, 0u) << "never converged; state " << toString(ae.report().state);
  std::printf("steady flame: converged after %llu frames (%llu changes) at %.0f us, %.1f dB, peak %.3f of full scale\n",
              static_cast<unsigned long long>(r.atConvergence.framesNeeded),
              static_cast<unsigned long long>(r.atConvergence.changes), r.atConvergence.setting.exposureUs,
              r.atConvergence.setting.gainDb, r.atConvergence.peak);
  EXPECT_LE(r.atConvergence.framesNeeded, 30u);
  EXPECT_NEAR(r.atConvergence.peak, 0.85, 0.85 * 0.05);
  EXPECT_GT(r.atConvergence.setting.exposureUs, kReferenceUs * 1.5);  // the bundled flame sits at ~0.39
  EXPECT_EQ(r.saturatedAfter, 0u);
  EXPECT_EQ(r.changesAfter, 0u);
  EXPECT_EQ(ae.report().state, AutoExposureState::Converged);
}

TEST(AutoExposure, ASaturatedFlameIsBroughtDownUntilNoFlamePixelSaturates) {
  SimulatedCamera cam;
  ASSERT_TRUE(cam.ok());
  cam.apply({25000.0, 10.0}, 0);  // ~8x too bright: the core is clipped
  AutoExposure ae(simOptions());
  const ControlRun r = runController(ae, cam, 200);
  ASSERT_NE(r.convergedAt, 0u);
  std::printf("saturated start: converged after %llu frames at %.0f us, %.1f dB\n",
              static_cast<unsigned long long>(r.atConvergence.framesNeeded), r.atConvergence.setting.exposureUs,
              r.atConvergence.setting.gainDb);
  EXPECT_GT(r.atConvergence.saturatedFrames, 0u);
  EXPECT_EQ(r.atConvergence.setting.gainDb, 0.0);  // gain goes back to its minimum before exposure shortens
  EXPECT_EQ(r.saturatedAfter, 0u);
  EXPECT_LE(r.atConvergence.framesNeeded, 40u);
}

TEST(AutoExposure, ADarkFlameUsesTheLongestExposureThenGain) {
  SimulatedCamera cam;
  ASSERT_TRUE(cam.ok());
  cam.flicker = [](uint64_t) { return 0.4; };  // needs ~5.5x the reference: more than one frame period
  AutoExposure ae(simOptions());
  const ControlRun r = runController(ae, cam, 200);
  ASSERT_NE(r.convergedAt, 0u) << toString(ae.report().state);
  EXPECT_EQ(r.atConvergence.setting.exposureUs, 25000.0);
  EXPECT_GT(r.atConvergence.setting.gainDb, 5.0);
  EXPECT_EQ(r.saturatedAfter, 0u);
}

TEST(AutoExposure, ItHoldsStillOnAFlickeringFlameWhereAMeanBasedAutoExposureHuntsAndSaturates) {
  // ±25 % flicker in brightness, faster than the window.
  auto flicker = [](uint64_t seq) { return 1.0 + 0.25 * std::sin(static_cast<double>(seq) * 2.0 * M_PI / 7.0); };
  SimulatedCamera cam;
  ASSERT_TRUE(cam.ok());
  cam.flicker = flicker;
  AutoExposure ae(simOptions());
  const ControlRun flame = runController(ae, cam, 400);
  ASSERT_NE(flame.convergedAt, 0u);

  // A plain mean-based auto-exposure: every frame, exposure (then gain) scaled so that the frame's
  // mean sits at 18 % grey — what a camera's own auto-exposure does.
  SimulatedCamera plain;
  plain.flicker = flicker;
  AutoExposureOptions o = simOptions();
  uint64_t plainChanges = 0, plainSaturated = 0;
  for (uint64_t seq = 1; seq <= 400; ++seq) {
    const Frame f = plain.frame(seq);
    if (seq > 50 && AutoExposure::measure(f, {}, 1).saturated > 0) ++plainSaturated;
    const double mean = cv::mean(f.image)[0];
    const double factor = mean > 0 ? 0.18 * kFull / mean : 8.0;
    const ExposureSetting before = plain.setting();
    const ExposureSetting next = AutoExposure::allocate(before.brightness() * factor, o.exposureUs, o.gainDb, 0.0);
    const ExposureSetting got = plain.apply(next, seq);
    if (seq > 50 && (got.exposureUs != before.exposureUs || got.gainDb != before.gainDb)) ++plainChanges;
  }
  std::printf(
      "flickering flame, 400 frames: flame auto-exposure converged after %llu frames, then %llu changes and %llu "
      "saturated frames; mean-based auto-exposure after frame 50: %llu changes, %llu saturated frames\n",
      static_cast<unsigned long long>(flame.atConvergence.framesNeeded),
      static_cast<unsigned long long>(flame.changesAfter), static_cast<unsigned long long>(flame.saturatedAfter),
      static_cast<unsigned long long>(plainChanges), static_cast<unsigned long long>(plainSaturated));
  EXPECT_LE(flame.atConvergence.framesNeeded, 30u);
  EXPECT_EQ(flame.changesAfter, 0u);
  EXPECT_EQ(flame.saturatedAfter, 0u);
  EXPECT_GT(plainSaturated, 100u);
  EXPECT_GT(plainChanges, 50u);
}

TEST(AutoExposure, HotPixelsAreIgnoredAloneOrThroughTheDarksMask) {
  SimulatedCamera cam;
  ASSERT_TRUE(cam.ok());
  // Isolated hot pixels (no mask lists them) and a 2x2 cluster that only the mask can tell apart.
  cam.hotPixels = {{3, 3}, {100, 5}, {60, 120}, {10, 10}, {11, 10}, {10, 11}, {11, 11}};
  cv::Mat mask = cv::Mat::zeros(128, 128, CV_8UC1);
  for (const cv::Point& p : cam.hotPixels) mask.at<uint8_t>(p) = 255;

  AutoExposure masked(simOptions());
  masked.setHotPixelMask(mask);
  const ControlRun r = runController(masked, cam, 200, mask);
  ASSERT_NE(r.convergedAt, 0u) << toString(masked.report().state);
  EXPECT_NEAR(r.atConvergence.peak, 0.85, 0.85 * 0.05);
  EXPECT_EQ(r.saturatedAfter, 0u);

  // Without the mask the cluster reads as a saturated flame: it is driven to the shortest exposure.
  SimulatedCamera cam2;
  cam2.hotPixels = cam.hotPixels;
  AutoExposure unmasked(simOptions());
  runController(unmasked, cam2, 200, mask);
  EXPECT_EQ(unmasked.report().state, AutoExposureState::AtLimit);
  EXPECT_EQ(unmasked.report().setting.exposureUs, 10.0);

  // The isolated ones alone, without a mask, do not move it.
  SimulatedCamera cam3;
  cam3.hotPixels = {{3, 3}, {100, 5}, {60, 120}};
  AutoExposure alone(simOptions());
  const ControlRun r3 = runController(alone, cam3, 200, mask);
  ASSERT_NE(r3.convergedAt, 0u);
  EXPECT_NEAR(r3.atConvergence.peak, 0.85, 0.85 * 0.05);
}

TEST(AutoExposure, AMaskOfAnotherSizeFailsNamingBothSizes) {
  SimulatedCamera cam;
  ASSERT_TRUE(cam.ok());
  AutoExposure ae(simOptions());
  ae.setHotPixelMask(cv::Mat::zeros(64, 64, CV_8UC1));
  ae.start(cam.setting(), 0);
  EXPECT_FALSE(ae.feed(cam.frame(1), 1).has_value());
  EXPECT_EQ(ae.report().state, AutoExposureState::Failed);
  EXPECT_NE(ae.report().error.find("64x64"), std::string::npos) << ae.report().error;
  EXPECT_NE(ae.report().error.find("128x128"), std::string::npos) << ae.report().error;
}

TEST(AutoExposure, ExposureRisesBeforeGainAndGainFallsBeforeExposure) {
  const Range e{10.0, 25000.0}, g{0.0, 12.0};
  ExposureSetting s = AutoExposure::allocate(20000.0, e, g, 0.0);
  EXPECT_DOUBLE_EQ(s.exposureUs, 20000.0);
  EXPECT_DOUBLE_EQ(s.gainDb, 0.0);
  s = AutoExposure::allocate(50000.0, e, g, 0.0);
  EXPECT_DOUBLE_EQ(s.exposureUs, 25000.0);
  EXPECT_NEAR(s.gainDb, 20.0 * std::log10(2.0), 1e-9);
  s = AutoExposure::allocate(1e9, e, g, 0.0);  // beyond both: both at their maximum
  EXPECT_DOUBLE_EQ(s.gainDb, 12.0);
  s = AutoExposure::allocate(1.0, e, g, 6.0);  // darker than the shortest exposure: gain at its minimum
  EXPECT_DOUBLE_EQ(s.exposureUs, 10.0);
  EXPECT_DOUBLE_EQ(s.gainDb, 0.0);
  s = AutoExposure::allocate(50000.0, e, Range{}, 3.0);  // no gain control: the gain stays
  EXPECT_DOUBLE_EQ(s.exposureUs, 25000.0);
  EXPECT_DOUBLE_EQ(s.gainDb, 3.0);
}

TEST(AutoExposure, BadOptionsAreRefusedNamingTheField) {
  AutoExposureOptions o = simOptions();
  EXPECT_TRUE(o.check().ok());
  for (double t : {0.0, 1.0, 1.5, -0.2, std::nan("")}) {
    o.target = t;
    flame::Status st = o.check();
    ASSERT_FALSE(st.ok()) << t;
    EXPECT_EQ(st.error().rfind("target:", 0), 0u) << st.error();
  }
  o = simOptions();
  o.exposureUs = {};
  ASSERT_FALSE(o.check().ok());
  EXPECT_NE(o.check().error().find("exposure"), std::string::npos);
  o = simOptions();
  o.window = 0;
  EXPECT_FALSE(o.check().ok());
}
