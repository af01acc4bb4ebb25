// flamectl fit and report end to end on the steady fixture: the model folder, the quality figures (printed), the
// held-out comparison with plain PCA (printed), reconstructions, and every refusal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "capture/RecordingReader.h"
#include "core/curation/Selection.h"
#include "support/TestSupport.h"

using namespace flame::test;
namespace fs = std::filesystem;

namespace {

std::string fixture(const std::string& dir, const std::string& name, const std::string& kind, int frames, int seed) {
  const std::string out = dir + "/" + name;
  auto r = runFlamectl({"fixtures", "generate", "--kind", kind, "--frames", std::to_string(frames), "--size", "128x128",
                        "--seed", std::to_string(seed), "--sensor-seed", "2", "--out", out});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  return out;
}

// Two steady fixtures and a dark of the same sensor (--sensor-seed 2), and a master dark built from it.
struct Scene {
  std::string dir, steady, other, dark;
};

// Made once per ctest run for every test process (sharedOnce) and only read.
const Scene& scene() {
  static const Scene s = [] {
    Scene sc;
    sc.dir = sharedOnce("model-scene", [](const std::string& d) {
      fixture(d, "steady.flrec", "steady", 60, 2);
      fixture(d, "other.flrec", "steady", 20, 5);
      const std::string darkRec = fixture(d, "dark.flrec", "dark", 16, 2);
      auto dk = runFlamectl({"dark", "--source", darkRec, "--frames", "16", "--out", d + "/cam.fldark"});
      EXPECT_EQ(dk.exitCode, 0) << dk.err;
      auto r = runFlamectl(
          {"fit", "--in", d + "/steady.flrec", "--dark", d + "/cam.fldark", "--out", d + "/steady.flmodel"});
      EXPECT_EQ(r.exitCode, 0) << r.err;
      std::cout << r.out;
      return dk.exitCode == 0 && r.exitCode == 0 && fs::exists(d + "/steady.flrec") && fs::exists(d + "/other.flrec");
    });
    sc.steady = sc.dir + "/steady.flrec";
    sc.other = sc.dir + "/other.flrec";
    sc.dark = sc.dir + "/cam.fldark";
    return sc;
  }();
  return s;
}

/// The steady scene's model (dark-subtracted), fitted with the defaults.
std::string fitted() { return scene().dir + "/steady.flmodel"; }

}  // namespace

TEST(ModelCli, FitWritesAModelFolder) {
  const std::string m = fitted();
  for (const char* f : {"model.json", "mean.tif", "eigenflames.tif", "params.csv"})
    EXPECT_TRUE(fs::exists(m + "/" + f)) << f;
  auto j = nlohmann::json::parse(readFile(m + "/model.json"));
  EXPECT_EQ(j["format"], "flame-model");
  EXPECT_EQ(j["frames"], 60);
  EXPECT_EQ(j["config"]["np"], 10);
  // The dark travels with the model; where it came from is kept beside.
  EXPECT_EQ(j["source"]["dark"], "dark.fldark");
  EXPECT_EQ(j["source"]["dark_origin"], scene().dark);
  EXPECT_TRUE(fs::is_regular_file(m + "/dark.fldark"));
  EXPECT_EQ(fs::file_size(m + "/dark.fldark"), fs::file_size(scene().dark));
  EXPECT_TRUE(j["dynamics"].is_null());
  const std::string csv = readFile(m + "/params.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')).find("frame_id,height,path_0"), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 61);
}

TEST(ModelCli, ReportOnTheSteadyFixtureReachesThirtyDb) {
  const std::string recon = scratchDir() + "/recon.flrec";
  auto r = runFlamectl({"report", "--model", fitted(), "--in", scene().steady, "--json", "--recon-out", recon});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  std::cout << "steady fixture (128x128, 60 frames): flame-region PSNR mean " << j["mean"]["psnr_flame_db"]
            << " dB, worst " << j["worst"]["psnr_flame_db"] << " dB; whole frame " << j["mean"]["psnr_frame_db"]
            << " dB; NCC " << j["mean"]["ncc"] << "\n";
  ::testing::Test::RecordProperty("steady_psnr_flame_db", j["mean"]["psnr_flame_db"].dump());
  EXPECT_EQ(j["fitted_frames"], 60);
  EXPECT_EQ(j["projected_frames"], 0);
  EXPECT_GE(j["mean"]["psnr_flame_db"].get<double>(), 30.0);
  auto reader = flame::capture::RecordingReader::open(recon);
  ASSERT_TRUE(reader) << reader.error();
  EXPECT_EQ((*reader)->size(), 60u);
  EXPECT_EQ((*reader)->width(), 128);
  auto text = runFlamectl({"report", "--model", fitted(), "--in", scene().steady});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("PSNR flame region (dB)"), std::string::npos) << text.out;
}

TEST(ModelCli, ReportProjectsAnotherRecording) {
  auto r = runFlamectl({"report", "--model", fitted(), "--in", scene().other, "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  std::cout << "other steady recording projected: flame-region PSNR mean " << j["mean"]["psnr_flame_db"] << " dB\n";
  EXPECT_EQ(j["projected_frames"], 20);
  EXPECT_GT(j["mean"]["psnr_flame_db"].get<double>(), 20.0);
}

TEST(ModelCli, SelectionForAnotherRecordingIsRefused) {
  auto reader = flame::capture::RecordingReader::open(scene().other);
  ASSERT_TRUE(reader) << reader.error();
  flame::curation::Selection sel;
  sel.recording = flame::curation::RecordingIdentity::of(**reader);
  for (std::size_t i = 0; i < (*reader)->size(); ++i) {
    flame::curation::FrameEntry e;
    e.index = i;
    e.frameId = (*reader)->frames()[i].info.frameId;
    e.flamePresent = true;
    sel.frames.push_back(e);
  }
  sel.runs = {{0, (*reader)->size() - 1}};
  sel.selected = {2, (*reader)->size() - 3};
  const std::string file = scratchDir() + "/other.sel.json";
  ASSERT_TRUE(sel.save(file));
  // Accepted for its own recording …
  auto ok = runFlamectl({"fit", "--in", scene().other, "--selection", file, "--dark", scene().dark, "--out",
                         scratchDir("own") + "/m.flmodel"});
  EXPECT_EQ(ok.exitCode, 0) << ok.err;
  EXPECT_NE(ok.out.find("fitted 16 frames (2..17)"), std::string::npos) << ok.out;
  // … refused for another.
  auto r = runFlamectl({"fit", "--in", scene().steady, "--selection", file, "--out", scratchDir() + "/m.flmodel"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("other.sel.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not for"), std::string::npos) << r.err;
}

// The selection's mask: fit crops to its bounding box, zeroes what it leaves out, and the mask
// travels with the model (mask.png), so that report applies it from any folder.
TEST(ModelCli, SelectionMaskAndItsBoxCarryThroughFitAndReport) {
  const std::string dir = scratchDir();
  cv::Mat mask(128, 128, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(24, 0, 80, 128)).setTo(255);
  mask(cv::Rect(90, 0, 14, 20)).setTo(0);  // a reflection left out inside the box
  const std::string maskPath = dir + "/flame.png";
  ASSERT_TRUE(cv::imwrite(maskPath, mask));
  const std::string sel = dir + "/sel.json";
  auto c = runFlamectl({"--quiet", "curate", "--in", scene().steady, "--dark", scene().dark, "--mask", maskPath,
                        "--length", "30", "--out", sel});
  ASSERT_EQ(c.exitCode, 0) << c.err;
  const std::string model = dir + "/m.flmodel";
  auto f = runFlamectl(
      {"fit", "--in", scene().steady, "--selection", sel, "--dark", scene().dark, "--out", model, "--json"});
  ASSERT_EQ(f.exitCode, 0) << f.err;
  const auto j = nlohmann::json::parse(f.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << f.out;
  EXPECT_EQ(j["roi"], "24,0,80,128");
  EXPECT_EQ(j["mask"], maskPath);
  EXPECT_EQ(j["frames"], 30);
  const auto m = nlohmann::json::parse(readFile(model + "/model.json"));
  EXPECT_EQ(m["frame"]["width"], 80);
  EXPECT_EQ(m["source"]["roi"], "24,0,80,128");
  EXPECT_EQ(m["source"]["mask"], "mask.png");
  EXPECT_TRUE(fs::is_regular_file(model + "/mask.png"));
  // The mask is read from the model folder, wherever the original went.
  fs::remove(maskPath);
  auto r = runFlamectl({"report", "--model", model, "--in", scene().steady, "--json"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  // Fitting again needs the selection's mask, which is gone: refused, naming it.
  auto t = runFlamectl(
      {"fit", "--in", scene().steady, "--selection", sel, "--dark", scene().dark, "--out", dir + "/t.flmodel"});
  EXPECT_EQ(t.exitCode, 1) << "the selection's mask is gone: " << t.out;
  EXPECT_NE(t.err.find("flame.png"), std::string::npos) << t.err;
}

TEST(ModelCli, TooFewFramesIsRefused) {
  const std::string rec = fixture(scratchDir(), "short.flrec", "steady", 4, 7);
  auto r = runFlamectl({"fit", "--in", rec, "--out", scratchDir() + "/m.flmodel"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--ne"), std::string::npos) << r.err;
}

TEST(ModelCli, BadOptionsAreUsageErrors) {
  auto r = runFlamectl({"fit", "--in", scene().steady, "--np", "1", "--out", scratchDir() + "/m.flmodel"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--np"), std::string::npos) << r.err;
  auto roi =
      runFlamectl({"fit", "--in", scene().steady, "--roi", "100,100,64,64", "--out", scratchDir() + "/m.flmodel"});
  EXPECT_EQ(roi.exitCode, 1);
  EXPECT_NE(roi.err.find("--roi"), std::string::npos) << roi.err;
}

TEST(ModelCli, BrokenModelFolderIsNamed) {
  const std::string copy = scratchDir() + "/broken.flmodel";
  fs::copy(fitted(), copy, fs::copy_options::recursive);
  fs::remove(copy + "/eigenflames.tif");
  auto r = runFlamectl({"report", "--model", copy, "--in", scene().steady});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("eigenflames.tif: missing"), std::string::npos) << r.err;
}

namespace {

/// flamectl run in `cwd` (coreutils env -C), as a user in another folder runs it.
RunResult runFlamectlIn(const std::string& cwd, std::vector<std::string> args) {
  args.insert(args.begin(), {"env", "-C", cwd, flamectl()});
  return run(args);
}

/// One line of stderr (a trailing newline allowed).
bool oneLine(const std::string& err) { return !err.empty() && err.find('\n') == err.size() - 1; }

}  // namespace

// #17 item 7: a model fitted with relative paths reports the same figures from any folder (its
// dark travels with it as dark.fldark, resolved against the model folder, not the current one).
TEST(ModelCli, ReportGivesTheSameFiguresFromAnyWorkingFolder) {
  const std::string work = scratchDir("work"), elsewhere = scratchDir("elsewhere");
  fs::copy(scene().steady, work + "/steady.flrec", fs::copy_options::recursive);
  fs::copy_file(scene().dark, work + "/cam.fldark");
  auto fit =
      runFlamectlIn(work, {"--quiet", "fit", "--in", "steady.flrec", "--dark", "cam.fldark", "--out", "m.flmodel"});
  ASSERT_EQ(fit.exitCode, 0) << fit.err;
  auto j = nlohmann::json::parse(readFile(work + "/m.flmodel/model.json"));
  EXPECT_EQ(j["source"]["dark"], "dark.fldark");
  EXPECT_EQ(j["source"]["dark_origin"], "cam.fldark");
  // The dark as the fit found it is gone: the model's copy is what report uses.
  fs::remove(work + "/cam.fldark");
  auto here = runFlamectlIn(work, {"report", "--model", "m.flmodel", "--in", "steady.flrec", "--json"});
  ASSERT_EQ(here.exitCode, 0) << here.err;
  auto there =
      runFlamectlIn(elsewhere, {"report", "--model", work + "/m.flmodel", "--in", work + "/steady.flrec", "--json"});
  ASSERT_EQ(there.exitCode, 0) << there.err;
  const auto a = nlohmann::json::parse(here.out), b = nlohmann::json::parse(there.out);
  std::cout << "report in the model's folder: " << a["mean"]["psnr_flame_db"]
            << " dB, from another folder: " << b["mean"]["psnr_flame_db"] << " dB\n";
  EXPECT_EQ(a["mean"], b["mean"]);
  EXPECT_EQ(a["worst"], b["worst"]);
  EXPECT_EQ(a["fitted_frames"], 60);
  EXPECT_EQ(b["fitted_frames"], 60) << "the fitted recording is recognised from another folder";
  // The same figures as with the dark given by hand.
  auto given = runFlamectl(
      {"report", "--model", work + "/m.flmodel", "--in", work + "/steady.flrec", "--dark", scene().dark, "--json"});
  ASSERT_EQ(given.exitCode, 0) << given.err;
  EXPECT_EQ(nlohmann::json::parse(given.out)["mean"], a["mean"]);
}

// #17 item 7: a path in model.json that leads outside the model folder is never opened unless the
// user gives it.
TEST(ModelCli, AModelJsonPathOutsideTheModelFolderIsRefused) {
  const std::string copy = scratchDir() + "/m.flmodel";
  fs::copy(fitted(), copy, fs::copy_options::recursive);
  const std::string jsonFile = copy + "/model.json";
  const std::string original = readFile(jsonFile);
  fs::copy_file(scene().dark, scratchDir() + "/cam.fldark");
  const std::string outsideLink = copy + "/link.fldark";
  fs::create_symlink(scene().dark, outsideLink);
  for (const std::string& dark :
       {scene().dark, std::string("../cam.fldark"), std::string("sub/../../cam.fldark"), std::string("link.fldark")}) {
    auto j = nlohmann::json::parse(original);
    j["source"]["dark"] = dark;
    writeFile(jsonFile, j.dump(2));
    auto r = runFlamectl({"report", "--model", copy, "--in", scene().steady});
    EXPECT_EQ(r.exitCode, 1) << dark;
    EXPECT_TRUE(oneLine(r.err)) << r.err;
    EXPECT_NE(r.err.find(jsonFile + ": source.dark: " + dark + " lies outside " + copy), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--dark"), std::string::npos) << r.err;
    // Given by the user, the same dark is used.
    auto ok = runFlamectl({"--quiet", "report", "--model", copy, "--in", scene().steady, "--dark", scene().dark});
    EXPECT_EQ(ok.exitCode, 0) << ok.err;
  }
}

namespace {

/// A copy of `rec` whose frames.jsonl marks the frames `statuses` names with that status
/// (an incomplete frame also with 3 missing lines), as a lossy transport would have recorded them.
std::string withStatuses(const std::string& rec, const std::string& copy, const std::map<int, std::string>& statuses) {
  fs::copy(rec, copy, fs::copy_options::recursive);
  std::istringstream in(readFile(copy + "/frames.jsonl"));
  std::string line, out;
  for (int i = 0; std::getline(in, line); ++i) {
    if (auto it = statuses.find(i); it != statuses.end()) {
      auto j = nlohmann::json::parse(line);
      j["status"] = it->second;
      if (it->second == "incomplete") j["missing_lines"] = 3;
      line = j.dump();
    }
    out += line + "\n";
  }
  writeFile(copy + "/frames.jsonl", out);
  return copy;
}

}  // namespace

// #17 item 13: without --selection, fit leaves out frames frames.jsonl marks incomplete or corrupt,
// says so in one warning line, and refuses a recording with no whole frame.
TEST(ModelCli, FitWithoutASelectionLeavesOutFramesThatAreNotWhole) {
  const std::string dir = scratchDir();
  const std::string rec =
      withStatuses(scene().steady, dir + "/lossy.flrec", {{5, "incomplete"}, {17, "incomplete"}, {59, "corrupt"}});
  auto r = runFlamectl({"fit", "--in", rec, "--dark", scene().dark, "--json", "--out", dir + "/m.flmodel"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.err, "flamectl: warning: " + rec +
                       ": left 3 of 60 frames out of the fit, not whole (2 incomplete, 1 corrupt in frames.jsonl)\n");
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 57);
  EXPECT_EQ(j["skipped_incomplete"], 2);
  EXPECT_EQ(j["skipped_corrupt"], 1);
  EXPECT_EQ(j["first_index"], 0);
  EXPECT_EQ(j["last_index"], 58) << "the last whole frame";
  // The fitted frames are exactly the whole ones: params.csv holds their ids, not 5, 17 or 59.
  const std::string csv = readFile(dir + "/m.flmodel/params.csv");
  std::istringstream rows(csv);
  std::string row;
  std::getline(rows, row);  // header
  std::vector<int> ids;
  while (std::getline(rows, row)) ids.push_back(std::stoi(row.substr(0, row.find(','))));
  ASSERT_EQ(ids.size(), 57u);
  for (int bad : {5, 17, 59}) EXPECT_EQ(std::count(ids.begin(), ids.end(), bad), 0) << bad;
  // Report projects the left-out frames and keeps the fitted ones.
  auto rep = runFlamectl({"report", "--model", dir + "/m.flmodel", "--in", rec, "--json"});
  ASSERT_EQ(rep.exitCode, 0) << rep.err;
  EXPECT_EQ(nlohmann::json::parse(rep.out)["fitted_frames"], 57);

  // A whole recording fits every frame, with no warning.
  auto clean = runFlamectl({"fit", "--in", scene().steady, "--dark", scene().dark, "--out", dir + "/clean.flmodel"});
  ASSERT_EQ(clean.exitCode, 0) << clean.err;
  EXPECT_EQ(clean.err, "");

  // Nothing whole: one line, exit 1, no model.
  std::map<int, std::string> all;
  for (int i = 0; i < 20; ++i) all[i] = i % 2 ? "corrupt" : "incomplete";
  const std::string broken = withStatuses(scene().other, dir + "/broken.flrec", all);
  auto none = runFlamectl({"fit", "--in", broken, "--out", dir + "/none.flmodel"});
  EXPECT_EQ(none.exitCode, 1);
  EXPECT_EQ(none.err,
            "flamectl: " + broken +
                ": none of its 20 frames is whole (10 incomplete, 10 corrupt in frames.jsonl): nothing to fit\n");
  EXPECT_FALSE(fs::exists(dir + "/none.flmodel"));
}

namespace {

// The committed steady fixture and a master dark from the committed dark fixture of its sensor.
struct Committed {
  std::string steady, dark;
};

const Committed& committed() {
  static const Committed c = [] {
    Committed k;
    k.steady = sourceDir() + "/fixtures/data/steady.flrec";
    k.dark = scratchDir("committed") + "/cam.fldark";
    auto d = runFlamectl(
        {"--quiet", "dark", "--source", sourceDir() + "/fixtures/data/dark.flrec", "--frames", "32", "--out", k.dark});
    EXPECT_EQ(d.exitCode, 0) << d.err;
    return k;
  }();
  return c;
}

nlohmann::json heldOut(const std::vector<std::string>& args) {
  auto r = runFlamectl(args);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << r.out;
  return j.is_discarded() ? nlohmann::json() : j["held_out"];
}

void print(const std::string& what, const nlohmann::json& h) {
  std::printf(
      "%s: fitted %d, held out %d; flame-region PSNR model %.2f dB (worst %.2f), PCA-26 %.2f dB (worst %.2f), gain "
      "%+.2f dB\n",
      what.c_str(), h["train_frames"].get<int>(), h["test_frames"].get<int>(),
      h["model"]["mean"]["psnr_flame_db"].get<double>(), h["model"]["worst"]["psnr_flame_db"].get<double>(),
      h["pca"]["mean"]["psnr_flame_db"].get<double>(), h["pca"]["worst"]["psnr_flame_db"].get<double>(),
      h["gain_db"].get<double>());
}

}  // namespace

// The goal on the steady fixture: fit on the first 80 % of the run, project the last 20 %,
// and beat plain PCA of the raw frames with 26 components by 3 dB. The paper's fit (shape from
// the moments only, --refine 0) is printed beside it.
TEST(ModelCli, HeldOutBeatsPlainPcaByThreeDbOnTheSteadyFixture) {
  const auto& c = committed();
  const std::string dir = scratchDir("heldout");
  const auto refined =
      heldOut({"fit", "--in", c.steady, "--dark", c.dark, "--holdout", "0.2", "--json", "--out", dir + "/m.flmodel"});
  const auto paper = heldOut({"fit", "--in", c.steady, "--dark", c.dark, "--holdout", "0.2", "--refine", "0", "--json",
                              "--out", dir + "/paper.flmodel"});
  ASSERT_TRUE(refined.is_object() && paper.is_object());
  print("steady fixture, refined (default)", refined);
  print("steady fixture, --refine 0 (moments only)", paper);
  ::testing::Test::RecordProperty("steady_heldout_gain_db", refined["gain_db"].dump());
  EXPECT_EQ(refined["train_frames"], 160);
  EXPECT_EQ(refined["test_frames"], 40);
  EXPECT_GE(refined["gain_db"].get<double>(), 3.0);
  EXPECT_GT(refined["model"]["mean"]["psnr_flame_db"].get<double>(),
            paper["model"]["mean"]["psnr_flame_db"].get<double>());
  // The model folder holds the fitted 80 %.
  auto j = nlohmann::json::parse(readFile(dir + "/m.flmodel/model.json"));
  EXPECT_EQ(j["frames"], 160);
  EXPECT_EQ(j["source"]["last_index"], 159);
}

// A flame in gusts of side wind (the gusty scene, without its two-plume episodes after curation):
// the deformations the shape normalisation is for.
TEST(ModelCli, HeldOutBeatsPlainPcaByThreeDbOnAGustyFlame) {
  const auto& c = committed();
  const std::string dir = scratchDir("gusty");
  const std::string rec = dir + "/gusty.flrec", sel = dir + "/gusty.sel.json";
  auto g = runFlamectl({"--quiet", "fixtures", "generate", "--kind", "gusty", "--frames", "400", "--size", "128x128",
                        "--seed", "2", "--sensor-seed", "1", "--out", rec});
  ASSERT_EQ(g.exitCode, 0) << g.err;
  auto cur = runFlamectl({"--quiet", "curate", "--in", rec, "--dark", c.dark, "--length", "0", "--out", sel});
  ASSERT_EQ(cur.exitCode, 0) << cur.err;
  const auto h = heldOut({"fit", "--in", rec, "--selection", sel, "--dark", c.dark, "--holdout", "0.2", "--json",
                          "--out", dir + "/m.flmodel"});
  ASSERT_TRUE(h.is_object());
  print("gusty fixture, longest clean run", h);
  ::testing::Test::RecordProperty("gusty_heldout_gain_db", h["gain_db"].dump());
  EXPECT_GE(h["test_frames"].get<int>(), 10);
  EXPECT_GE(h["gain_db"].get<double>(), 3.0);
}

TEST(ModelCli, BadHoldoutAndRefineAreUsageErrorsAndWriteNothing) {
  const std::string dir = scratchDir("badholdout");
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  };
  for (const Case& k : {Case{{"--holdout", "0.95"}, "--holdout: the held-out fraction must lie in (0, 0.9], got 0.95"},
                        Case{{"--holdout", "-0.2"}, "--holdout: the held-out fraction"},
                        Case{{"--holdout", "0"}, "--holdout: the held-out fraction"},
                        Case{{"--holdout", "0.9"}, "leaves 6 to fit, but the comparison needs 27"},
                        Case{{"--refine", "-1"}, "--refine: iterations must lie in 0..100"},
                        Case{{"--refine", "101"}, "--refine: iterations must lie in 0..100"}}) {
    std::vector<std::string> args{"fit", "--in", scene().steady, "--dark", scene().dark, "--out", dir + "/m.flmodel"};
    args.insert(args.end(), k.args.begin(), k.args.end());
    auto r = runFlamectl(args);
    EXPECT_EQ(r.exitCode, 2) << k.args[0] << " " << k.args[1] << ": " << r.err;
    EXPECT_NE(r.err.find(k.expect), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_FALSE(fs::exists(dir + "/m.flmodel"));
  }
}

namespace {

/// Every file of a folder with its bytes.
std::map<std::string, std::string> folderBytes(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[e.path().filename().string()] = readFile(e.path().string());
  return files;
}

void editJson(const std::string& file, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = nlohmann::json::parse(readFile(file));
  edit(j);
  writeFile(file, j.dump(2));
}

}  // namespace

// #17 items 8, 12, 15: one validation of a model folder (ModelFile::load) behind learn, report and
// synth (and the studio's pages): learn stored a process into damaged models that report then
// refused. Each damage is refused by all three with the same one line naming the file and the
// field, and learn leaves the folder byte for byte as it was.
TEST(ModelCli, EveryCommandRefusesADamagedModelAlikeAndLearnLeavesItUntouched) {
  struct Damage {
    std::string name, expected;
    std::function<void(const std::string&)> apply;
  };
  const std::vector<Damage> damages = {
      {"no-mean", "mean.tif: missing", [](const std::string& d) { fs::remove(d + "/mean.tif"); }},
      {"format", "model.json: \"format\" is not \"flame-model\"",
       [](const std::string& d) {
         editJson(d + "/model.json", [](nlohmann::json& j) { j["format"] = "flame-modle"; });
       }},
      {"version", "model.json: format_version 2 is not supported",
       [](const std::string& d) { editJson(d + "/model.json", [](nlohmann::json& j) { j["format_version"] = 2; }); }},
      {"frames", "model.json: frames = -3 is out of range",
       [](const std::string& d) { editJson(d + "/model.json", [](nlohmann::json& j) { j["frames"] = -3; }); }},
      {"height", "params.csv: line 2: height must be positive",
       [](const std::string& d) {
         std::string csv = readFile(d + "/params.csv");
         const std::size_t row = csv.find('\n') + 1;
         const std::size_t cell = csv.find(',', row) + 1;
         csv.replace(cell, csv.find(',', cell) - cell, "-4.5");
         writeFile(d + "/params.csv", csv);
       }},
      {"fps", "model.json: fps 1e+300 is more than 1000000 frames per second",
       [](const std::string& d) { editJson(d + "/model.json", [](nlohmann::json& j) { j["fps"] = 1e300; }); }},
      {"size",
       "model.json: frame 65535x65535 is 4294836225 pixels, more than the 67108864 (8192x8192) a frame may have",
       [](const std::string& d) {
         editJson(d + "/model.json", [](nlohmann::json& j) {
           j["frame"]["width"] = 65535;
           j["frame"]["height"] = 65535;
         });
       }},
  };
  const std::string dir = scratchDir();
  for (const auto& dmg : damages) {
    SCOPED_TRACE(dmg.name);
    const std::string m = dir + "/" + dmg.name + ".flmodel";
    fs::copy(fitted(), m, fs::copy_options::recursive);
    dmg.apply(m);
    const auto before = folderBytes(m);
    const std::string line = "flamectl: " + m + "/" + dmg.expected;
    auto learn = runFlamectl({"--quiet", "learn", "--model", m, "--method", "least-squares"});
    EXPECT_EQ(learn.exitCode, 1) << learn.err;
    EXPECT_EQ(learn.err.rfind(line, 0), 0u) << learn.err;
    EXPECT_TRUE(oneLine(learn.err)) << learn.err;
    EXPECT_TRUE(folderBytes(m) == before) << "learn must not write into a model it refuses";
    auto report = runFlamectl({"report", "--model", m, "--in", scene().steady});
    EXPECT_EQ(report.exitCode, 1);
    EXPECT_EQ(report.err, learn.err);
    auto synth = runFlamectl({"--quiet", "synth", "--model", m, "--frames", "3", "--out", dir + "/s.flrec"});
    EXPECT_EQ(synth.exitCode, 1);
    EXPECT_EQ(synth.err, learn.err);
    EXPECT_FALSE(fs::exists(dir + "/s.flrec"));
    EXPECT_TRUE(folderBytes(m) == before);
  }
}
