// flamectl synth / sidebyside / evaluate end to end on the steady fixture: outputs checked with ffprobe, the recording
// replayed, every option and bad option tried.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/RecordingReader.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

namespace {

// The steady fixture's dark, its model (fitted, no dynamics) and that model with least-squares
// dynamics: made once per ctest run for every test process (test::sharedOnce) and only read.
const std::string& steady() {
  static const std::string dir = test::sharedOnce("synth-steady", [](const std::string& d) {
    const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
    auto dark = test::runFlamectl({"dark", "--source", test::sourceDir() + "/fixtures/data/dark.flrec", "--frames",
                                   "32", "--out", d + "/dark.fldark"});
    EXPECT_EQ(dark.exitCode, 0) << dark.err;
    auto fit = test::runFlamectl(
        {"--quiet", "fit", "--in", fixture, "--dark", d + "/dark.fldark", "--out", d + "/fit.flmodel"});
    EXPECT_EQ(fit.exitCode, 0) << fit.err;
    std::error_code ec;
    fs::copy(d + "/fit.flmodel", d + "/m.flmodel", fs::copy_options::recursive, ec);
    auto learn = test::runFlamectl({"learn", "--model", d + "/m.flmodel", "--method", "least-squares"});
    EXPECT_EQ(learn.exitCode, 0) << learn.err;
    return dark.exitCode == 0 && fit.exitCode == 0 && !ec && learn.exitCode == 0;
  });
  return dir;
}
std::string darkPath() { return steady() + "/dark.fldark"; }
/// The steady fixture's model without dynamics.
std::string fittedModel() { return steady() + "/fit.flmodel"; }
/// The steady fixture's model with least-squares dynamics.
std::string learnedModel() { return steady() + "/m.flmodel"; }

nlohmann::json probe(const std::string& file) {
  auto p = test::run({"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                      "stream=codec_name,width,height,r_frame_rate,nb_read_frames", "-of", "json", file});
  EXPECT_EQ(p.exitCode, 0) << p.err;
  return p.exitCode == 0 ? nlohmann::json::parse(p.out)["streams"][0] : nlohmann::json();
}

/// The largest channel value over every pixel of every frame.
double brightest(const std::vector<cv::Mat>& frames) {
  double top = 0;
  for (const cv::Mat& f : frames) {
    double mx = 0;
    cv::minMaxLoc(f.reshape(1), nullptr, &mx);
    top = std::max(top, mx);
  }
  return top;
}

/// The MP4's "comment" tag, parsed (the export's display mapping).
nlohmann::json mp4Comment(const std::string& file) {
  auto p = test::run({"ffprobe", "-v", "error", "-show_entries", "format_tags=comment", "-of",
                      "default=noprint_wrappers=1:nokey=1", file});
  EXPECT_EQ(p.exitCode, 0) << p.err;
  return nlohmann::json::parse(p.out, nullptr, false);
}

/// How well `text`, drawn white on black in OpenCV's FONT_HERSHEY_SIMPLEX at any scale from 0.25 to
/// 0.6, matches somewhere inside `area` of the grey image: the best normalised cross-correlation.
double textMatch(const cv::Mat& gray, const cv::Rect& area, const std::string& text) {
  double best = -1;
  const cv::Mat roi = gray(area);
  for (double scale = 0.25; scale <= 0.6; scale += 0.005) {
    int baseline = 0;
    const cv::Size sz = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
    cv::Mat patch(sz.height + baseline + 4, sz.width + 4, CV_8UC1, cv::Scalar(0));
    if (patch.cols > roi.cols || patch.rows > roi.rows) continue;
    cv::putText(patch, text, {2, 2 + sz.height}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255), 1, cv::LINE_AA);
    cv::Mat score;
    cv::matchTemplate(roi, patch, score, cv::TM_CCOEFF_NORMED);
    double mx = 0;
    cv::minMaxLoc(score, nullptr, &mx);
    best = std::max(best, mx);
  }
  return best;
}

}  // namespace

TEST(SynthCli, Mp4RecordingAndPngsWithEveryManipulation) {
  if (!test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string m = learnedModel();
  std::string dir = test::scratchDir();
  auto r = test::runFlamectl(
      {"synth", "--model", m,         "--frames",       "60",  "--out",         dir + "/a.mp4", "--seed",
       "3",     "--wind",  "0.3,180", "--height-scale", "1.2", "--width-scale", "0.8",          "--intensity-scale",
       "0.9",   "--scale", "1.1",     "--colormap",     "ice", "--params-out",  dir + "/p.csv"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = probe(dir + "/a.mp4");
  EXPECT_EQ(j["codec_name"], "h264");
  EXPECT_EQ(j["width"], 128);
  EXPECT_EQ(j["height"], 128);
  EXPECT_EQ(j["r_frame_rate"], "40/1");
  EXPECT_EQ(j["nb_read_frames"], "60");
  // The parameters CSV has params.csv's header and one row per frame.
  std::string header = test::readFile(m + "/params.csv");
  header = header.substr(0, header.find('\n'));
  std::string csv = test::readFile(dir + "/p.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), header);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 61);

  r = test::runFlamectl({"synth", "--model", m, "--frames", "30", "--out", dir + "/s.flrec"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto info = test::runFlamectl({"info", dir + "/s.flrec", "--json"});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["frames"], 30);
  // It replays like a camera.
  r = test::runFlamectl(
      {"record", "--source", "replay:" + dir + "/s.flrec", "--frames", "30", "--fast", "--out", dir + "/again.flrec"});
  EXPECT_EQ(r.exitCode, 0) << r.err;

  const std::string lut = dir + "/warm.lut";
  test::writeFile(lut, "0 0 0 0\n0.5 200 40 0\n1 255 255 220\n");
  r = test::runFlamectl({"synth", "--model", m, "--frames", "5", "--out", dir + "/pngs", "--colormap", lut});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_FALSE(cv::imread(dir + "/pngs/frame_000004.png").empty());
  EXPECT_FALSE(fs::exists(dir + "/pngs/frame_000005.png"));
}

TEST(SynthCli, OddFrameSizePadsTheMp4AndTheCsvIsWrittenWhateverTheVideoDoes) {
  if (!test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string dir = test::scratchDir();
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  // A model of an odd-sized region (101x95), as an ROI around a real flame gives.
  auto fit = test::runFlamectl(
      {"fit", "--in", fixture, "--dark", darkPath(), "--roi", "14,33,101,95", "--out", dir + "/odd.flmodel"});
  ASSERT_EQ(fit.exitCode, 0) << fit.err;
  auto learn = test::runFlamectl({"learn", "--model", dir + "/odd.flmodel", "--method", "least-squares"});
  ASSERT_EQ(learn.exitCode, 0) << learn.err;
  auto r = test::runFlamectl({"synth", "--model", dir + "/odd.flmodel", "--frames", "20", "--out", dir + "/odd.mp4",
                              "--params-out", dir + "/odd.csv"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = probe(dir + "/odd.mp4");
  EXPECT_EQ(j["codec_name"], "h264");
  EXPECT_EQ(j["width"], 102);
  EXPECT_EQ(j["height"], 96);
  EXPECT_EQ(j["nb_read_frames"], "20");
  std::string csv = test::readFile(dir + "/odd.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 21);
  // A video that cannot be written (its folder does not exist): the error names it, the CSV is whole.
  r = test::runFlamectl({"synth", "--model", dir + "/odd.flmodel", "--frames", "20", "--out", dir + "/none/odd.mp4",
                         "--params-out", dir + "/again.csv"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("none/odd.mp4"), std::string::npos) << r.err;
  csv = test::readFile(dir + "/again.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 21);
  EXPECT_FALSE(fs::exists(dir + "/none"));
  // ffmpeg itself refusing (x264 knows no such preset): the error names the video, none is left
  // under its name or a partial one, and the CSV is whole.
  r = test::runFlamectl({"synth", "--model", dir + "/odd.flmodel", "--frames", "20", "--out", dir + "/refused.mp4",
                         "--preset", "no-such-preset", "--params-out", dir + "/refused.csv"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("refused.mp4"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  csv = test::readFile(dir + "/refused.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 21);
  EXPECT_FALSE(fs::exists(dir + "/refused.mp4"));
  EXPECT_FALSE(fs::exists(dir + "/refused.mp4.partial.mp4"));
  // The side-by-side of the odd model: three 101-wide panels (303) and its title strip, padded to
  // even, one frame per input frame.
  r = test::runFlamectl({"sidebyside", "--model", dir + "/odd.flmodel", "--in", fixture, "--dark", darkPath(),
                         "--frames", "15", "--out", dir + "/odd-sbs.mp4"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  j = probe(dir + "/odd-sbs.mp4");
  EXPECT_EQ(j["width"], 304);
  EXPECT_EQ(j["height"].get<int>() % 2, 0);
  EXPECT_GT(j["height"].get<int>(), 95);
  EXPECT_EQ(j["nb_read_frames"], "15");
}

TEST(SynthCli, ConvertRefusesToWriteItsRecordingUnderAVideoName) {
  const std::string dir = test::scratchDir();
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  for (const char* name : {"/x.mp4", "/x.AVI", "/x.png"}) {
    auto r = test::runFlamectl({"convert", fixture, "--out", dir + name});
    EXPECT_EQ(r.exitCode, 2) << name;
    EXPECT_NE(r.err.find("--out: " + dir + name + ": convert writes a .flrec recording"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir + name)) << name;
  }
}

TEST(SynthCli, SameSeedSameFlame) {
  const std::string m = learnedModel();
  std::string dir = test::scratchDir();
  for (const char* name : {"a", "b"})
    ASSERT_EQ(test::runFlamectl(
                  {"synth", "--model", m, "--frames", "10", "--seed", "5", "--out", dir + "/" + name + ".flrec"})
                  .exitCode,
              0);
  ASSERT_EQ(
      test::runFlamectl({"synth", "--model", m, "--frames", "10", "--seed", "6", "--out", dir + "/c.flrec"}).exitCode,
      0);
  auto a = capture::RecordingReader::open(dir + "/a.flrec"), b = capture::RecordingReader::open(dir + "/b.flrec"),
       c = capture::RecordingReader::open(dir + "/c.flrec");
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  capture::Frame fa, fb, fc;
  ASSERT_TRUE((*a)->read(9, fa).ok() && (*b)->read(9, fb).ok() && (*c)->read(9, fc).ok());
  EXPECT_EQ(cv::norm(fa.image, fb.image, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(fa.image, fc.image, cv::NORM_INF), 0.0);
}

TEST(SynthCli, BlendWithItselfAndRefusesAMismatch) {
  const std::string m = learnedModel();
  std::string dir = test::scratchDir();
  auto r =
      test::runFlamectl({"synth", "--model", m, "--frames", "10", "--blend", m + ":0.5", "--out", dir + "/b.flrec"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  // A model with other Np cannot be blended.
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  ASSERT_EQ(
      test::runFlamectl({"fit", "--in", fixture, "--dark", darkPath(), "--np", "6", "--out", dir + "/np6.flmodel"})
          .exitCode,
      0);
  ASSERT_EQ(test::runFlamectl({"learn", "--model", dir + "/np6.flmodel", "--method", "least-squares"}).exitCode, 0);
  r = test::runFlamectl(
      {"synth", "--model", m, "--frames", "10", "--blend", dir + "/np6.flmodel:0.5", "--out", dir + "/x.flrec"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("differ in Np/Nw/Ne"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/x.flrec"));
}

TEST(SynthCli, SideBySideHasThreeTitledPanelsPerInputFrame) {
  if (!test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string m = learnedModel();
  std::string dir = test::scratchDir();
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  auto r = test::runFlamectl(
      {"sidebyside", "--model", m, "--in", fixture, "--dark", darkPath(), "--frames", "40", "--out", dir + "/sbs.mp4"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = probe(dir + "/sbs.mp4");
  EXPECT_EQ(j["width"], 3 * 128);
  const int height = j["height"].get<int>();
  EXPECT_GT(height, 128 + 16);  // a title strip above the 128-row panels
  EXPECT_LT(height, 128 + 64);
  EXPECT_EQ(j["nb_read_frames"], "40");
  EXPECT_EQ(j["r_frame_rate"], "40/1");

  // The titles, judged by rendering them: each panel's strip (the rows above its 128 picture rows)
  // holds its own title and not another's, the frame number and the PSNR.
  const auto frames = test::decodeVideoFrames(dir + "/sbs.mp4", dir + "/decoded");
  ASSERT_EQ(frames.size(), 40u);
  cv::Mat gray;
  cv::cvtColor(frames[7], gray, cv::COLOR_BGR2GRAY);
  const int strip = height - 129;  // the rows above the panels (less a padding row H.264 may need at the bottom)
  const char* titles[3] = {"input", "reconstruction", "synthesized"};
  for (int i = 0; i < 3; ++i) {
    const cv::Rect area(i * 128, 0, 128, strip);
    const double own = textMatch(gray, area, titles[i]);
    EXPECT_GT(own, 0.85) << titles[i];
    for (int k = 0; k < 3; ++k)
      if (k != i) EXPECT_LT(textMatch(gray, area, titles[k]), own - 0.15) << titles[k] << " over " << titles[i];
    EXPECT_LT(textMatch(gray, area, "output"), 0.7) << titles[i];
  }
  const cv::Rect inputStrip(0, 0, 128, strip), reconStrip(128, 0, 128, strip);
  EXPECT_GT(textMatch(gray, inputStrip, "frame 7"), 0.85);
  EXPECT_GT(textMatch(gray, inputStrip, "frame 7"), textMatch(gray, inputStrip, "frame 3") + 0.02);
  EXPECT_GT(textMatch(gray, reconStrip, "PSNR"), 0.85);
  EXPECT_GT(textMatch(gray, reconStrip, "dB"), 0.8);
  // The mapping is in the metadata, and the flame reaches near full scale.
  const auto comment = mp4Comment(dir + "/sbs.mp4");
  EXPECT_EQ(comment["display"]["mode"], "auto") << comment;
  EXPECT_GT(brightest(frames), 230.0);
}

TEST(SynthCli, AnAutoExportPutsTheFlamesPeakNearFullScaleAndRecordsTheMapping) {
  if (!test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string m = learnedModel();
  std::string dir = test::scratchDir();
  auto r = test::runFlamectl({"synth", "--model", m, "--frames", "20", "--out", dir + "/auto.mp4"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  r = test::runFlamectl({"synth", "--model", m, "--frames", "20", "--display", "absolute", "--out", dir + "/abs.mp4"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const double autoPeak = brightest(test::decodeVideoFrames(dir + "/auto.mp4", dir + "/a"));
  const double absolutePeak = brightest(test::decodeVideoFrames(dir + "/abs.mp4", dir + "/b"));
  std::cout << "brightest flame pixel: auto " << autoPeak << ", absolute " << absolutePeak << " of 255\n";
  EXPECT_GT(autoPeak, 240.0);
  EXPECT_LT(absolutePeak, 200.0);  // the fixture's flame uses a fraction of the 12-bit scale
  const auto a = mp4Comment(dir + "/auto.mp4")["display"], b = mp4Comment(dir + "/abs.mp4")["display"];
  EXPECT_EQ(a["mode"], "auto");
  EXPECT_EQ(a["full_scale"], 4095);
  EXPECT_GT(a["high"].get<double>(), 64.0);
  EXPECT_LT(a["high"].get<double>(), 4095.0);
  EXPECT_EQ(b["mode"], "absolute");
  EXPECT_EQ(b["high"], 4095.0);

  // A given range goes to a PNG folder's display.json, and maps as asked: 0,1 puts every flame pixel at full scale.
  r = test::runFlamectl({"synth", "--model", m, "--frames", "3", "--display", "0,1", "--out", dir + "/pngs"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto meta = nlohmann::json::parse(test::readFile(dir + "/pngs/display.json"), nullptr, false);
  EXPECT_EQ(meta["display"]["mode"], "range") << meta;
  EXPECT_EQ(meta["display"]["low"], 0.0);
  EXPECT_EQ(meta["display"]["high"], 1.0);
  EXPECT_EQ(brightest({cv::imread(dir + "/pngs/frame_000000.png")}), 255.0);
  // --overwrite replaces the folder it wrote (display.json and all).
  r = test::runFlamectl({"synth", "--model", m, "--frames", "2", "--out", dir + "/pngs", "--overwrite"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/pngs/frame_000002.png"));

  // A .flrec keeps the raw 16-bit values (no mapping): its peak is the flame's, in digital numbers.
  r = test::runFlamectl({"synth", "--model", m, "--frames", "3", "--out", dir + "/raw.flrec"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto rec = capture::RecordingReader::open(dir + "/raw.flrec");
  ASSERT_TRUE(rec.ok());
  capture::Frame f;
  ASSERT_TRUE((*rec)->read(0, f).ok());
  double peak = 0;
  cv::minMaxLoc(f.image, nullptr, &peak);
  EXPECT_GT(peak, 255.0);
  EXPECT_LT(peak, 4095.0);
}

TEST(SynthCli, BadDisplayValuesAreOneLineNamingTheOptionAndWriteNothing) {
  const std::string m = learnedModel();
  std::string dir = test::scratchDir();
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  for (const char* bad : {"bright", "5,2", "0,70000", "-1,100", "1,x", "3,3", ""}) {
    auto r = test::runFlamectl({"synth", "--model", m, "--frames", "3", "--display", bad, "--out", dir + "/x.mp4"});
    EXPECT_EQ(r.exitCode, 2) << bad;
    EXPECT_EQ(r.err.rfind("flamectl: --display: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    r = test::runFlamectl(
        {"sidebyside", "--model", m, "--in", fixture, "--dark", darkPath(), "--display", bad, "--out", dir + "/y.mp4"});
    EXPECT_EQ(r.exitCode, 2) << bad;
    EXPECT_NE(r.err.find("--display"), std::string::npos) << r.err;
  }
  // A .flrec is raw: a mapping for it is refused rather than silently ignored.
  auto r =
      test::runFlamectl({"synth", "--model", m, "--frames", "3", "--display", "absolute", "--out", dir + "/z.flrec"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--display: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("raw 16-bit"), std::string::npos) << r.err;
  for (const char* out : {"x.mp4", "y.mp4", "z.flrec", "x.mp4.partial.mp4"}) EXPECT_FALSE(fs::exists(dir + "/" + out));
}

TEST(SynthCli, EvaluatePlotsArePngsOfTheirStatedSizesAndNotBlank) {
  const std::string dir = test::scratchDir();
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  // Dynamics learned by EM, so that the log-likelihood plot has a history to draw.
  const std::string m = dir + "/em.flmodel";
  fs::copy(fittedModel(), m, fs::copy_options::recursive);
  auto learn = test::runFlamectl({"--quiet", "learn", "--model", m, "--method", "em-kalman"});
  ASSERT_EQ(learn.exitCode, 0) << learn.err;
  auto r = test::runFlamectl(
      {"evaluate", "--model", m, "--in", fixture, "--dark", darkPath(), "--frames", "800", "--plots", dir + "/plots"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("plots written to " + dir + "/plots"), std::string::npos) << r.out;
  // Every plot: its size, white paper with the input's blue and the synthesized orange curves on it.
  const std::vector<std::tuple<std::string, int, int, bool>> plots = {{"spectra.png", 1600, 1000, true},
                                                                      {"std_ratio.png", 1200, 500, false},
                                                                      {"total_light.png", 1200, 450, true},
                                                                      {"em_log_likelihood.png", 900, 500, false}};
  auto count = [](const cv::Mat& img, cv::Vec3b bgr) {
    int n = 0;
    for (auto it = img.begin<cv::Vec3b>(); it != img.end<cv::Vec3b>(); ++it)
      if (cv::norm(cv::Vec3i(*it) - cv::Vec3i(bgr), cv::NORM_L1) < 30) ++n;
    return n;
  };
  const cv::Vec3b blue(180, 119, 31), orange(14, 127, 255);
  for (const auto& [name, w, h, both] : plots) {
    const cv::Mat img = cv::imread(dir + "/plots/" + name, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << name;
    EXPECT_EQ(img.cols, w) << name;
    EXPECT_EQ(img.rows, h) << name;
    EXPECT_GT(count(img, {255, 255, 255}), img.total() / 4) << name;
    EXPECT_GT(count(img, blue), 200) << name << ": no input curve";
    if (both) EXPECT_GT(count(img, orange), 200) << name << ": no synthesized curve";
  }
  // The contact sheet: two rows of 8 frames of 128 px, each row lit by a flame.
  const cv::Mat sheet = cv::imread(dir + "/plots/contact_sheet.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(sheet.empty());
  EXPECT_GE(sheet.cols, 8 * 128);
  EXPECT_GE(sheet.rows, 2 * 128);
  for (int row = 0; row < 2; ++row) {
    const cv::Mat half = sheet(cv::Rect(120, row * sheet.rows / 2, sheet.cols - 120, sheet.rows / 2));
    int lit = 0;
    for (int k = 0; k < 8; ++k) {
      const cv::Mat cell = half(cv::Rect(k * (half.cols / 8), 0, half.cols / 8, half.rows));
      double mx = 0;
      cv::minMaxLoc(cell.reshape(1), nullptr, &mx);
      lit += mx > 200 ? 1 : 0;
    }
    EXPECT_EQ(lit, 8) << (row == 0 ? "input" : "synthesized") << " row";
  }
  // An existing plots folder is replaced only with --overwrite; a folder of other things never.
  r = test::runFlamectl(
      {"evaluate", "--model", m, "--in", fixture, "--dark", darkPath(), "--frames", "800", "--plots", dir + "/plots"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--plots"), std::string::npos) << r.err;
  r = test::runFlamectl({"evaluate", "--model", m, "--in", fixture, "--dark", darkPath(), "--frames", "800", "--plots",
                         dir + "/plots", "--overwrite"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  fs::create_directories(dir + "/mine");
  test::writeFile(dir + "/mine/notes.txt", "mine");
  r = test::runFlamectl({"evaluate", "--model", m, "--in", fixture, "--dark", darkPath(), "--frames", "800", "--plots",
                         dir + "/mine", "--overwrite"});
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.err.find("--plots"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(test::readFile(dir + "/mine/notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(dir + "/mine.partial"));
}

TEST(SynthCli, EvaluatePrintsTheReport) {
  const std::string m = learnedModel();
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  const std::string dir = test::scratchDir();
  auto r = test::runFlamectl(
      {"evaluate", "--model", m, "--in", fixture, "--dark", darkPath(), "--json", "--report", dir + "/report.json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["params"].size(), 26u);
  // --report writes the very report --json prints; goal_details lists the goals in their words.
  EXPECT_EQ(nlohmann::json::parse(test::readFile(dir + "/report.json")), j);
  ASSERT_EQ(j["goal_details"].size(), j["goals"].size());
  for (const auto& g : j["goal_details"]) {
    EXPECT_EQ(g["met"], j["goals"][g["key"].get<std::string>()]) << g;
    EXPECT_FALSE(g["description"].get<std::string>().empty()) << g;
  }
  // A --report path holding something else is refused before any work, and kept.
  test::writeFile(dir + "/notes.txt", "my notes\n");
  for (bool overwrite : {false, true}) {
    std::vector<std::string> args = {"evaluate", "--model",         m, "--in", fixture, "--dark", darkPath(),
                                     "--report", dir + "/notes.txt"};
    if (overwrite) args.push_back("--overwrite");
    auto refused = test::runFlamectl(args);
    EXPECT_EQ(refused.exitCode, 1) << refused.err;
    EXPECT_EQ(refused.err.find("flamectl: --report: "), 0u) << refused.err;
    EXPECT_NE(refused.err.find("notes.txt"), std::string::npos) << refused.err;
    EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
    EXPECT_EQ(test::readFile(dir + "/notes.txt"), "my notes\n");
  }
  EXPECT_FALSE(j["repeated_subsequence"].get<bool>());
  std::cout << "steady fixture: flicker input " << j["flicker_hz_input"] << " Hz, synthesized "
            << j["flicker_hz_synthesized"] << " Hz, mean spectral distance " << j["mean_spectral_distance"]
            << ", nearest window " << j["nearest_window_distance"] << "\n";
  auto table = test::runFlamectl({"evaluate", "--model", m, "--in", fixture, "--dark", darkPath()});
  EXPECT_NE(table.out.find("flicker of total light"), std::string::npos);
  // Each missed goal is one warning line on stderr; the exit is 0 unless --strict, which exits 3.
  int missed = 0;
  for (const auto& [key, met] : j["goals"].items()) missed += met.get<bool>() ? 0 : 1;
  EXPECT_FALSE(j["goals"].empty());
  EXPECT_EQ(j["goals_met"].get<bool>(), missed == 0);
  auto count = [](const std::string& text) {
    int n = 0;
    for (std::size_t p = text.find("warning: realism goal missed"); p != std::string::npos;
         p = text.find("warning: realism goal missed", p + 1))
      ++n;
    return n;
  };
  EXPECT_EQ(count(r.err), missed) << r.err;
  auto strict = test::runFlamectl({"evaluate", "--model", m, "--in", fixture, "--dark", darkPath(), "--strict"});
  EXPECT_EQ(strict.exitCode, missed ? 3 : 0) << strict.err;
  EXPECT_EQ(count(strict.err), missed) << strict.err;
  std::cout << "realism goals missed: " << missed << " (evaluate --strict exit " << strict.exitCode << ")\n";
}

TEST(SynthCli, BadOptionsAreNamed) {
  const std::string m = learnedModel();
  std::string dir = test::scratchDir();
  test::writeFile(dir + "/bad.lut", "0 0 0\n1 2 3 4\n");
  struct Case {
    std::vector<std::string> extra;
    int code;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {{"--colormap", "plaid"}, 2, "unknown colour map 'plaid'"},
      {{"--colormap", dir + "/bad.lut"}, 2, "bad.lut:1: expected"},
      {{"--scale", "0"}, 2, "--scale"},
      {{"--height-scale", "-2"}, 2, "--height-scale"},
      {{"--width-scale", "0"}, 2, "--width-scale"},
      {{"--intensity-scale", "0"}, 2, "--intensity-scale"},
      {{"--wind", "strong"}, 2, "--wind"},
      {{"--blend", m}, 2, "--blend"},
      {{"--blend", m + ":2"}, 2, "weight"},
      {{"--blend", dir + "/none.flmodel:0.5"}, 1, "none.flmodel"},
      // #17 item 12: NaN was silently taken as "the model's rate".
      {{"--fps", "nan"}, 2, "--fps: must lie in (0, 1000], got nan"},
      {{"--fps", "-3"}, 2, "--fps: must lie in (0, 1000], got -3"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"synth", "--model", m, "--frames", "5", "--out", dir + "/o.flrec"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    auto r = test::runFlamectl(args);
    EXPECT_EQ(r.exitCode, c.code) << c.extra[0] << ": " << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir + "/o.flrec"));
  }
  auto r = test::runFlamectl({"synth", "--model", dir + "/none.flmodel", "--frames", "5", "--out", dir + "/o.flrec"});
  EXPECT_EQ(r.exitCode, 1);
  // A model without dynamics says how to get them.
  r = test::runFlamectl({"synth", "--model", fittedModel(), "--frames", "5", "--out", dir + "/o.flrec"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("no learned dynamics"), std::string::npos) << r.err;
}

// Issue goals on the steady fixture, for the model learned by each method with the defaults:
// flicker within ±10 % of the input's, mean normalised spectral distance ≤ 0.25, no repeats.
TEST(SynthCli, RealismGoalsOnTheSteadyFixtureForEveryLearner) {
  const std::string fixture = test::sourceDir() + "/fixtures/data/steady.flrec";
  const std::string dir = test::scratchDir();
  const std::string base = dir + "/base.flmodel";
  fs::copy(fittedModel(), base, fs::copy_options::recursive);
  for (const std::string method : {"em-kalman", "em-condensation", "least-squares"}) {
    const std::string m = dir + "/" + method + ".flmodel";
    fs::copy(base, m, fs::copy_options::recursive);
    auto learn = test::runFlamectl({"--quiet", "learn", "--model", m, "--method", method});
    ASSERT_EQ(learn.exitCode, 0) << learn.err;
    auto r = test::runFlamectl({"evaluate", "--model", m, "--in", fixture, "--dark", darkPath(), "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    const double flickerError = j["flicker_relative_error"].get<double>();
    const double distance = j["mean_spectral_distance"].get<double>();
    std::cout << method << ": flicker " << j["flicker_hz_synthesized"] << " Hz against " << j["flicker_hz_input"]
              << " Hz (error " << 100 * flickerError << " %), mean spectral distance " << distance
              << ", nearest window " << j["nearest_window_distance"] << " sigma\n";
    EXPECT_LE(flickerError, 0.10) << method;
    EXPECT_LE(distance, 0.25) << method;
    EXPECT_FALSE(j["repeated_subsequence"].get<bool>()) << method;
  }
}
