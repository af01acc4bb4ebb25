// Tests of FrameAnalyzer and the verdicts on synthetic flames: plumes, specks, clipping, edges, darks.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "SyntheticFlames.h"
#include "core/curation/FrameAnalyzer.h"
#include "core/curation/Verdict.h"

namespace flame::curation {
namespace {

using test::Blob;
using test::Scene;

FrameAnalysis analyzeScene(const Scene& s, const CurationOptions& options = {}, uint32_t seed = 1) {
  auto analyzer = FrameAnalyzer::create(options, AnalysisRegion::whole(s.width, s.height));
  EXPECT_TRUE(analyzer.ok()) << analyzer.error();
  auto frame = test::renderScene(s, seed);
  auto result = analyzer->analyze(frame);
  EXPECT_TRUE(result.ok()) << result.error();
  return *result;
}

TEST(FrameAnalyzer, OneFlameIsAccepted) {
  Scene s = test::oneFlame();
  FrameAnalysis a = analyzeScene(s);
  EXPECT_TRUE(a.flamePresent);
  EXPECT_EQ(a.plumes, 1);
  EXPECT_FALSE(a.touchesEdge);
  EXPECT_EQ(a.saturatedPixels, 0);
  EXPECT_NEAR(a.background, 100.0, 1.0);
  EXPECT_NEAR(a.noise, 3.0 / 2, 0.4);  // noise of a 2×2 block mean
  EXPECT_NEAR(a.peak, 2000.0, 150.0);
  EXPECT_TRUE(a.boundingBox.contains(cv::Point(100, 110)));
  EXPECT_GT(a.light, 0.8 * 2 * M_PI * 10 * 24 * 2000);  // most of the gaussian's integral
  EXPECT_TRUE(judge(a, {}, {}).accepted());
}

TEST(FrameAnalyzer, TwoDisjointPlumesAreRejected) {
  Scene s = test::twoPlumes();
  FrameAnalysis a = analyzeScene(s);
  EXPECT_EQ(a.plumes, 2);
  Verdict v = judge(a, {}, {});
  EXPECT_FALSE(v.accepted());
  EXPECT_TRUE(v.has(Reason::MultiplePlumes));
  EXPECT_EQ(v.reasons.size(), 1u);
}

TEST(FrameAnalyzer, FaintFragmentBelowTheShareIsNoPlume) {
  Scene s = test::oneFlame();
  // A detached flamelet holding well under 2 % of the light.
  s.blobs.push_back({160, 40, 3, 4, 400});
  FrameAnalysis a = analyzeScene(s);
  EXPECT_GE(a.components, 2);
  EXPECT_EQ(a.plumes, 1);
  CurationOptions strict;
  strict.plumeLightFraction = 0.001;
  EXPECT_EQ(analyzeScene(s, strict).plumes, 2);
}

// A line of small blobs from a to b whose sum peaks at about `level` DN: a bridge.
void addLine(Scene& s, cv::Point2d a, cv::Point2d b, double level, double sigma = 1.5) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  const int n = static_cast<int>(length / sigma) + 1;
  // Blobs σ apart sum to about 2.5 times one blob's peak.
  for (int k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    s.blobs.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), sigma, sigma, level / 2.5});
  }
}

// The case: a 2,000 DN flamelet above a 1,400 DN flame, joined by a bridge of about 80 DN,
// which the 2 %-of-peak threshold (40 DN) keeps: one component, but the saddle between the two
// maxima lies at 6 % of the smaller peak.
Scene bridgedFlamelet(double bridge) {
  Scene s;
  s.blobs.push_back({100, 140, 10, 24, 1400});
  s.blobs.push_back({100, 45, 7, 9, 2000});
  addLine(s, {100, 112}, {100, 60}, bridge, 1.0);  // a thread of σ 1 px, as in the smoke fixture
  return s;
}

CurationOptions bySaddle() {
  CurationOptions o;
  o.saddleFraction = 0.15;
  return o;
}

TEST(FrameAnalyzer, FlameletJoinedByADimBridgeIsASecondPlumeBySaddle) {
  const Scene s = bridgedFlamelet(80);
  const FrameAnalysis merged = analyzeScene(s);  // the default: components of the threshold alone
  EXPECT_EQ(merged.plumes, 1) << "the bridge should pass the threshold, or this case shows nothing";
  EXPECT_EQ(merged.splitSaddle, 0.0);
  const FrameAnalysis a = analyzeScene(s, bySaddle());
  EXPECT_EQ(a.plumes, 2) << "components " << a.components << ", split at " << a.splitSaddle;
  EXPECT_GT(a.splitSaddle, 0.0);
  EXPECT_LT(a.splitSaddle, 0.15);
  EXPECT_TRUE(judge(a, {}, bySaddle()).has(Reason::MultiplePlumes));
}

TEST(FrameAnalyzer, ABrightNeckDoesNotSplitTheFlameBySaddle) {
  // The same two maxima joined at 60 % of the smaller peak: one flame with a waist.
  const FrameAnalysis a = analyzeScene(bridgedFlamelet(850), bySaddle());
  EXPECT_EQ(a.plumes, 1);
  EXPECT_TRUE(judge(a, {}, bySaddle()).accepted());
}

CurationOptions bySmoke() {
  CurationOptions o;
  o.smokePeakFraction = 0.35;
  return o;
}

// A smoke streak beside the flame: a line at 15 % of the flame's peak, 80 px long, detached from
// it and holding more than the 5 % of the light a plume needs. Without the smoke rule it is a
// second plume; with it, a smoke streak, and the frame is rejected as smoke, not as two plumes.
TEST(FrameAnalyzer, ADimDrawnOutStreakIsSmokeNotAPlume) {
  Scene s = test::oneFlame();
  addLine(s, {150, 100}, {160, 20}, 300, 3.0);
  const FrameAnalysis plain = analyzeScene(s);
  EXPECT_EQ(plain.plumes, 2) << "the streak should hold a plume's light, or this case shows nothing";
  EXPECT_EQ(plain.smokeStreaks, 0);
  const FrameAnalysis a = analyzeScene(s, bySmoke());
  EXPECT_EQ(a.plumes, 1);
  EXPECT_EQ(a.smokeStreaks, 1);
  EXPECT_TRUE(a.boundingBox.contains(cv::Point(100, 110)));
  EXPECT_FALSE(a.boundingBox.contains(cv::Point(158, 30))) << "the flame's box leaves the smoke out";
  const Verdict v = judge(a, {}, bySmoke());
  EXPECT_TRUE(v.has(Reason::Smoke));
  EXPECT_FALSE(v.has(Reason::MultiplePlumes));
  CurationOptions keep = bySmoke();
  keep.rejectSmoke = false;
  EXPECT_TRUE(judge(a, {}, keep).accepted());
}

// Neither a bright detached flamelet (it burns as bright as the flame) nor a dim round blob (not
// drawn out) is smoke: both stay plumes.
TEST(FrameAnalyzer, ABrightFlameletAndADimRoundBlobAreNotSmoke) {
  Scene bright = test::oneFlame();
  bright.blobs.push_back({160, 40, 3, 15, 1900});  // as drawn out as a streak, but as bright as the flame
  const FrameAnalysis a = analyzeScene(bright, bySmoke());
  EXPECT_EQ(a.plumes, 2);
  EXPECT_EQ(a.smokeStreaks, 0);
  Scene round = test::oneFlame();
  round.blobs.push_back({165, 40, 8, 8, 500});  // a quarter of the peak, round
  const FrameAnalysis b = analyzeScene(round, bySmoke());
  EXPECT_EQ(b.plumes, 2);
  EXPECT_EQ(b.smokeStreaks, 0);
}

TEST(FrameAnalyzer, HotPixelsAndNoiseAreNoFlame) {
  Scene s;
  for (int i = 0; i < 40; ++i) s.hotPixels.push_back({(i * 37) % 200, (i * 53) % 200});
  FrameAnalysis a = analyzeScene(s);
  EXPECT_FALSE(a.flamePresent);
  EXPECT_EQ(a.plumes, 0);
  Verdict v = judge(a, {}, {});
  ASSERT_EQ(v.reasons.size(), 1u);
  EXPECT_EQ(v.reasons[0], Reason::NoFlame);
  // With a flame, hot pixels do not make plumes.
  s.blobs = test::oneFlame().blobs;
  EXPECT_EQ(analyzeScene(s).plumes, 1);
}

TEST(FrameAnalyzer, ClippedFlameIsSaturated) {
  Scene s = test::oneFlame();
  s.blobs[0].amplitude = 8000;  // far beyond 4095
  FrameAnalysis a = analyzeScene(s);
  EXPECT_GT(a.saturatedPixels, 100);
  EXPECT_GT(a.saturatedFraction, 0.05);
  Verdict v = judge(a, {}, {});
  EXPECT_TRUE(v.has(Reason::Saturated));
  CurationOptions lenient;
  lenient.maxSaturatedFraction = 1.0;
  EXPECT_TRUE(judge(a, {}, lenient).accepted());
}

TEST(FrameAnalyzer, FlameTouchingTheEdgeIsCutOff) {
  Scene s = test::oneFlame();
  s.blobs[0].cy = 15;  // reaches the top row
  FrameAnalysis a = analyzeScene(s);
  EXPECT_TRUE(a.touchesEdge);
  EXPECT_TRUE(judge(a, {}, {}).has(Reason::CutOff));
  CurationOptions keep;
  keep.rejectCutOff = false;
  EXPECT_TRUE(judge(a, {}, keep).accepted());
}

TEST(FrameAnalyzer, FlameBaseMayRestOnTheBottomEdge) {
  Scene s = test::oneFlame();
  s.blobs[0].cy = 185;  // reaches the bottom row, as a flame on a nozzle at the frame's edge does
  FrameAnalysis a = analyzeScene(s);
  EXPECT_FALSE(a.touchesEdge);
  EXPECT_TRUE(judge(a, {}, {}).accepted());
  CurationOptions strict;
  strict.baseAtBottom = false;
  EXPECT_TRUE(analyzeScene(s, strict).touchesEdge);
}

TEST(FrameAnalyzer, RoiEdgeCountsAsTheEdge) {
  Scene s = test::oneFlame();
  auto frame = test::renderScene(s, 3);
  // An ROI whose top crosses the flame: cut off there, although the frame's edge is far away.
  auto cut = AnalysisRegion::fromRoi({40, 100, 120, 90}, 200, 200);
  ASSERT_TRUE(cut.ok()) << cut.error();
  auto analyzer = FrameAnalyzer::create({}, *cut);
  ASSERT_TRUE(analyzer.ok());
  auto a = analyzer->analyze(frame);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->touchesEdge);
  EXPECT_GE(a->boundingBox.y, 100);
  // A generous ROI: the same flame is whole.
  auto whole = AnalysisRegion::fromRoi({20, 10, 160, 185}, 200, 200);
  auto analyzer2 = FrameAnalyzer::create({}, *whole);
  auto b = analyzer2->analyze(frame);
  ASSERT_TRUE(b.ok());
  EXPECT_FALSE(b->touchesEdge);
  EXPECT_EQ(b->plumes, 1);
}

TEST(FrameAnalyzer, MaskLeavesOutAReflection) {
  Scene s = test::twoPlumes();
  auto frame = test::renderScene(s, 4);
  EXPECT_EQ(analyzeScene(s).plumes, 2);
  // Mask out the second plume (a "reflection") on the right with a non-rectangular region.
  cv::Mat mask(200, 200, CV_8UC1, cv::Scalar(255));
  cv::circle(mask, {144, 80}, 45, cv::Scalar(0), cv::FILLED);
  auto region = AnalysisRegion::fromMask(mask, 200, 200, "mask.png");
  ASSERT_TRUE(region.ok());
  EXPECT_FALSE(region->rectangular());
  auto analyzer = FrameAnalyzer::create({}, *region);
  ASSERT_TRUE(analyzer.ok());
  auto a = analyzer->analyze(frame);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->plumes, 1);
  EXPECT_FALSE(a->touchesEdge);
  EXPECT_LT(a->boundingBox.br().x, 100);
}

TEST(FrameAnalyzer, IncompleteFrameIsRejectedEvenWithAGoodFlame) {
  Scene s = test::oneFlame();
  FrameAnalysis a = analyzeScene(s);
  capture::FrameInfo info;
  info.status = capture::FrameStatus::Incomplete;
  Verdict v = judge(a, info, {});
  ASSERT_EQ(v.reasons.size(), 1u);
  EXPECT_EQ(v.reasons[0], Reason::Incomplete);
  info.status = capture::FrameStatus::Corrupt;
  EXPECT_TRUE(judge(a, info, {}).has(Reason::Incomplete));
}

TEST(FrameAnalyzer, DarkMapsRemoveFixedPatternThatWouldFakeAPlume) {
  // A strong fixed-pattern blotch in the offsets looks like a second plume without a dark.
  Scene s = test::oneFlame();
  s.offsets = cv::Mat(200, 200, CV_32F, cv::Scalar(0));
  cv::circle(s.offsets, {160, 60}, 15, cv::Scalar(900), cv::FILLED);
  EXPECT_EQ(analyzeScene(s).plumes, 2);
  cv::Mat level = s.offsets + s.bias;
  cv::Mat noise(200, 200, CV_32F, cv::Scalar(s.noise));
  auto analyzer = FrameAnalyzer::create({}, AnalysisRegion::whole(200, 200), noise, level);
  ASSERT_TRUE(analyzer.ok()) << analyzer.error();
  auto frame = test::renderScene(s, 5);
  auto a = analyzer->analyze(frame);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->plumes, 1);
  EXPECT_NEAR(a->noise, s.noise / 2, 1e-3);
  // The same through the signal path (a dark-subtracted float image, as DarkCorrector gives).
  cv::Mat signal;
  frame.image.convertTo(signal, CV_32F);
  signal -= level;
  auto analyzer2 = FrameAnalyzer::create({}, AnalysisRegion::whole(200, 200), noise);
  auto b = analyzer2->analyzeSignal(signal, frame.image, 12);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->plumes, 1);
  EXPECT_NEAR(b->light, a->light, 1e-3 * a->light);
}

TEST(FrameAnalyzer, SignalWithoutNoiseMapEstimatesNoise) {
  Scene s = test::twoPlumes();
  s.bias = 0.0;
  auto frame = test::renderScene(s, 6);
  cv::Mat signal;
  frame.image.convertTo(signal, CV_32F);
  auto analyzer = FrameAnalyzer::create({}, AnalysisRegion::whole(200, 200));
  auto a = analyzer->analyzeSignal(signal, {}, 12);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->plumes, 2);
  EXPECT_GT(a->noise, 0.0);
}

TEST(FrameAnalyzer, FullResolutionAgreesWithDownsampled) {
  CurationOptions full;
  full.downsample = 1;
  for (const Scene& s : {test::oneFlame(), test::twoPlumes()}) {
    FrameAnalysis a = analyzeScene(s), b = analyzeScene(s, full);
    EXPECT_EQ(a.plumes, b.plumes);
    EXPECT_NEAR(a.light, b.light, 0.03 * b.light);
    EXPECT_NEAR(a.area, b.area, 0.05 * b.area);
  }
}

TEST(FrameAnalyzer, SixteenBitFramesWork) {
  Scene s = test::twoPlumes();
  s.bitDepth = 16;
  s.bias = 1600;
  s.noise = 40;
  for (auto& b : s.blobs) b.amplitude *= 16;
  FrameAnalysis a = analyzeScene(s);
  EXPECT_EQ(a.plumes, 2);
  EXPECT_NEAR(a.background, 1600, 10);
}

TEST(FrameAnalyzer, WrongFramesAreErrors) {
  auto analyzer = FrameAnalyzer::create({}, AnalysisRegion::whole(200, 200));
  ASSERT_TRUE(analyzer.ok());
  capture::Frame small;
  small.info.frameId = 17;
  small.image = cv::Mat(100, 100, CV_16UC1, cv::Scalar(0));
  auto r = analyzer->analyze(small);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("frame 17"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("100x100"), std::string::npos) << r.error();
  auto bad = analyzer->analyzeSignal(cv::Mat(200, 200, CV_16UC1), {}, 12);
  EXPECT_FALSE(bad.ok());
}

TEST(FrameAnalyzer, BadMapsAreErrors) {
  auto region = AnalysisRegion::whole(200, 200);
  auto r = FrameAnalyzer::create({}, region, cv::Mat(10, 10, CV_32F, cv::Scalar(1)));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("noise map is 10x10"), std::string::npos) << r.error();
  auto r2 = FrameAnalyzer::create({}, region, {}, cv::Mat(200, 200, CV_32F, cv::Scalar(1)));
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.error().find("noise map"), std::string::npos) << r2.error();
  CurationOptions bad;
  bad.noiseK = -1;
  auto r3 = FrameAnalyzer::create(bad, region);
  ASSERT_FALSE(r3.ok());
  EXPECT_NE(r3.error().find("noise_k"), std::string::npos);
  auto tiny = AnalysisRegion::fromRoi({5, 5, 1, 1}, 200, 200);
  ASSERT_TRUE(tiny.ok());
  auto r4 = FrameAnalyzer::create({}, *tiny);
  ASSERT_FALSE(r4.ok());
  EXPECT_NE(r4.error().find("too small"), std::string::npos) << r4.error();
}

TEST(CurationOptions, CheckNamesTheField) {
  struct Case {
    void (*spoil)(CurationOptions&);
    const char* field;
  };
  const Case cases[] = {
      {[](CurationOptions& o) { o.noiseK = 0; }, "noise_k"},
      {[](CurationOptions& o) { o.peakFraction = 1.5; }, "peak_fraction"},
      {[](CurationOptions& o) { o.minNoise = 0; }, "min_noise"},
      {[](CurationOptions& o) { o.minComponentArea = 0; }, "min_component_area"},
      {[](CurationOptions& o) { o.minFlameArea = 2; }, "min_flame_area"},
      {[](CurationOptions& o) { o.plumeLightFraction = 0.7; }, "plume_light_fraction"},
      {[](CurationOptions& o) { o.downsample = 3; }, "downsample"},
      {[](CurationOptions& o) { o.maxSaturatedFraction = -0.1; }, "max_saturated_fraction"},
      {[](CurationOptions& o) { o.runLength = -5; }, "length"},
  };
  EXPECT_TRUE(CurationOptions{}.check().ok());
  for (const auto& c : cases) {
    CurationOptions o;
    c.spoil(o);
    Status st = o.check();
    ASSERT_FALSE(st.ok()) << c.field;
    EXPECT_NE(st.error().find(c.field), std::string::npos) << st.error();
  }
}

TEST(CurationOptions, JsonRoundTrip) {
  CurationOptions o;
  o.noiseK = 4.5;
  o.runLength = 50;
  o.rejectCutOff = false;
  auto back = CurationOptions::fromJson(o.toJson(), "x.json");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->noiseK, 4.5);
  EXPECT_EQ(back->runLength, 50);
  EXPECT_FALSE(back->rejectCutOff);
}

TEST(Reason, NamesRoundTrip) {
  for (Reason r : kAllReasons) EXPECT_EQ(parseReason(toString(r)), r);
  EXPECT_FALSE(parseReason("blurry").has_value());
}

}  // namespace
}  // namespace flame::curation
