// Accuracy of curation on a gusty fixture with ground truth: multi-plume precision and recall, clean runs.
#include <gtest/gtest.h>

#include <iostream>

#include "core/curation/Curator.h"
#include "core/curation/FrameAnalyzer.h"
#include "core/curation/RunSelector.h"
#include "fixtures/generator/FixtureGenerator.h"

namespace flame::curation {
namespace {

struct Labelled {
  FrameResult result;
  fixtures::FrameTruth truth;
};

std::vector<Labelled> curateFixture(const fixtures::FixtureOptions& fo, const CurationOptions& co) {
  fixtures::FixtureGenerator gen(fo);
  auto analyzer = FrameAnalyzer::create(co, AnalysisRegion::whole(fo.width, fo.height));
  EXPECT_TRUE(analyzer.ok());
  std::vector<Labelled> out;
  capture::Frame frame;
  fixtures::FrameTruth truth;
  while (gen.next(frame, truth)) {
    auto a = analyzer->analyze(frame);
    EXPECT_TRUE(a.ok());
    Labelled l;
    l.result.index = out.size();
    l.result.info = frame.info;
    l.result.analysis = *a;
    l.result.verdict = judge(*a, frame.info, co);
    l.truth = truth;
    out.push_back(l);
  }
  return out;
}

TEST(CurationAccuracy, GustyFixtureMultiPlumePrecisionAndRecall) {
  fixtures::FixtureOptions fo;
  fo.kind = fixtures::Kind::Gusty;
  fo.width = 128;
  fo.height = 128;
  fo.frames = 600;
  fo.seed = 2;
  fo.dropRate = 0.02;
  ASSERT_TRUE(fo.check().ok());
  CurationOptions co;
  auto frames = curateFixture(fo, co);
  int tp = 0, fp = 0, fn = 0, truthMulti = 0;
  for (const auto& l : frames) {
    const bool found = l.result.analysis.plumes >= 2;
    const bool multi = l.truth.plumes >= 2;
    truthMulti += multi;
    tp += found && multi;
    fp += found && !multi;
    fn += !found && multi;
    if (found != multi)
      std::cout << "disagree: page " << l.truth.index << " frame " << l.truth.frameId << " truth plumes "
                << l.truth.plumes << " found " << l.result.analysis.plumes << " (components "
                << l.result.analysis.components << ", peak " << l.result.analysis.peak << ", threshold "
                << l.result.analysis.threshold << ", split at a saddle of " << l.result.analysis.splitSaddle
                << " of the smaller peak)\n";
  }
  const double precision = tp + fp ? double(tp) / (tp + fp) : 0.0;
  const double recall = tp + fn ? double(tp) / (tp + fn) : 0.0;
  std::cout << "gusty fixture " << frames.size() << " frames, " << truthMulti << " multi-plume: precision " << precision
            << " recall " << recall << " (tp " << tp << ", fp " << fp << ", fn " << fn << ")\n";
  RecordProperty("precision", std::to_string(precision));
  RecordProperty("recall", std::to_string(recall));
  EXPECT_GE(truthMulti, 50);
  EXPECT_GE(precision, 0.98);
  EXPECT_GE(recall, 0.98);
  // With the smoke rule (docs/curation.md, "Smoke streaks"): the gust's dim, drawn-out shreds of
  // flame that the truth counts as plumes are taken for smoke in a few frames.
  {
    CurationOptions smoky = co;
    smoky.smokePeakFraction = 0.35;
    int stp = 0, sfn = 0;
    for (const auto& l : curateFixture(fo, smoky)) {
      const bool found = l.result.analysis.plumes >= 2, multi = l.truth.plumes >= 2;
      stp += found && multi;
      sfn += !found && multi;
    }
    const double smokyRecall = stp + sfn ? double(stp) / (stp + sfn) : 0.0;
    std::cout << "gusty fixture with the smoke rule (peak fraction 0.35, elongation " << smoky.smokeElongation
              << "): recall " << smokyRecall << " (tp " << stp << ", fn " << sfn << ")\n";
    EXPECT_GE(smokyRecall, 0.98);
  }

  // The selected run: no labelled-bad frame, no frame-id gap; no run bridges a drop.
  std::vector<FrameResult> results;
  for (const auto& l : frames) results.push_back(l.result);
  RecordingIdentity id{"gusty", frames.size(), fo.width, fo.height, "", 0, 0};
  Selection sel = Curator::fromResults(id, co, results);
  int drops = 0;
  for (const auto& l : frames) drops += l.truth.droppedBefore > 0;
  EXPECT_GT(drops, 3);
  for (const auto& run : sel.runs)
    for (std::size_t i = run.first + 1; i <= run.last; ++i) {
      EXPECT_EQ(frames[i].truth.droppedBefore, 0u) << "run " << run.first << "-" << run.last << " bridges a drop";
      EXPECT_EQ(frames[i].truth.frameId, frames[i - 1].truth.frameId + 1);
    }
  std::vector<RunFrame> rf;
  for (const auto& e : sel.frames) rf.push_back({e.frameId, e.accepted(), double(e.area), e.saturatedPixels});
  auto chosen = RunSelector(rf).choose(0);
  ASSERT_TRUE(chosen.ok()) << chosen.error();
  std::cout << "clean runs " << sel.runs.size() << ", accepted " << sel.acceptedCount() << ", selected "
            << chosen->first << "-" << chosen->last << " (" << chosen->length() << " frames)\n";
  EXPECT_GE(chosen->length(), 10u);
  for (std::size_t i = chosen->first; i <= chosen->last; ++i) {
    EXPECT_EQ(frames[i].truth.plumes, 1) << "selected page " << i << " is labelled bad";
    EXPECT_TRUE(frames[i].truth.flamePresent);
    if (i > chosen->first) {
      EXPECT_EQ(frames[i].truth.droppedBefore, 0u);
    }
  }
}

}  // namespace
}  // namespace flame::curation
