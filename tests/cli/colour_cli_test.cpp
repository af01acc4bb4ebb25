// The learned colour transfer end to end on the clipped fixture's colour video: fit learns it, synth and sidebyside
// use it (ffprobe-checked MP4s), its error against the flat flame map, a grey input and a damaged stored transfer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/FrameSequence.h"
#include "core/model/ModelFile.h"
#include "core/model/ModelInput.h"
#include "core/synthesis/Colormap.h"
#include "core/synthesis/SynthesisSession.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

namespace {

// The clipped fixture (8-bit camera, 27 % of the flame clipped) with its colour video, and a model
// fitted on that video (which learns its colour) with least-squares dynamics: made once per run.
const std::string& colourFixture() {
  static const std::string dir = test::sharedOnce("colour-clipped", [](const std::string& d) {
    auto gen = test::runFlamectl({"fixtures", "generate", "--kind", "clipped", "--frames", "80", "--size", "128x128",
                                  "--seed", "3", "--out", d + "/c.flrec", "--video", d + "/c.avi"});
    EXPECT_EQ(gen.exitCode, 0) << gen.err;
    auto fit = test::runFlamectl({"fit", "--in", d + "/c.avi", "--out", d + "/c.flmodel"});
    EXPECT_EQ(fit.exitCode, 0) << fit.err;
    test::writeFile(d + "/fit.out", fit.out);
    auto learn = test::runFlamectl({"learn", "--model", d + "/c.flmodel", "--method", "least-squares"});
    EXPECT_EQ(learn.exitCode, 0) << learn.err;
    return gen.exitCode == 0 && fit.exitCode == 0 && learn.exitCode == 0;
  });
  return dir;
}

nlohmann::json probe(const std::string& file) {
  auto p = test::run({"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                      "stream=codec_name,width,height,nb_read_frames:format_tags=comment", "-of", "json", file});
  EXPECT_EQ(p.exitCode, 0) << p.err;
  if (p.exitCode != 0) return {};
  auto j = nlohmann::json::parse(p.out);
  nlohmann::json s = j["streams"][0];
  s["comment"] = nlohmann::json::parse(j["format"]["tags"].value("comment", "null"), nullptr, false);
  return s;
}

/// The look of a flame in BGR frames: the core (its brightest 3 % of flame pixels by luma) and the
/// edge (the dimmest 40 % of flame pixels, those with a channel of at least 40).
struct Look {
  cv::Vec3d core, edge;  // mean RGB
  double coreMin() const { return std::min({core[0], core[1], core[2]}); }
  /// Hue in degrees of a mean RGB (0 red, 30 orange, 60 yellow).
  static double hue(const cv::Vec3d& c) {
    const double mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]});
    if (mx - mn < 1e-9) return 0;
    double h = 0;
    if (mx == c[0])
      h = 60 * std::fmod((c[1] - c[2]) / (mx - mn), 6.0);
    else if (mx == c[1])
      h = 60 * ((c[2] - c[0]) / (mx - mn) + 2);
    else
      h = 60 * ((c[0] - c[1]) / (mx - mn) + 4);
    return h < 0 ? h + 360 : h;
  }
  static double saturation(const cv::Vec3d& c) {
    const double mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]});
    return mx > 0 ? (mx - mn) / mx : 0;
  }
};

Look lookOf(const std::vector<cv::Mat>& frames, const cv::Rect& area = {}) {
  struct Px {
    double luma;
    cv::Vec3d rgb;
  };
  std::vector<Px> px;
  for (const cv::Mat& full : frames) {
    const cv::Mat f = area.area() > 0 ? full(area) : full;
    for (int y = 0; y < f.rows; ++y)
      for (int x = 0; x < f.cols; ++x) {
        const cv::Vec3b c = f.at<cv::Vec3b>(y, x);
        if (std::max({c[0], c[1], c[2]}) < 40) continue;
        px.push_back({0.299 * c[2] + 0.587 * c[1] + 0.114 * c[0], cv::Vec3d(c[2], c[1], c[0])});
      }
  }
  std::sort(px.begin(), px.end(), [](const Px& a, const Px& b) { return a.luma < b.luma; });
  Look l;
  if (px.empty()) return l;
  const std::size_t coreFrom = px.size() - std::max<std::size_t>(1, px.size() * 3 / 100);
  const std::size_t edgeTo = std::max<std::size_t>(1, px.size() * 40 / 100);
  for (std::size_t i = coreFrom; i < px.size(); ++i) l.core += px[i].rgb / static_cast<double>(px.size() - coreFrom);
  for (std::size_t i = 0; i < edgeTo; ++i) l.edge += px[i].rgb / static_cast<double>(edgeTo);
  return l;
}

void printLook(const char* what, const Look& l) {
  std::printf("%-28s core RGB (%5.1f, %5.1f, %5.1f) sat %.2f | edge RGB (%5.1f, %5.1f, %5.1f) hue %4.1f deg sat %.2f\n",
              what, l.core[0], l.core[1], l.core[2], Look::saturation(l.core), l.edge[0], l.edge[1], l.edge[2],
              Look::hue(l.edge), Look::saturation(l.edge));
}

}  // namespace

TEST(ColourCli, AFitOnAColourVideoLearnsColoursThatReproduceTheInputsBetterThanTheFlameMap) {
  if (!test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string d = colourFixture();
  ASSERT_FALSE(d.empty());
  EXPECT_NE(test::readFile(d + "/fit.out").find("colour learned from 64 frames"), std::string::npos)
      << test::readFile(d + "/fit.out");
  auto model = model::ModelFile::load(d + "/c.flmodel");
  ASSERT_TRUE(model.ok()) << model.error();
  ASSERT_TRUE(model->colour().has_value());
  EXPECT_GT(model->colour()->clippedPixels, 0u);

  // Every 4th input frame as the model sees it (the fit's conditioning), coloured by the learned
  // transfer and by the flame map through the range an export uses, against the video's own
  // colours: mean CIE76 ΔE and mean RGB distance on the flame pixels.
  auto input = model::ModelInput::open({d + "/c.avi", "", "", {}});
  ASSERT_TRUE(input.ok()) << input.error();
  capture::FrameSequence& seq = input->stream->sequence();
  ASSERT_TRUE(seq.hasColour());
  const double full = (1 << model->bitDepth()) - 1;
  const auto learned = synthesis::Colormap::fromTransfer(*model->colour());
  const auto flame = *synthesis::Colormap::named("flame");
  const synthesis::DisplayMapping flameRange = synthesis::displayFor(*model, {});
  // [0]: the flame pixels whose intensity the fit kept (it subtracted at most 3 % of full scale
  // there: the pixels the transfer is fitted on); [1]: every flame pixel, also those inside the
  // clipped core where the estimated background takes most of the light (raw 3742, intensity 243).
  double deLearnedAll[2] = {}, deFlameAll[2] = {}, rgbLearnedAll[2] = {}, rgbFlameAll[2] = {};
  uint64_t nAll[2] = {};
  capture::Frame raw;
  cv::Mat conditioned, bgr, rgbL, rgbF, lab[3];
  for (std::size_t i = 0; i < seq.size(); i += 4) {
    ASSERT_TRUE(input->stream->read(i, raw).ok());
    ASSERT_TRUE(input->conditioner.apply(raw, conditioned).ok());
    ASSERT_TRUE(seq.readColour(i, bgr).ok());
    learned.apply(conditioned, 0, full, rgbL);
    flame.apply(conditioned, flameRange.low, flameRange.high, rgbF);
    cv::Mat inRgb;
    cv::cvtColor(bgr, inRgb, cv::COLOR_BGR2RGB);
    const cv::Mat* images[3] = {&inRgb, &rgbL, &rgbF};
    for (int k = 0; k < 3; ++k) {
      cv::Mat f;
      images[k]->convertTo(f, CV_32FC3, 1.0 / 255);
      cv::cvtColor(f, lab[k], cv::COLOR_RGB2Lab);
    }
    for (int y = 0; y < conditioned.rows; ++y)
      for (int x = 0; x < conditioned.cols; ++x) {
        const float v = conditioned.at<float>(y, x);
        if (v < 0.02 * full) continue;
        const cv::Vec3f a = lab[0].at<cv::Vec3f>(y, x);
        const cv::Vec3d c(inRgb.at<cv::Vec3b>(y, x));
        const bool underBackground = raw.image.at<uint16_t>(y, x) - v > 0.03 * full;
        for (int set = underBackground ? 1 : 0; set < 2; ++set) {
          deLearnedAll[set] += cv::norm(a - lab[1].at<cv::Vec3f>(y, x));
          deFlameAll[set] += cv::norm(a - lab[2].at<cv::Vec3f>(y, x));
          rgbLearnedAll[set] += cv::norm(c - cv::Vec3d(rgbL.at<cv::Vec3b>(y, x)));
          rgbFlameAll[set] += cv::norm(c - cv::Vec3d(rgbF.at<cv::Vec3b>(y, x)));
          ++nAll[set];
        }
      }
  }
  const char* sets[2] = {"fitted-on flame pixels", "all flame pixels"};
  for (int set = 0; set < 2; ++set) {
    const double k = 1.0 / static_cast<double>(std::max<uint64_t>(1, nAll[set]));
    std::printf(
        "%s (%llu, 20 frames): learned colour mean dE76 %.2f, RGB distance %.1f; flame map (auto range) "
        "dE76 %.2f, RGB distance %.1f\n",
        sets[set], static_cast<unsigned long long>(nAll[set]), deLearnedAll[set] * k, rgbLearnedAll[set] * k,
        deFlameAll[set] * k, rgbFlameAll[set] * k);
  }
  std::printf("fit's RMS RGB error on its pixels %.1f\n", model->colour()->rmsErrorRgb);
  ASSERT_GT(nAll[0], 1000u);
  const double deLearned = deLearnedAll[0] / static_cast<double>(nAll[0]);
  const double deFlame = deFlameAll[0] / static_cast<double>(nAll[0]);
  EXPECT_LT(deLearned, 8.0);
  EXPECT_LT(deLearned, deFlame / 1.7);
  EXPECT_LT(rgbLearnedAll[0], rgbFlameAll[0] / 2.5);
  // Over every flame pixel the learned colour is still the nearer one.
  EXPECT_LT(deLearnedAll[1], deFlameAll[1]);
}

TEST(ColourCli, SynthesizedAndSideBySideCandlesHaveTheInputsWhiteCoreAndOrangeEdge) {
  if (!test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string d = colourFixture();
  ASSERT_FALSE(d.empty());
  const std::string dir = test::scratchDir();
  // The input's own look, from its colour video.
  const Look in = lookOf(test::decodeVideoFrames(d + "/c.avi", dir + "/input"));
  printLook("input video", in);

  auto r = test::runFlamectl({"synth", "--model", d + "/c.flmodel", "--frames", "30", "--out", dir + "/s.mp4"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto j = probe(dir + "/s.mp4");
  EXPECT_EQ(j["codec_name"], "h264");
  EXPECT_EQ(j["width"], 128);
  EXPECT_EQ(j["height"], 128);
  EXPECT_EQ(j["nb_read_frames"], "30");
  EXPECT_EQ(j["comment"]["colour"], "learned") << j;
  EXPECT_EQ(j["comment"]["display"]["mode"], "absolute") << j;  // the learned colour maps absolute intensities
  const Look syn = lookOf(test::decodeVideoFrames(dir + "/s.mp4", dir + "/synth"));
  printLook("synthesized, learned colour", syn);

  r = test::runFlamectl(
      {"synth", "--model", d + "/c.flmodel", "--frames", "30", "--colormap", "flame", "--out", dir + "/f.mp4"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(probe(dir + "/f.mp4")["comment"]["colour"], "flame");
  const Look flat = lookOf(test::decodeVideoFrames(dir + "/f.mp4", dir + "/flat"));
  printLook("synthesized, flame map", flat);

  // White core: every channel high and little saturation, as in the input; the flame map's core is peach.
  // (The synthesized core stops a little below the clip level the input's reaches: cream white.)
  EXPECT_GT(in.coreMin(), 220);
  EXPECT_GT(syn.coreMin(), 200);
  EXPECT_LT(Look::saturation(syn.core), 0.2);
  EXPECT_GT(Look::saturation(flat.core), 0.4);
  // Orange edge: red over green over blue, hue between red and yellow, near the input's.
  EXPECT_GT(syn.edge[0], syn.edge[1]);
  EXPECT_GT(syn.edge[1], syn.edge[2]);
  EXPECT_GT(Look::hue(syn.edge), 15);
  EXPECT_LT(Look::hue(syn.edge), 45);
  EXPECT_NEAR(Look::hue(syn.edge), Look::hue(in.edge), 8);
  EXPECT_GT(Look::saturation(syn.edge), 0.5);

  // The side-by-side: all three panels through the learned colour.
  r = test::runFlamectl(
      {"sidebyside", "--model", d + "/c.flmodel", "--in", d + "/c.avi", "--frames", "20", "--out", dir + "/sbs.mp4"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  j = probe(dir + "/sbs.mp4");
  EXPECT_EQ(j["width"], 3 * 128);
  EXPECT_EQ(j["nb_read_frames"], "20");
  EXPECT_EQ(j["comment"]["colour"], "learned") << j;
  const auto frames = test::decodeVideoFrames(dir + "/sbs.mp4", dir + "/sbs");
  ASSERT_EQ(frames.size(), 20u);
  const int top = frames[0].rows - 128;  // the panels under the title strip (128 x 128: no padding row)
  const char* names[3] = {"side by side: input", "side by side: reconstruction", "side by side: synthesized"};
  for (int k = 0; k < 3; ++k) {
    const Look panel = lookOf(frames, cv::Rect(k * 128, top, 128, 128));
    printLook(names[k], panel);
    EXPECT_GT(panel.coreMin(), 180) << names[k];  // the reconstruction's core is a little softer
    EXPECT_LT(Look::saturation(panel.core), 0.3) << names[k];
    EXPECT_GT(panel.edge[0], panel.edge[1]) << names[k];
    EXPECT_GT(panel.edge[1], panel.edge[2]) << names[k];
  }
  // For a person to look at beside the input: frame 10 of each, in the test's scratch folder.
  std::printf("frames to look at: %s/{input,synth,flat,sbs}/f_0011.png\n", dir.c_str());
}

TEST(ColourCli, AGreyInputLearnsNoColourAndSaysSo) {
  if (!test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string d = colourFixture();
  ASSERT_FALSE(d.empty());
  const std::string dir = test::scratchDir();
  // The same video with its colour taken out (R = G = B), still decoded as three channels.
  auto g = test::run({"ffmpeg", "-v", "error", "-i", d + "/c.avi", "-vf", "format=gray,format=bgr0", "-c:v", "ffv1",
                      dir + "/grey.avi"});
  ASSERT_EQ(g.exitCode, 0) << g.err;
  auto r = test::runFlamectl({"fit", "--in", dir + "/grey.avi", "--out", dir + "/g.flmodel"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + dir + "/grey.avi: no colour was learned: its flame pixels are grey"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.out.find("colour learned"), std::string::npos) << r.out;
  const auto json = nlohmann::json::parse(test::readFile(dir + "/g.flmodel/model.json"));
  EXPECT_FALSE(json.contains("colour"));
  ASSERT_EQ(test::runFlamectl({"learn", "--model", dir + "/g.flmodel", "--method", "least-squares"}).exitCode, 0);
  // Asking for the learned colour of a model that has none: one line naming the model, nothing written.
  r = test::runFlamectl(
      {"synth", "--model", dir + "/g.flmodel", "--frames", "5", "--colormap", "learned", "--out", dir + "/x.mp4"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--colormap: " + dir + "/g.flmodel has no learned colour"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/x.mp4"));
  // By default it is the flame map.
  r = test::runFlamectl({"synth", "--model", dir + "/g.flmodel", "--frames", "5", "--out", dir + "/y.mp4"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(probe(dir + "/y.mp4")["comment"]["colour"], "flame");
}

TEST(ColourCli, ADamagedStoredTransferIsOneLineNamingTheFileAndField) {
  const std::string d = colourFixture();
  ASSERT_FALSE(d.empty());
  const std::string dir = test::scratchDir();
  struct Case {
    const char* what;
    std::function<void(nlohmann::json&)> damage;
    std::string field;
  };
  const std::vector<Case> cases = {
      {"a channel above 255", [](nlohmann::json& c) { c["points"][2][1] = 300; }, "colour.points[2]: R, G and B"},
      {"intensities out of order",
       [](nlohmann::json& c) { c["points"][3][0] = c["points"][2][0].get<double>() - 1e-3; },
       "colour.points[3]: intensities must increase"},
      {"a point of three numbers",
       [](nlohmann::json& c) {
         c["points"][1] = {0.1, 2, 3};
       },
       "colour.points[1]: expected [intensity, R, G, B]"},
      {"no points", [](nlohmann::json& c) { c.erase("points"); }, "colour.points: missing or not an array"},
      {"not an object", [](nlohmann::json& c) { c = "orange"; }, "colour: not an object"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const std::string m = dir + "/m" + std::to_string(k++) + ".flmodel";
    fs::copy(d + "/c.flmodel", m, fs::copy_options::recursive);
    auto json = nlohmann::json::parse(test::readFile(m + "/model.json"));
    c.damage(json["colour"]);
    test::writeFile(m + "/model.json", json.dump(2));
    auto r = test::runFlamectl({"synth", "--model", m, "--frames", "5", "--out", dir + "/x.flrec"});
    EXPECT_EQ(r.exitCode, 1) << c.what;
    EXPECT_NE(r.err.find(m + "/model.json: " + c.field), std::string::npos) << c.what << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.what << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir + "/x.flrec")) << c.what;
  }
}
