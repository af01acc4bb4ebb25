// End-to-end tests of flamectl curate: summary, selection file, JSON output and every error exit.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "../core/curation/SyntheticFlames.h"
#include "capture/RecordingWriter.h"
#include "core/curation/Selection.h"
#include "support/TestSupport.h"

namespace flame {
namespace {

// Pages: '1' one flame, '2' two plumes, '.' dark. The flame flickers a little, as real ones do (a
// light that never changes is the scene's, and the background model takes it for one).
std::string writeRecording(const std::string& dir, const std::string& pages) {
  capture::RecordingInfo info;
  info.backend = "test";
  info.width = 96;
  info.height = 96;
  info.fps = 40;
  info.startTime = capture::isoTimeNow();
  capture::RecordingWriter writer;
  const std::string path = dir + "/rec.flrec";
  EXPECT_TRUE(writer.open(path, info).ok());
  for (std::size_t i = 0; i < pages.size(); ++i) {
    test::Scene s = pages[i] == '2' ? test::twoPlumes(96, 96) : test::oneFlame(96, 96);
    if (pages[i] == '.') s.blobs.clear();
    if (!s.blobs.empty()) s.blobs[0].amplitude *= 1.0 + 0.03 * static_cast<double>(i % 5);
    EXPECT_TRUE(writer.write(test::renderScene(s, static_cast<uint32_t>(i + 7), i)).ok());
  }
  EXPECT_TRUE(writer.close().ok());
  return path;
}

TEST(CurateCli, WritesTheSelectionAndPrintsTheSummary) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, "1111122111111111111111111");
  const std::string sel = dir + "/sel.json";
  auto r = test::runFlamectl({"curate", "--in", rec, "--length", "10", "--out", sel});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("25 frames, 23 accepted, 2 rejected"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("multiple_plumes  2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0-4 (5)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("7-24 (18)"), std::string::npos) << r.out;
  auto s = curation::Selection::load(sel);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_EQ(s->selected.length(), 10u);
  EXPECT_GE(s->selected.first, 7u);
  EXPECT_FALSE(s->frames[5].accepted());
}

TEST(CurateCli, JsonSummaryAndUserChoice) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, "111112211111");
  const std::string sel = dir + "/sel.json";
  auto r = test::runFlamectl({"curate", "--in", rec, "--first", "0", "--last", "3", "--out", sel, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << r.out;
  EXPECT_EQ(j["frames"], 12);
  EXPECT_EQ(j["rejected_by"]["multiple_plumes"], 2);
  EXPECT_EQ(j["selected"]["first_index"], 0);
  EXPECT_EQ(j["selected"]["last_index"], 3);
  EXPECT_EQ(j["selected"]["by"], "user");
  auto bad = test::runFlamectl({"curate", "--in", rec, "--first", "3", "--last", "8", "--out", sel, "--overwrite"});
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("--first 3 --last 8: not inside one clean run"), std::string::npos) << bad.err;
}

TEST(CurateCli, EmptyRecordingFails) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, "");
  auto r = test::runFlamectl({"curate", "--in", rec, "--out", dir + "/sel.json"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find(rec + ": the recording has no frames"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/sel.json"));
}

TEST(CurateCli, AllDarkRecordingFails) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, "......");
  auto r = test::runFlamectl({"curate", "--in", rec, "--length", "3", "--out", dir + "/sel.json"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("no flame in any of its 6 frames"), std::string::npos) << r.err;
  // The verdicts are written all the same, without a selected run.
  auto s = curation::Selection::load(dir + "/sel.json");
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_FALSE(s->hasSelected);
  EXPECT_EQ(s->rejectedBy(curation::Reason::NoFlame), 6u);
}

TEST(CurateCli, NoCleanRunOfTheLengthFails) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, "1111211112111");
  auto r = test::runFlamectl({"curate", "--in", rec, "--out", dir + "/sel.json"});  // default length 100
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--length 100: no clean run is that long; the longest has 4 frames"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("try a smaller --length"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(the verdicts are in " + dir + "/sel.json)"), std::string::npos) << r.err;
  auto s = curation::Selection::load(dir + "/sel.json");
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_FALSE(s->hasSelected);
  EXPECT_EQ(s->acceptedCount(), 11u);
}

TEST(CurateCli, NothingAcceptedGivesAdviceWritesTheVerdictsAndFitRefusesThem) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, "11111111111111111111");
  const std::string sel = dir + "/sel.json";
  // An ROI that cuts the flame's top off in every frame.
  auto r = test::runFlamectl({"curate", "--in", rec, "--roi", "30,30,40,40", "--length", "5", "--out", sel});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("no frame was accepted"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("20 of 20 frames are cut_off: widen --roi, or accept it with --keep-cut-off"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
  auto s = curation::Selection::load(sel);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_FALSE(s->hasSelected);
  EXPECT_EQ(s->rejectedBy(curation::Reason::CutOff), 20u);
  EXPECT_NE(r.out.find("clipping: none in the 20 flame frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no dark: background estimated from 20 frames"), std::string::npos) << r.out;
  // A selection without a run is no input for a fit.
  auto fit = test::runFlamectl({"fit", "--in", rec, "--selection", sel, "--out", dir + "/m.flmodel"});
  EXPECT_EQ(fit.exitCode, 1);
  EXPECT_NE(fit.err.find(sel + ": no run was selected"), std::string::npos) << fit.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/m.flmodel"));
  // The advice taken: accepted.
  auto ok = test::runFlamectl(
      {"curate", "--in", rec, "--roi", "30,30,40,40", "--length", "5", "--keep-cut-off", "--out", sel, "--overwrite"});
  EXPECT_EQ(ok.exitCode, 0) << ok.err;
}

// The smoke rule on the smoke fixture: detached streaks are rejected as smoke, not as a second
// plume, the selection file says so frame by frame, and --keep-smoke accepts them.
TEST(CurateCli, TheSmokeRuleRejectsStreaksAsSmokeAndKeepSmokeAcceptsThem) {
  const std::string dir = test::scratchDir();
  auto gen = test::runFlamectl({"fixtures", "generate", "--kind", "smoke", "--frames", "120", "--size", "128x128",
                                "--seed", "5", "--out", dir + "/s.flrec"});
  ASSERT_EQ(gen.exitCode, 0) << gen.err;
  auto curate = [&](const std::string& out, bool keep) {
    std::vector<std::string> args = {"curate",
                                     "--in",
                                     dir + "/s.flrec",
                                     "--saddle-fraction",
                                     "0.15",
                                     "--smoke-peak-fraction",
                                     "0.35",
                                     "--length",
                                     "5",
                                     "--out",
                                     out};
    if (keep) args.push_back("--keep-smoke");
    auto r = test::runFlamectl(args);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    return r;
  };
  auto r = curate(dir + "/smoke.sel.json", false);
  EXPECT_NE(r.out.find("smoke"), std::string::npos) << r.out;
  auto s = curation::Selection::load(dir + "/smoke.sel.json");
  ASSERT_TRUE(s) << s.error();
  EXPECT_DOUBLE_EQ(s->settings.smokePeakFraction, 0.35);
  const std::size_t smoky = s->rejectedBy(curation::Reason::Smoke);
  EXPECT_GT(smoky, 0u);
  for (const auto& f : s->frames)
    EXPECT_EQ(f.smokeStreaks > 0,
              std::find(f.reasons.begin(), f.reasons.end(), curation::Reason::Smoke) != f.reasons.end());
  curate(dir + "/kept.sel.json", true);
  auto kept = curation::Selection::load(dir + "/kept.sel.json");
  ASSERT_TRUE(kept) << kept.error();
  EXPECT_EQ(kept->rejectedBy(curation::Reason::Smoke), 0u);
  EXPECT_GT(kept->acceptedCount(), s->acceptedCount());
  std::cout << "smoke fixture, 120 frames: " << smoky << " rejected as smoke; with --keep-smoke "
            << kept->acceptedCount() << " accepted against " << s->acceptedCount() << "\n";
}

TEST(CurateCli, BadOptionsAreUsageErrors) {
  const std::string dir = test::scratchDir();
  const std::string rec = writeRecording(dir, "1111");
  auto both =
      test::runFlamectl({"curate", "--in", rec, "--roi", "0,0,10,10", "--mask", "m.png", "--out", dir + "/s.json"});
  EXPECT_EQ(both.exitCode, 2);
  EXPECT_NE(both.err.find("--roi and --mask"), std::string::npos) << both.err;
  auto roi = test::runFlamectl({"curate", "--in", rec, "--roi", "0,0,x,10", "--out", dir + "/s.json"});
  EXPECT_EQ(roi.exitCode, 2);
  EXPECT_NE(roi.err.find("--roi"), std::string::npos) << roi.err;
  auto k = test::runFlamectl({"curate", "--in", rec, "--noise-k", "0", "--out", dir + "/s.json"});
  EXPECT_EQ(k.exitCode, 2);
  EXPECT_NE(k.err.find("noise_k"), std::string::npos) << k.err;
  auto smoke = test::runFlamectl({"curate", "--in", rec, "--smoke-peak-fraction", "1.5", "--out", dir + "/s.json"});
  EXPECT_EQ(smoke.exitCode, 2);
  EXPECT_NE(smoke.err.find("smoke_peak_fraction: must lie in [0, 1)"), std::string::npos) << smoke.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/s.json"));
  auto missing = test::runFlamectl({"curate", "--in", dir + "/none.flrec", "--out", dir + "/s.json"});
  EXPECT_EQ(missing.exitCode, 1);
  EXPECT_NE(missing.err.find("none.flrec"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace flame
