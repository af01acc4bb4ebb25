// Learning at the paper's size (100 frames, n = 26) on the project's own recordings, fitted by flamectl:
// held-out prediction against persistence and cross-validated ridge AR(2), and the realism of flames synthesized from
// the process.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "core/learning/LearningPeers.h"
#include "core/learning/TimeSeries.h"
#include "core/model/ModelFile.h"

#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

namespace {

// Three 100-frame runs, each selected with flamectl curate and fitted with flamectl fit on the
// selection, as a user gets them:
// - steady fixture frames 0-99 (the demo camera streams this flame: its 100-frame selection,
//   another window of it, is AravisLoopback.FlamectlDemoRunsThePipelineAndMeetsEveryRealismGoalItPrints);
// - 100 frames of the gusty flame (side-wind gusts, two-plume episodes), fitted whole: its gusts
//   come every 2 s or so, so no clean run reaches 100 frames (curate --length 100 finds at most
//   89-91 in 400-800 frames), and the window keeps its two-plume frames.
// Made once per ctest run (test::sharedOnce); each run's folder holds SEL.json and SEL.flmodel.
struct LearnRun {
  std::string name;
  std::string recording;  ///< the recording it was selected from
  std::string selection;  ///< SEL.json ("" for the whole recording)
  std::string model;      ///< the model fitted on it (no dynamics)
};

const std::string& fits() {
  static const std::string dir = test::sharedOnce("learning-windows", [](const std::string& d) {
    const std::string data = test::sourceDir() + "/fixtures/data/";
    auto ok = [](const test::RunResult& r, const char* what) {
      EXPECT_EQ(r.exitCode, 0) << what << ": " << r.err;
      return r.exitCode == 0;
    };
    const std::string dark = d + "/dark.fldark", steady = data + "steady.flrec", gusty = d + "/gusty.flrec";
    auto fit = [&](const std::string& in, const std::string& name) {
      return ok(test::runFlamectl({"--quiet", "fit", "--in", in, "--selection", d + "/" + name + ".json", "--dark",
                                   dark, "--out", d + "/" + name + ".flmodel"}),
                "fit");
    };
    return ok(test::runFlamectl({"dark", "--source", data + "dark.flrec", "--frames", "32", "--out", dark}), "dark") &&
           ok(test::runFlamectl({"--quiet", "curate", "--in", steady, "--dark", dark, "--first", "0", "--last", "99",
                                 "--out", d + "/steady-a.json"}),
              "curate steady 0-99") &&
           ok(test::runFlamectl({"--quiet", "fixtures", "generate", "--kind", "gusty", "--frames", "100", "--size",
                                 "128x128", "--seed", "2", "--sensor-seed", "1", "--out", gusty}),
              "gusty fixture") &&
           ok(test::runFlamectl({"--quiet", "fit", "--in", gusty, "--dark", dark, "--out", d + "/gusty.flmodel"}),
              "fit gusty") &&
           fit(steady, "steady-a");
  });
  return dir;
}

std::vector<LearnRun> runs() {
  const std::string d = fits();
  if (d.empty()) return {};
  const std::string steady = test::sourceDir() + "/fixtures/data/steady.flrec";
  return {{"steady 0-99", steady, d + "/steady-a.json", d + "/steady-a.flmodel"},
          {"gusty 0-99", d + "/gusty.flrec", "", d + "/gusty.flmodel"}};
}

struct Window {
  std::string name;
  Eigen::MatrixXd y;
  std::vector<std::string> columns;
};

Window window(const LearnRun& r) {
  auto series = learning::TimeSeries::readCsv(r.model + "/params.csv", {"frame_id"});
  EXPECT_TRUE(series.ok()) << series.error();
  if (!series.ok()) return {r.name, {}, {}};
  return {r.name, series->values, series->columns};
}

// For each run and both EM learners, the process flamectl learn stores with its defaults (MAP-EM, K chosen among
// 2, 3 and 4 by the prior's cross-validation, the light target, the last 20 % held out to choose the iteration),
// judged two ways, every goal of issue #14 asserted:
// - prediction: held-out one-step MSE of the last 20 rows (training-std units, the Kalman filter
//   over the whole window) against the better of persistence and ridge AR(2) whose penalty is
//   cross-validated on the 80 training rows (tests/core/learning/LearningPeers.h). Goal <= 0.9x.
// - synthesis, by flamectl evaluate against the run's fitted parameters and frames: for >= 90 % of
//   the parameters the synthesized std within [0.75, 1.33]x the fitted one, median normalised
//   spectral distance <= 0.2, flicker of total light within 5 % of the input's.
void learnAndJudge() {
  const auto rs = runs();
  ASSERT_FALSE(rs.empty());
  const std::string dir = test::scratchDir();
  const std::string dark = fits() + "/dark.fldark";
  int k = 0;
  for (const LearnRun& r : rs) {
    const Window w = window(r);
    ASSERT_EQ(w.y.rows(), 100) << r.name;
    ASSERT_EQ(w.y.cols(), 26);
    const test::PeerScores peers = test::peerScores(w.y, 80);
    for (const std::string method : {"em-kalman", "em-condensation"}) {
      const std::string m = dir + "/" + std::to_string(k++) + ".flmodel";
      fs::copy(r.model, m, fs::copy_options::recursive);
      const std::vector<std::string> args{"--quiet", "learn", "--model", m, "--method", method, "--json"};
      auto learn = test::runFlamectl(args, 900.0);
      ASSERT_EQ(learn.exitCode, 0) << learn.err;
      const auto summary = nlohmann::json::parse(learn.out);
      auto learned = model::ModelFile::load(m);
      ASSERT_TRUE(learned.ok()) << learned.error();
      ASSERT_TRUE(learned->dynamics().has_value());
      const double mse = test::heldOutMse(w.y, test::processPredictions(*learned->dynamics(), w.y), 80);
      const double ratio = mse / peers.best();
      std::printf(
          "%-11s %-15s K = %d, held-out MSE %.3f: %.2fx the better peer (persistence %.3f, ridge %.3f at penalty "
          "%.3g), kept iteration %s (goal <= 0.90x%s)\n",
          r.name.c_str(), method.c_str(), learned->dynamics()->order(), mse, ratio, peers.persistence, peers.ridge,
          peers.ridgePenalty, summary.value("best_iteration", nlohmann::json()).dump().c_str(),
          ratio <= 0.9 ? ", met" : ", NOT met");
      EXPECT_LE(ratio, 0.9) << r.name << " " << method;
      // EM improves on its start: the iteration it kept predicts the held-out rows better than iteration 1, the
      // initial guess (the prior's penalised regression).
      const auto heldOut = summary["held_out_log_likelihood_per_iteration"];
      const int kept = summary["best_iteration"].get<int>();
      ASSERT_TRUE(heldOut.is_array() && kept >= 1 && kept <= static_cast<int>(heldOut.size())) << learn.out;
      EXPECT_GT(kept, 1) << r.name << " " << method << " kept its start";
      EXPECT_GT(heldOut[static_cast<size_t>(kept - 1)].get<double>(), heldOut[0].get<double>())
          << r.name << " " << method;

      std::vector<std::string> eargs{"evaluate", "--model", m, "--in", r.recording, "--dark", dark, "--json"};
      if (!r.selection.empty()) eargs.insert(eargs.end(), {"--selection", r.selection});
      auto e = test::runFlamectl(eargs);
      ASSERT_EQ(e.exitCode, 0) << e.err;
      const auto j = nlohmann::json::parse(e.out);
      const double band = j["std_within_band"].get<double>(), median = j["median_spectral_distance"].get<double>(),
                   flicker = j["flicker_relative_error"].get<double>();
      std::printf(
          "%-11s %-15s std within [0.75, 1.33]x for %.0f %% of the parameters (goal >= 90 %%), median spectral "
          "distance "
          "%.3f (goal <= 0.2, Welch segments of %d), flicker %.2f Hz against %.2f Hz: %.1f %% off (goal <= 5 %%)\n",
          r.name.c_str(), method.c_str(), 100 * band, median, j["welch_segment"].get<int>(),
          j["flicker_hz_synthesized"].get<double>(), j["flicker_hz_input"].get<double>(), 100 * flicker);
      EXPECT_GE(band, 0.9) << r.name << " " << method;
      EXPECT_LE(median, 0.2) << r.name << " " << method;
      EXPECT_LE(flicker, 0.05) << r.name << " " << method;
      std::printf("%-11s %-15s goals: spread %s, median spectral distance %s, flicker %s\n", r.name.c_str(),
                  method.c_str(), band >= 0.9 ? "met" : "NOT met", median <= 0.2 ? "met" : "NOT met",
                  flicker <= 0.05 ? "met" : "NOT met");
    }
  }
}

}  // namespace

// With flamectl learn's defaults. At K = 2 and the parameters' target (their defaults before) the steady window's
// median spectral distance was 0.20-0.204 and the gusty window's flicker 79 % off: the gusty light put more power in
// its 2-3 Hz gust band than at the 12 Hz puffing. Both learners keep their own patience (em-condensation 8: with 3 it
// kept its start on the gusty window).
TEST(LearningAccuracy, PapersSizedRunsPredictBetterThanPeersAndSynthesizeLikeTheInput) { learnAndJudge(); }
