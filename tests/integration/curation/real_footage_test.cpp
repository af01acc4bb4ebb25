// Curation and fitting on the real-footage fixtures (8-bit clipped cores, a lit jar, bridged flamelets, no darks).
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "core/curation/Curator.h"
#include "core/model/FitSession.h"
#include "fixtures/generator/FixtureWriter.h"
#include "support/TestSupport.h"

namespace flame::curation {
namespace {

using nlohmann::json;

// Writes a fixture of `kind` (its own defaults: camera, clipping) and returns its path.
std::string writeKind(fixtures::Kind kind, int frames, uint64_t seed, int size = 128) {
  fixtures::FixtureOptions fo = fixtures::FixtureOptions::forKind(kind);
  fo.width = size;
  fo.height = size;
  fo.frames = frames;
  fo.seed = seed;
  const std::string path =
      test::scratchDir() + "/" + std::string(fixtures::toString(kind)) + std::to_string(seed) + ".flrec";
  Status st = fixtures::writeFixture(fo, path);
  EXPECT_TRUE(st.ok()) << st.error();
  return path;
}

std::vector<json> truthOf(const std::string& rec) {
  std::ifstream in(rec + "/truth.jsonl");
  std::vector<json> out;
  for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
  return out;
}

CurateRequest requestFor(const std::string& rec, int length) {
  CurateRequest r;
  r.recording = rec;
  r.options.runLength = length;
  return r;
}

struct PlumeFigures {
  int tp = 0, fp = 0, fn = 0, bridged = 0, bridgedFound = 0;
  double precision() const { return tp + fp ? double(tp) / (tp + fp) : 0.0; }
  double recall() const { return tp + fn ? double(tp) / (tp + fn) : 0.0; }
  double bridgedRecall() const { return bridged ? double(bridgedFound) / bridged : 0.0; }
};

PlumeFigures plumeFigures(const Selection& s, const std::vector<json>& truth) {
  PlumeFigures f;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool multi = truth[i]["plumes"].get<int>() >= 2, found = s.frames[i].plumes >= 2;
    f.tp += multi && found;
    f.fp += !multi && found;
    f.fn += multi && !found;
    if (multi && truth[i]["bridged"].get<bool>()) {
      ++f.bridged;
      f.bridgedFound += found;
    }
  }
  return f;
}

// Detached flamelets, half of them on a dim bridge, against the fixture's truth: one threshold
// (the default) and the saddle rule (--saddle-fraction 0.15). The goal is precision and
// recall ≥ 0.98 with the bridged cases; the figures are printed, and what each setting reaches is
// held (docs/curation.md: the saddle rule finds every bridged flamelet but also splits flames that
// the truth keeps whole).
TEST(CurationAccuracy, SmokeFixtureDetachedPlumesAgainstTheTruth) {
  const std::string rec = writeKind(fixtures::Kind::Smoke, 300, 5);
  const auto truth = truthOf(rec);
  PlumeFigures by[3];
  const double fractions[3] = {0.0, 0.15, 0.15};
  const double smokeRule[3] = {0.0, 0.0, 0.35};
  int smokeFlagged = 0, smokeFlaggedRight = 0, smokeFrames = 0;
  for (int k = 0; k < 3; ++k) {
    CurateRequest r = requestFor(rec, 20);
    r.options.saddleFraction = fractions[k];
    r.options.smokePeakFraction = smokeRule[k];
    auto s = Curator::analyze(r);
    ASSERT_TRUE(s.ok()) << s.error();
    ASSERT_EQ(s->frames.size(), truth.size());
    EXPECT_FALSE(s->background.empty());
    const PlumeFigures& f = by[k] = plumeFigures(*s, truth);
    std::cout << "smoke fixture, 300 frames, saddle fraction " << fractions[k] << ", smoke peak fraction "
              << smokeRule[k] << ": detached plumes precision " << f.precision() << " recall " << f.recall() << " (tp "
              << f.tp << ", fp " << f.fp << ", fn " << f.fn << "); dim-bridge cases found " << f.bridgedFound << " of "
              << f.bridged << " (recall " << f.bridgedRecall() << "); goal: precision and recall >= 0.98\n";
    RecordProperty("precision_saddle_" + std::to_string(k), std::to_string(f.precision()));
    RecordProperty("recall_saddle_" + std::to_string(k), std::to_string(f.recall()));
    if (smokeRule[k] > 0.0) {
      for (std::size_t i = 0; i < truth.size(); ++i) {
        const bool flagged = s->frames[i].smokeStreaks > 0, smoke = truth[i]["smoke"].get<bool>();
        smokeFrames += smoke;
        smokeFlagged += flagged;
        smokeFlaggedRight += flagged && smoke;
        EXPECT_EQ(flagged, s->frames[i].reasons.end() !=
                               std::find(s->frames[i].reasons.begin(), s->frames[i].reasons.end(), Reason::Smoke));
      }
      std::cout << "  smoke streaks flagged in " << smokeFlagged << " frames, " << smokeFlaggedRight
                << " of them with smoke; " << smokeFrames << " frames have smoke (recall "
                << double(smokeFlaggedRight) / std::max(1, smokeFrames) << "; goal 0.9: streaks joined to the flame "
                << "are not told apart)\n";
    }
  }
  EXPECT_GE(by[1].tp + by[1].fn, 60);
  EXPECT_GE(by[1].bridged, 20);
  // The saddle finds the bridged flamelets one threshold merges.
  EXPECT_GE(by[1].bridgedRecall(), 0.98);
  EXPECT_GE(by[1].recall(), 0.98);
  EXPECT_LT(by[0].bridgedRecall(), by[1].bridgedRecall());
  // Without the smoke rule, detached smoke streaks are taken for plumes; with it, the saddle and
  // the smoke rule together meet the goal on this fixture.
  EXPECT_GT(by[1].fp, 0);
  EXPECT_GE(by[2].precision(), 0.98);
  EXPECT_GE(by[2].recall(), 0.98);
  EXPECT_GE(by[2].bridgedRecall(), 0.98);
  // What is flagged as smoke has smoke.
  EXPECT_GT(smokeFlagged, 10);
  EXPECT_GE(double(smokeFlaggedRight) / smokeFlagged, 0.98);
}

TEST(RealFootage, ClippedCoresAreReportedNotRejected) {
  const std::string rec = writeKind(fixtures::Kind::Clipped, 60, 3);
  const auto truth = truthOf(rec);
  double truthClipped = 0;
  for (const auto& t : truth) truthClipped += t["clipped_fraction"].get<double>();
  truthClipped /= static_cast<double>(truth.size());
  auto s = Curator::run(requestFor(rec, 30));
  ASSERT_TRUE(s.ok()) << s.error();
  const SaturationReport& r = s->saturation;
  std::cout << rec << ": " << r.summary() << " (truth: " << 100.0 * truthClipped << "% of the significant pixels); "
            << s->acceptedCount() << " of " << s->frames.size() << " accepted, " << s->rejectedBy(Reason::Saturated)
            << " saturated\n";
  EXPECT_TRUE(r.throughout);
  EXPECT_GE(r.frameFraction(), 0.9);
  EXPECT_GT(r.pixelFraction, 0.1);
  EXPECT_LT(r.pixelFraction, 0.45);
  EXPECT_LE(s->rejectedBy(Reason::Saturated), s->frames.size() / 10);
  EXPECT_GE(s->acceptedCount(), s->frames.size() * 8 / 10);
  EXPECT_TRUE(s->hasSelected);
}

TEST(RealFootage, LitJarIsNeitherNoFlameNorCutOff) {
  const std::string rec = writeKind(fixtures::Kind::Jar, 60, 4);
  auto s = Curator::run(requestFor(rec, 30));
  ASSERT_TRUE(s.ok()) << s.error();
  std::cout << rec << ": " << s->background << "; " << s->acceptedCount() << " of " << s->frames.size()
            << " accepted, no_flame " << s->rejectedBy(Reason::NoFlame) << ", cut_off " << s->rejectedBy(Reason::CutOff)
            << ", multiple_plumes " << s->rejectedBy(Reason::MultiplePlumes) << "\n";
  EXPECT_NE(s->background.find("background estimated from 32 frames"), std::string::npos) << s->background;
  EXPECT_EQ(s->rejectedBy(Reason::NoFlame), 0u);
  EXPECT_EQ(s->rejectedBy(Reason::CutOff), 0u);
  EXPECT_GE(s->acceptedCount(), s->frames.size() * 8 / 10);
  for (const auto& e : s->frames) EXPECT_LT(e.boundingBox.width, 128 * 6 / 10) << "frame " << e.index;

  // With one level per frame the lit walls are "flame" reaching the edges: the case the model fixes.
  CurateRequest perFrame = requestFor(rec, 30);
  perFrame.estimateBackground = false;
  auto p = Curator::analyze(perFrame);
  ASSERT_TRUE(p.ok()) << p.error();
  std::cout << "  per-frame level: " << p->acceptedCount() << " accepted, no_flame " << p->rejectedBy(Reason::NoFlame)
            << ", cut_off " << p->rejectedBy(Reason::CutOff) << "\n";
  EXPECT_TRUE(p->background.empty());
  EXPECT_GT(p->rejectedBy(Reason::NoFlame) + p->rejectedBy(Reason::CutOff), p->frames.size() / 2);
}

TEST(RealFootage, JarFitsWithoutADarkAgainstTheEstimatedBackground) {
  const std::string rec = writeKind(fixtures::Kind::Jar, 40, 6);
  model::FitRequest request;
  request.input.recording = rec;
  auto fit = model::FitSession(request).run();
  ASSERT_TRUE(fit.ok()) << fit.error();
  const auto& pose = fit->model.pose();
  std::cout << rec << ": " << fit->model.source().background << "; axis (" << pose.axis.x << ", " << pose.axis.y
            << "), base (" << pose.base.x << ", " << pose.base.y << ")\n";
  EXPECT_NE(fit->model.source().background.find("background estimated"), std::string::npos);
  EXPECT_LT(pose.axis.y, -0.9) << "the flame stands upright, not along the glowing jar";
  EXPECT_NEAR(pose.base.x, 64.0, 16.0);

  // Fitted as recorded, the glowing glass is part of the "flame".
  request.input.estimateBackground = false;
  auto raw = model::FitSession(request).run();
  if (raw.ok()) {
    std::cout << "  as recorded: axis (" << raw->model.pose().axis.x << ", " << raw->model.pose().axis.y << ")\n";
    EXPECT_TRUE(raw->model.source().background.empty());
  } else {
    std::cout << "  as recorded: " << raw.error() << "\n";
  }
}

}  // namespace
}  // namespace flame::curation
