// Tests of the selection file: round trip, the validating loader on bad and mutated input, matching.
#include <gtest/gtest.h>

#include <random>

#include <nlohmann/json.hpp>

#include "core/curation/Curator.h"
#include "core/curation/Selection.h"
#include "support/TestSupport.h"

namespace flame::curation {
namespace {

using nlohmann::json;

Selection sample() {
  std::vector<FrameResult> results(12);
  for (std::size_t i = 0; i < results.size(); ++i) {
    results[i].index = i;
    results[i].info.frameId = 100 + i + (i >= 8 ? 1 : 0);  // one frame dropped before page 8
    results[i].analysis.flamePresent = true;
    results[i].analysis.plumes = 1;
    results[i].analysis.area = 500 + static_cast<int>(i);
    results[i].analysis.light = 1e5;
    results[i].analysis.boundingBox = {10, 20, 30, 40};
  }
  results[3].analysis.plumes = 2;
  results[3].verdict.reasons = {Reason::MultiplePlumes};
  RecordingIdentity id{"/data/a.flrec", 12, 64, 48, "2026-12-15T10:00:00.000Z", 100, 112};
  Selection s = Curator::fromResults(id, CurationOptions{}, results);
  s.selected = {4, 6};
  s.roi = "1,2,30,40";
  return s;
}

TEST(Selection, RunsComeFromVerdictsAndGaps) {
  Selection s = sample();
  ASSERT_EQ(s.runs.size(), 3u);
  EXPECT_EQ(s.runs[0], (FrameRun{0, 2}));
  EXPECT_EQ(s.runs[1], (FrameRun{4, 7}));
  EXPECT_EQ(s.runs[2], (FrameRun{8, 11}));
  EXPECT_EQ(s.acceptedCount(), 11u);
  EXPECT_EQ(s.rejectedBy(Reason::MultiplePlumes), 1u);
}

TEST(Selection, SaveLoadRoundTrip) {
  const std::string path = test::scratchDir() + "/sel.json";
  Selection s = sample();
  ASSERT_TRUE(s.save(path).ok());
  auto back = Selection::load(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->source, path);
  EXPECT_EQ(back->recording.path, "/data/a.flrec");
  EXPECT_EQ(back->recording.startTime, s.recording.startTime);
  EXPECT_EQ(back->frames.size(), 12u);
  EXPECT_EQ(back->frames[3].reasons, std::vector<Reason>{Reason::MultiplePlumes});
  EXPECT_EQ(back->frames[3].plumes, 2);
  EXPECT_EQ(back->frames[8].frameId, 109u);
  EXPECT_EQ(back->frames[5].area, 505);
  EXPECT_EQ(back->frames[5].boundingBox, cv::Rect(10, 20, 30, 40));
  EXPECT_EQ(back->runs, s.runs);
  EXPECT_EQ(back->selected, (FrameRun{4, 6}));
  EXPECT_EQ(back->roi, "1,2,30,40");
  EXPECT_EQ(back->toString(), s.toString());
  auto region = back->region();
  ASSERT_TRUE(region.ok()) << region.error();
  EXPECT_EQ(region->bounds(), cv::Rect(1, 2, 30, 40));
  // The documented keys are there.
  const json j = json::parse(test::readFile(path));
  EXPECT_EQ(j["frames"][3]["reasons"][0], "multiple_plumes");
  EXPECT_EQ(j["frames"][3]["accepted"], false);
  EXPECT_EQ(j["runs"][1]["first_index"], 4);
  EXPECT_EQ(j["selected"]["last_index"], 6);
}

TEST(Selection, WithoutARunItStillHoldsEveryVerdict) {
  const std::string path = test::scratchDir() + "/sel.json";
  Selection s = sample();
  s.hasSelected = false;
  s.background = "no dark: background estimated from 12 frames";
  ASSERT_TRUE(s.save(path).ok());
  const json j = json::parse(test::readFile(path));
  EXPECT_TRUE(j["selected"].is_null());
  EXPECT_EQ(j["settings"]["background"], s.background);
  auto back = Selection::load(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_FALSE(back->hasSelected);
  EXPECT_EQ(back->frames.size(), 12u);
  EXPECT_EQ(back->background, s.background);
  EXPECT_EQ(back->toString(), s.toString());
}

TEST(Selection, ClippingThroughoutIsReportedAndOnlyOutliersAreSaturated) {
  // Twelve frames of a clipped 8-bit core: 20-31 % of the flame at full scale, one at 60 %.
  std::vector<FrameResult> results(12);
  CurationOptions options;
  for (std::size_t i = 0; i < results.size(); ++i) {
    auto& r = results[i];
    r.index = i;
    r.info.frameId = i;
    r.analysis.flamePresent = true;
    r.analysis.plumes = 1;
    r.analysis.area = 1000;
    r.analysis.saturatedPixels = i == 7 ? 600 : 200 + 10 * static_cast<int>(i);
    r.analysis.saturatedFraction = r.analysis.saturatedPixels / 1000.0;
    r.verdict = judge(r.analysis, r.info, options);
    ASSERT_TRUE(r.verdict.has(Reason::Saturated));
  }
  RecordingIdentity id{"clip.flrec", 12, 64, 48, "2026-12-15T10:00:00.000Z", 0, 11};
  Selection s = Curator::fromResults(id, options, results);
  EXPECT_TRUE(s.saturation.throughout);
  EXPECT_EQ(s.saturation.flameFrames, 12u);
  EXPECT_EQ(s.saturation.clippedFrames, 12u);
  EXPECT_NEAR(s.saturation.medianFraction, 0.26, 1e-9);
  EXPECT_NEAR(s.saturation.limit, 1.5 * 0.26, 1e-9);
  EXPECT_NEAR(s.saturation.pixelFraction, (200 * 11 + 10 * (66 - 7) + 600) / 12000.0, 1e-9);
  EXPECT_EQ(s.acceptedCount(), 11u);
  EXPECT_EQ(s.frames[7].reasons, std::vector<Reason>{Reason::Saturated});
  EXPECT_NE(s.saturation.summary().find("clipped throughout"), std::string::npos) << s.saturation.summary();
  // Written and read back.
  s.selected = {0, 6};
  auto back = Selection::fromString(s.toString(), "sat.json");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_TRUE(back->saturation.throughout);
  EXPECT_DOUBLE_EQ(back->saturation.limit, s.saturation.limit);
  // A report that cannot be true is refused, naming the key.
  json j = json::parse(s.toString());
  j["saturation"]["clipped_frames"] = 13;
  auto bad = Selection::fromString(j.dump(), "sat.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("sat.json: saturation.clipped_frames"), std::string::npos) << bad.error();
  // Where only a few frames clip, the rule stays as it was.
  for (std::size_t i = 2; i < results.size(); ++i) {
    results[i].analysis.saturatedPixels = 0;
    results[i].analysis.saturatedFraction = 0;
    results[i].verdict = judge(results[i].analysis, results[i].info, options);
  }
  Selection few = Curator::fromResults(id, options, results);
  EXPECT_FALSE(few.saturation.throughout);
  EXPECT_EQ(few.acceptedCount(), 10u);
  EXPECT_DOUBLE_EQ(few.saturation.limit, options.maxSaturatedFraction);
}

// Each spoiled document must fail with a message naming the file and the place.
TEST(Selection, LoaderRejectsBadDocuments) {
  const json good = json::parse(sample().toString());
  struct Case {
    const char* expect;
    void (*spoil)(json&);
  };
  const Case cases[] = {
      {"not a selection file", [](json& j) { j["format"] = "flame-dark"; }},
      {"version 7", [](json& j) { j["version"] = 7; }},
      {"lacks \"recording\"", [](json& j) { j.erase("recording"); }},
      {"recording.frames must be a whole number", [](json& j) { j["recording"]["frames"] = "twelve"; }},
      {"frames lists 12 frames but recording.frames is 13", [](json& j) { j["recording"]["frames"] = 13; }},
      {"frames[2].index is 5", [](json& j) { j["frames"][2]["index"] = 5; }},
      {"frames[3] is rejected without a reason", [](json& j) { j["frames"][3]["reasons"] = json::array(); }},
      {"frames[4] is accepted but lists reasons", [](json& j) { j["frames"][4]["reasons"] = {"saturated"}; }},
      {"unknown reason \"blurry\"", [](json& j) { j["frames"][3]["reasons"] = {"blurry"}; }},
      {"runs[0] contains rejected frame 3", [](json& j) { j["runs"][0]["last_index"] = 3; }},
      {"runs[1] bridges a frame-id gap before frame 8", [](json& j) { j["runs"][1]["last_index"] = 9; }},
      {"runs[2] (8-40) is not a range", [](json& j) { j["runs"][2]["last_index"] = 40; }},
      {"runs[1] overlaps", [](json& j) { j["runs"][1]["first_index"] = 1; }},
      {"selected (2-5) does not lie inside one of the runs",
       [](json& j) {
         j["selected"] = {{"first_index", 2}, {"last_index", 5}};
       }},
      {"lacks \"selected\"", [](json& j) { j.erase("selected"); }},
      {"settings.noise_k must be a number", [](json& j) { j["settings"]["noise_k"] = "high"; }},
      {"noise_k: must be a number > 0", [](json& j) { j["settings"]["noise_k"] = -2; }},
      {"both a roi and a mask", [](json& j) { j["settings"]["mask"] = "m.png"; }},
      {"frames[0].bbox must be [x, y, w, h]",
       [](json& j) {
         j["frames"][0]["bbox"] = {1, 2};
       }},
      {"do not match recording.first_frame_id", [](json& j) { j["recording"]["first_frame_id"] = 7; }},
      {"selected.by must be", [](json& j) { j["selected"]["by"] = "magic"; }},
  };
  ASSERT_TRUE(Selection::fromString(good.dump(), "sel.json").ok());
  for (const auto& c : cases) {
    json j = good;
    c.spoil(j);
    auto r = Selection::fromString(j.dump(), "sel.json");
    ASSERT_FALSE(r.ok()) << c.expect;
    EXPECT_EQ(r.error().rfind("sel.json: ", 0), 0u) << r.error();
    EXPECT_NE(r.error().find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << r.error();
    EXPECT_EQ(r.error().find('\n'), std::string::npos);
  }
  EXPECT_EQ(Selection::fromString("{", "sel.json").error(), "sel.json: not a JSON file");
  EXPECT_EQ(Selection::fromString("[1,2]", "sel.json").error(), "sel.json: the file must be an object");
  auto missing = Selection::load(test::scratchDir() + "/none.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("none.json: cannot open"), std::string::npos);
}

// A deterministic fuzz: byte-level mutations and truncations never crash the loader, and whatever
// it accepts is self-consistent.
TEST(Selection, LoaderSurvivesMutations) {
  const std::string good = sample().toString();
  std::mt19937 rng(1234);
  int accepted = 0;
  for (int round = 0; round < 3000; ++round) {
    std::string text = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 4) {
        case 0:
          text[at] = static_cast<char>(rng() % 256);
          break;
        case 1:
          text.erase(at, 1 + rng() % 8);
          break;
        case 2:
          text.insert(at, 1, "0123456789-.,:[]{}\"e"[rng() % 20]);
          break;
        case 3:
          text.resize(at);
          break;
      }
      if (text.empty()) text = "x";
    }
    auto r = Selection::fromString(text, "fuzz.json");
    if (!r.ok()) {
      EXPECT_EQ(r.error().rfind("fuzz.json: ", 0), 0u) << r.error();
      continue;
    }
    ++accepted;
    EXPECT_EQ(r->frames.size(), r->recording.frames);
    for (const auto& run : r->runs) EXPECT_LT(run.last, r->frames.size());
  }
  EXPECT_GT(accepted, 0);  // harmless edits (whitespace, numbers) still load
}

TEST(Selection, CheckMatchesTellsRecordingsApart) {
  Selection s = sample();
  s.source = "sel.json";
  std::vector<uint64_t> ids;
  for (const auto& f : s.frames) ids.push_back(f.frameId);
  EXPECT_TRUE(s.checkMatches(s.recording, ids).ok());
  RecordingIdentity other = s.recording;
  other.path = "/data/b.flrec";
  EXPECT_TRUE(s.checkMatches(other, ids).ok());  // moved or renamed: still the same recording
  other.startTime = "2026-12-16T09:00:00.000Z";
  Status st = s.checkMatches(other, ids);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().find("sel.json: the selection was made for /data/a.flrec"), std::string::npos) << st.error();
  EXPECT_NE(st.error().find("not for /data/b.flrec"), std::string::npos) << st.error();
  ids[5] += 1000;
  EXPECT_FALSE(s.checkMatches(s.recording, ids).ok());
}

}  // namespace
}  // namespace flame::curation
