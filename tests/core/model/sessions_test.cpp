// The pipeline's sessions as both front ends drive them: progress through every stage and frame,
// and a cancel that stops between frames and leaves nothing half-written.
#include <atomic>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/model/FitSession.h"
#include "core/model/LearnSession.h"
#include "core/model/ModelFile.h"
#include "core/model/ReportSession.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

namespace fs = std::filesystem;
using namespace flame::model;

namespace {

constexpr std::size_t kFrames = 24;

std::set<std::string> entries(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// Every stage 1..stages reported, each counting its frames up to its total, in order.
void expectWholeProgress(const std::vector<StepProgress>& seen, int stages, const std::string& what) {
  ASSERT_FALSE(seen.empty()) << what;
  std::map<int, std::size_t> last;
  int stage = 0;
  for (const StepProgress& p : seen) {
    EXPECT_EQ(p.stages, stages) << what;
    EXPECT_GE(p.stage, stage) << what << ": stages go forward";
    if (p.stage == stage) EXPECT_GE(p.done, last[p.stage]) << what << ": frames go forward";
    EXPECT_LE(p.done, p.total) << what;
    stage = p.stage;
    last[p.stage] = p.done;
  }
  for (int s = 1; s <= stages; ++s) {
    ASSERT_TRUE(last.count(s)) << what << ": stage " << s << " never reported";
  }
  EXPECT_EQ(seen.back().done, seen.back().total) << what << ": the last stage ends complete";
}

}  // namespace

TEST(Sessions, FitAndReportReportEveryStageAndACancelLeavesNothingBehind) {
  const std::string dir = flame::test::scratchDir();
  const std::string in = dir + "/in.flrec";
  flame::test::writeSyntheticRecording(in, 64, 96, kFrames);

  FitRequest request;
  request.input.recording = in;
  request.measureQuality = true;
  request.out = dir + "/m.flmodel";
  const FitSession fit(request);
  ASSERT_EQ(fit.stages(), FlameModel::fitPasses(request.options) + 1);
  std::vector<StepProgress> seen;
  auto done = fit.run([&](const StepProgress& p) { seen.push_back(p); });
  ASSERT_TRUE(done.ok()) << done.error();
  EXPECT_EQ(done->frames, kFrames);
  expectWholeProgress(seen, fit.stages(), "fit");
  for (const StepProgress& p : seen) EXPECT_EQ(p.total, kFrames);
  ASSERT_TRUE(fs::exists(request.out + "/model.json"));

  // Cancelled after five frames of the first pass: an error ending in "cancelled", no model folder,
  // no temporary one, and no progress after the cancel was seen.
  FitRequest again = request;
  again.out = dir + "/cancelled.flmodel";
  std::atomic<bool> cancel{false};
  std::size_t after = 0;
  auto stopped = FitSession(again).run(
      [&](const StepProgress& p) {
        if (cancel.load()) ++after;
        if (p.stage == 1 && p.done >= 5) cancel = true;
      },
      &cancel);
  ASSERT_FALSE(stopped.ok());
  EXPECT_TRUE(endsWith(stopped.error(), "cancelled")) << stopped.error();
  EXPECT_LE(after, 1u) << "the fit went on after the cancel";
  EXPECT_EQ(entries(dir), (std::set<std::string>{"in.flrec", "m.flmodel"}));

  // Report: one stage over every frame; cancelled, the reconstruction recording is not left behind.
  auto model = ModelFile::load(request.out);
  ASSERT_TRUE(model.ok()) << model.error();
  ReportRequest report;
  report.input.recording = in;
  report.reconOut = dir + "/recon.flrec";
  seen.clear();
  auto measured = ReportSession(*model, request.out, report).run([&](const StepProgress& p) { seen.push_back(p); });
  ASSERT_TRUE(measured.ok()) << measured.error();
  EXPECT_EQ(measured->frames, kFrames);
  expectWholeProgress(seen, 1, "report");
  EXPECT_TRUE(fs::exists(report.reconOut + "/recording.json"));

  ReportRequest cancelledReport = report;
  cancelledReport.reconOut = dir + "/recon-cancelled.flrec";
  cancel = false;
  auto halted = ReportSession(*model, request.out, cancelledReport)
                    .run(
                        [&](const StepProgress& p) {
                          if (p.done >= 5) cancel = true;
                        },
                        &cancel);
  ASSERT_FALSE(halted.ok());
  EXPECT_TRUE(endsWith(halted.error(), "cancelled")) << halted.error();
  EXPECT_EQ(entries(dir), (std::set<std::string>{"in.flrec", "m.flmodel", "recon.flrec"}));
}

TEST(Sessions, LearnReportsEachIterationAndStopsAtACancel) {
  flame::learning::ArProcess truth(2, 2);
  truth.A(1) << 1.3, 0.0, 0.1, 0.6;
  truth.A(2) << -0.6, 0.0, 0.0, -0.1;
  truth.B << 0.4, 0.0, 0.1, 0.3;
  const Eigen::MatrixXd series = truth.sample(120, 3, true);
  LearnRequest request;
  request.options.regularisation = flame::learning::Regularisation::None;  // plain EM: many iterations
  std::vector<LearnPoint> curve;
  auto whole =
      LearnSession(request).learn(series, {"a", "b"}, "series", [&](const LearnPoint& p) { curve.push_back(p); });
  ASSERT_TRUE(whole.ok()) << whole.error();
  ASSERT_GE(curve.size(), 4u);
  EXPECT_EQ(curve.size(), whole->curve.size());
  for (std::size_t i = 0; i < curve.size(); ++i) {
    EXPECT_EQ(curve[i].iteration, static_cast<int>(i) + 1);
    EXPECT_TRUE(curve[i].heldOut.has_value()) << "held-out rows are scored at every iteration";
  }

  std::atomic<bool> cancel{false};
  int calls = 0;
  auto stopped = LearnSession(request).learn(
      series, {"a", "b"}, "series",
      [&](const LearnPoint& p) {
        ++calls;
        if (p.iteration >= 2) cancel = true;
      },
      &cancel);
  ASSERT_FALSE(stopped.ok());
  EXPECT_NE(stopped.error().find("cancelled at iteration"), std::string::npos) << stopped.error();
  EXPECT_LE(calls, 3) << "EM went on after the cancel";
}
