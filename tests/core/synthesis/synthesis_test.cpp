// Synthesis: manipulation, colour maps, spectra, the sampler's determinism and stability, and every output kind checked
// on disk.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include <signal.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/RecordingReader.h"
#include "core/learning/Learner.h"
#include "core/model/FlameModel.h"
#include "core/model/FrameStream.h"
#include "core/model/ModelFile.h"
#include "core/synthesis/Colormap.h"
#include "core/synthesis/DisplayMapping.h"
#include "core/synthesis/FrameOutput.h"
#include "core/synthesis/Manipulation.h"
#include "core/synthesis/Plots.h"
#include "core/synthesis/Spectrum.h"
#include "core/synthesis/Synthesizer.h"
#include "core/synthesis/VideoEncoder.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"
#include "tests/core/model/SyntheticFlame.h"

using namespace flame;
using namespace flame::synthesis;
namespace fs = std::filesystem;

namespace {

struct Learned {
  model::FlameModel model;
  learning::ArProcess process;
};

// Fitted and learned once per ctest run for every test process (test::sharedOnce), saved with
// ModelFile; each process loads it.
const Learned& learned() {
  static Learned* l = [] {
    const std::string dir = test::sharedOnce("synthesis-teardrop", [](const std::string& d) {
      test::SyntheticFlame flame;  // the model tests' procedural flame, 160x200
      flame.noise = 0;
      model::MatFrameStream stream(flame.frames(0, 120), 12, "teardrop");
      model::ModelOptions opts;
      auto m = model::FlameModel::fit(stream, opts);
      EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error());
      if (!m) return false;
      auto learner = learning::makeLearner("least-squares");
      learning::LearnOptions lo;
      auto r = (*learner)->learn(m->params(), lo);
      EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error());
      if (!r) return false;
      m->dynamics() = r->process;
      m->source().fps = 40.0;
      const Status saved = model::ModelFile::save(*m, d + "/teardrop.flmodel");
      EXPECT_TRUE(saved.ok()) << saved.error();
      return saved.ok();
    });
    auto m = model::ModelFile::load(dir + "/teardrop.flmodel");
    EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error());
    if (!m.ok() || !m->dynamics()) {
      ADD_FAILURE() << dir << ": the shared model has no learned dynamics";
      return new Learned{};
    }
    learning::ArProcess process = *m->dynamics();
    return new Learned{std::move(m).value(), std::move(process)};
  }();
  return *l;
}

}  // namespace

TEST(Manipulation, RefusesNonPositiveScalesAndNamesTheOption) {
  Manipulation m;
  EXPECT_TRUE(m.check().ok());
  m.scale = 0;
  EXPECT_NE(m.check().error().find("--scale"), std::string::npos);
  m = {};
  m.heightScale = -1;
  EXPECT_NE(m.check().error().find("--height-scale"), std::string::npos);
  m = {};
  m.intensityScale = std::nan("");
  EXPECT_FALSE(m.check().ok());
  Manipulation w;
  EXPECT_TRUE(parseWind("0.3,180", w).ok());
  EXPECT_DOUBLE_EQ(w.windStrength, 0.3);
  EXPECT_DOUBLE_EQ(w.windDirectionDeg, 180);
  for (const char* bad : {"", "x", "0.3,", "0.3,abc", "-1", "9"}) {
    Status st = parseWind(bad, w);
    EXPECT_FALSE(st.ok()) << bad;
    EXPECT_NE(st.error().find("--wind"), std::string::npos) << bad;
  }
}

TEST(Manipulation, WindBendsThePathMoreTowardTheTip) {
  model::ModelOptions layout;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.paramCount());
  x[0] = 100;
  for (int j = 0; j < layout.nw; ++j) x[1 + layout.np + j] = 20;
  Manipulation m;
  m.windStrength = 0.5;
  m.widthScale = 2;
  m.apply(x, layout);
  EXPECT_DOUBLE_EQ(x[0], 100);
  for (int j = 1; j < layout.np; ++j) EXPECT_GT(x[1 + j], x[j]);
  // The top path sample sits at t = span·(Np − ½)/Np of the moment height; the bend grows as t².
  EXPECT_NEAR(x[layout.np], 0.5 * 100 * std::pow(layout.sliceSpan * (layout.np - 0.5) / layout.np, 2), 1e-9);
  EXPECT_DOUBLE_EQ(x[1 + layout.np], 40);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(layout.paramCount());
  y[0] = 100;
  Manipulation left;
  left.windStrength = 0.5;
  left.windDirectionDeg = 180;
  left.scale = 1.5;
  left.apply(y, layout);
  EXPECT_LT(y[layout.np], 0);
  EXPECT_DOUBLE_EQ(y[0], 150);
}

TEST(Colormap, NamedMapsAndLutFiles) {
  auto flame = Colormap::named("flame");
  ASSERT_TRUE(flame.ok());
  EXPECT_EQ(flame->table().front(), cv::Vec3b(0, 0, 0));
  const cv::Vec3b hot = flame->table()[Colormap::kSize / 2];
  EXPECT_GT(hot[0], hot[2]);  // red over blue: a warm ramp
  auto unknown = Colormap::fromSpec("plaid");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().find("unknown colour map 'plaid'"), std::string::npos);
  auto lut = Colormap::parse("# ramp\n0 0 0 0\n0.5 255 0 0\n1 255 255 255\n", "ramp.lut");
  ASSERT_TRUE(lut.ok()) << lut.error();
  EXPECT_EQ(lut->table()[Colormap::kSize - 1], cv::Vec3b(255, 255, 255));
  cv::Mat img(1, 2, CV_16UC1);
  img.at<uint16_t>(0, 0) = 0;
  img.at<uint16_t>(0, 1) = 4095;
  cv::Mat rgb;
  lut->apply(img, 4095, rgb);
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 1), cv::Vec3b(255, 255, 255));
  struct Bad {
    const char* text;
    const char* needle;
  };
  for (const Bad& b : {Bad{"0 0 0 0\n", "at least two"}, Bad{"0 0 0\n1 1 1 1\n", "bad.lut:1: expected"},
                       Bad{"0 0 0 0\n0.5 300 0 0\n1 1 1 1\n", "bad.lut:2: R, G and B"},
                       Bad{"0 0 0 0\n0.6 1 1 1\n0.5 1 1 1\n1 1 1 1\n", "bad.lut:3: positions must increase"},
                       Bad{"0.1 0 0 0\n1 1 1 1\n", "first control point must be at 0"},
                       Bad{"0 0 0 0\n1.5 1 1 1\n", "bad.lut:2: position"}, Bad{"0 0 0 0 9\n1 1 1 1\n", "bad.lut:1"}}) {
    auto r = Colormap::parse(b.text, "bad.lut");
    ASSERT_FALSE(r.ok()) << b.text;
    EXPECT_NE(r.error().find(b.needle), std::string::npos) << r.error();
  }
}

// The MP4's frames go to ffmpeg as YUV 4:2:0 mapped straight from the intensities: each Y is the
// BT.601 limited-range luma of the RGB that apply() gives the pixel, each U and V the mean of its
// 2x2 pixels' chroma, and an odd size is padded with black (Y 16, U and V 128) on the right and at
// the bottom.
TEST(Colormap, Yuv420IsTheBt601LimitedRangeOfTheRgbMapAndPadsOddSizesWithBlack) {
  auto cm = Colormap::named("flame");
  ASSERT_TRUE(cm.ok());
  for (const cv::Size size : {cv::Size(40, 30), cv::Size(41, 31)}) {
    SCOPED_TRACE(std::to_string(size.width) + "x" + std::to_string(size.height));
    cv::Mat f(size, CV_16UC1);
    cv::randu(f, 0, 4096);
    cv::Mat rgb, yuv;
    cm->apply(f, 0, 4095, rgb);
    cm->applyYuv420(f, 0, 4095, yuv);
    const int pw = size.width + size.width % 2, ph = size.height + size.height % 2;
    ASSERT_EQ(yuv.type(), CV_8UC1);
    ASSERT_EQ(yuv.cols, pw);
    ASSERT_EQ(yuv.rows, ph * 3 / 2);
    const uint8_t* yp = yuv.ptr<uint8_t>();
    const uint8_t* up = yp + pw * ph;
    const uint8_t* vp = up + (pw / 2) * (ph / 2);
    auto at = [&](int x, int y) {
      return x < size.width && y < size.height ? cv::Vec3d(rgb.at<cv::Vec3b>(y, x)) : cv::Vec3d(0, 0, 0);
    };
    double worst = 0;
    for (int y = 0; y < ph; ++y)
      for (int x = 0; x < pw; ++x) {
        const cv::Vec3d c = at(x, y);
        const double luma = 16 + 219.0 / 255 * (0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]);
        worst = std::max(worst, std::abs(yp[y * pw + x] - luma));
        if (x >= size.width || y >= size.height) EXPECT_EQ(yp[y * pw + x], 16) << x << "," << y;
      }
    for (int y = 0; y < ph / 2; ++y)
      for (int x = 0; x < pw / 2; ++x) {
        cv::Vec3d mean(0, 0, 0);
        for (int k = 0; k < 4; ++k) mean += at(2 * x + k % 2, 2 * y + k / 2) / 4.0;
        const double u = 128 + 224.0 / 255 * (-0.168736 * mean[0] - 0.331264 * mean[1] + 0.5 * mean[2]);
        const double v = 128 + 224.0 / 255 * (0.5 * mean[0] - 0.418688 * mean[1] - 0.081312 * mean[2]);
        worst = std::max({worst, std::abs(up[y * (pw / 2) + x] - u), std::abs(vp[y * (pw / 2) + x] - v)});
      }
    EXPECT_LE(worst, 1.0);  // rounding of the table and of the 2x2 mean
  }
}

TEST(Spectrum, FindsTheFlickerAndMeasuresShapes) {
  std::vector<double> s10, s5;
  for (int i = 0; i < 400; ++i) {
    s10.push_back(std::sin(2 * M_PI * 10.0 * i / 40.0) + 0.1 * std::sin(1.3 * i * i));
    s5.push_back(std::sin(2 * M_PI * 5.0 * i / 40.0));
  }
  const Psd a = welch(s10, 40), b = welch(s5, 40);
  EXPECT_NEAR(dominantFrequency(a), 10.0, 0.3);
  EXPECT_NEAR(dominantFrequency(b), 5.0, 0.3);
  EXPECT_NEAR(spectralDistance(a, a), 0.0, 1e-12);
  EXPECT_GT(spectralDistance(a, b), 0.8);
  EXPECT_NEAR(autocorrelation(s5, 8), 1.0, 0.1);  // a whole period at 5 Hz, 40 fps
  EXPECT_NEAR(autocorrelation(s5, 4), -1.0, 0.1);
}

// The noise floor of the spectral distance at the paper's 100 frames: two runs of one process
// (damped 12 Hz oscillators, as a flame's parameters), 100 frames against 2000. With 64-sample
// Welch segments the 100-frame side averages two segments and scores far from 0 though nothing
// differs; welchSegmentFor(100) = 32 gives it five.
TEST(Spectrum, TheSegmentFollowsTheShorterSeriesAndLowersTheNoiseFloor) {
  EXPECT_EQ(welchSegmentFor(100), 32);
  EXPECT_EQ(welchSegmentFor(200), 64);
  EXPECT_EQ(welchSegmentFor(5000), 64);
  EXPECT_EQ(welchSegmentFor(40), 16);
  EXPECT_EQ(welchSegmentFor(10), 16);
  std::vector<double> d64, d32;
  uint64_t state = 12345;
  auto normal = [&state] {  // Box-Muller on a 64-bit LCG: deterministic, no library RNG
    auto u = [&state] {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return ((state >> 11) + 0.5) / 9007199254740992.0;
    };
    return std::sqrt(-2 * std::log(u())) * std::cos(2 * M_PI * u());
  };
  for (int trial = 0; trial < 26; ++trial) {
    const double r = 0.85, th = 2 * M_PI * (10.0 + 0.2 * trial) / 40.0;
    auto run = [&](int n) {
      std::vector<double> x(static_cast<size_t>(n + 200), 0.0);
      for (size_t t = 2; t < x.size(); ++t) x[t] = 2 * r * std::cos(th) * x[t - 1] - r * r * x[t - 2] + normal();
      return std::vector<double>(x.begin() + 200, x.end());
    };
    const auto shortRun = run(100), longRun = run(2000);
    d64.push_back(spectralDistance(welch(shortRun, 40, 64), welch(longRun, 40, 64)));
    d32.push_back(spectralDistance(welch(shortRun, 40, 32), welch(longRun, 40, 32)));
  }
  std::sort(d64.begin(), d64.end());
  std::sort(d32.begin(), d32.end());
  const double m64 = 0.5 * (d64[12] + d64[13]), m32 = 0.5 * (d32[12] + d32[13]);
  std::printf(
      "median spectral distance between 100 and 2000 frames of one process: %.3f with 64-sample segments, "
      "%.3f with 32\n",
      m64, m32);
  EXPECT_LT(m32, m64);
  EXPECT_LT(m32, 0.2);
}

// The curves both front ends draw (flamectl's PNGs and the studio's charts): the spectra without the DC bin,
// the synthesized light cut to the input's span, held-out iterations without a figure left out.
TEST(Plots, TheCurvesAreWhatThePlotsDrawOfTheSeries) {
  EvaluationSeries s;
  s.fps = 40;
  s.welchSegment = 32;
  s.names = {"a", "b"};
  s.fitted.resize(200, 2);
  s.synthesized.resize(2000, 2);
  for (int t = 0; t < 2000; ++t) {
    const double v = std::sin(2 * M_PI * 10.0 * t / 40.0) + 0.1 * std::cos(0.37 * t * t);
    if (t < 200) s.fitted.row(t) << v, 2 * v;
    s.synthesized.row(t) << v, 3 * v;
    if (t < 200) s.inputLight.push_back(1000 + t);
    s.synthesizedLight.push_back(2000 + t);
  }
  const auto spectra = spectrumCurves(s, 0);
  for (const PlotCurve& c : spectra) {
    ASSERT_EQ(c.x.size(), 16u);
    ASSERT_EQ(c.y.size(), 16u);
    EXPECT_DOUBLE_EQ(c.x[0], 40.0 / 32);
    const auto peak = std::max_element(c.y.begin(), c.y.end()) - c.y.begin();
    EXPECT_DOUBLE_EQ(c.x[static_cast<std::size_t>(peak)], 10.0);
  }
  const Psd psd = welch(std::vector<double>(s.fitted.col(0).data(), s.fitted.col(0).data() + 200), 40, 32);
  EXPECT_DOUBLE_EQ(spectra[0].y[3], std::log10(psd.power[4]));
  // Parameter b's synthesized power is 9/4 of its input's at every bin: 2 against 3 times the same series.
  const auto b = spectrumCurves(s, 1);
  EXPECT_NEAR(b[1].y[5] - b[0].y[5], std::log10(9.0 / 4.0), 0.05);
  EXPECT_TRUE(spectrumCurves(s, 2)[0].x.empty());

  const auto light = totalLightCurves(s);
  ASSERT_EQ(light[0].x.size(), 200u);
  ASSERT_EQ(light[1].x.size(), 200u);
  EXPECT_DOUBLE_EQ(light[0].x[199], 199 / 40.0);
  EXPECT_DOUBLE_EQ(light[1].y[199], 2199);

  s.trainingLogLikelihood = {-10, -5, -4};
  s.heldOutLogLikelihood = {std::numeric_limits<double>::quiet_NaN(), -2, -1.5};
  const auto em = emCurves(s);
  EXPECT_EQ(em[0].x, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(em[1].x, (std::vector<double>{2, 3}));
  EXPECT_EQ(em[1].y, (std::vector<double>{-2, -1.5}));
  s.method = "em-kalman";
  EXPECT_TRUE(hasEmHistory(s));
  s.method = "least-squares";
  EXPECT_FALSE(hasEmHistory(s));

  RealismReport r;
  r.params.resize(2);
  r.params[0].fitted.stdev = 2, r.params[0].synthesized.stdev = 3;
  r.params[1].fitted.stdev = 0, r.params[1].synthesized.stdev = 1;
  EXPECT_EQ(stdRatios(r), (std::vector<double>{1.5, 0.0}));
}

// The EM plot says when there is no EM history, in its rendered title: the title strip of a
// least-squares process's plot differs from an EM process's with the same numbers, the curves do not.
TEST(Plots, TheLogLikelihoodPlotOfLeastSquaresIsTitledAsHavingNoEmIterations) {
  EvaluationSeries s;
  s.names = {"a"};
  s.fitted = Eigen::MatrixXd::Random(64, 1);
  s.synthesized = Eigen::MatrixXd::Random(64, 1);
  s.inputLight.assign(64, 1.0);
  s.synthesizedLight.assign(64, 1.0);
  s.trainingLogLikelihood = {-3};
  RealismReport r;
  r.params.resize(1);
  const std::string dir = test::scratchDir();
  cv::Mat plot[2];
  for (int k = 0; k < 2; ++k) {
    s.method = k == 0 ? "em-kalman" : "least-squares";
    const std::string out = dir + "/" + s.method;
    fs::create_directories(out);
    ASSERT_TRUE(writePlots(s, r, out).ok());
    plot[k] = cv::imread(out + "/em_log_likelihood.png", cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(plot[k].cols, 900);
  }
  const cv::Rect title(0, 0, 900, 26), below(0, 30, 900, 470);
  EXPECT_GT(cv::countNonZero(plot[0](title) != plot[1](title)), 100);
  EXPECT_EQ(cv::countNonZero(plot[0](below) != plot[1](below)), 0);
  // The new title is wider: least squares' "Training: no EM iterations (least-squares)".
  auto inkWidth = [](const cv::Mat& strip) {
    int left = strip.cols, right = -1;
    for (int y = 0; y < strip.rows; ++y)
      for (int x = 0; x < strip.cols / 2; ++x)
        if (strip.at<uint8_t>(y, x) < 128) left = std::min(left, x), right = std::max(right, x);
    return right - left + 1;
  };
  EXPECT_GT(inkWidth(plot[1](title)), inkWidth(plot[0](title)) + 50);
}

TEST(Synthesizer, SameSeedSameFlameOtherSeedOtherFlame) {
  const Learned& l = learned();
  ASSERT_TRUE(Synthesizer::check(l.model, l.process).ok());
  Synthesizer a(l.model, l.process, 7), b(l.model, l.process, 7), c(l.model, l.process, 8);
  cv::Mat fa, fb, fc;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(a.next(fa).ok());
    ASSERT_TRUE(b.next(fb).ok());
    ASSERT_TRUE(c.next(fc).ok());
  }
  EXPECT_EQ(fa.type(), CV_16UC1);
  EXPECT_EQ(fa.cols, l.model.width());
  EXPECT_EQ(cv::norm(fa, fb, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(fa, fc, cv::NORM_INF), 0.0);
  double mx = 0;
  cv::minMaxLoc(fa, nullptr, &mx);
  EXPECT_GT(mx, 100);  // a visible flame, not a black frame
  EXPECT_LE(mx, 4095);
}

TEST(Synthesizer, StaysFiniteAndBoundedFor200000Steps) {
  const Learned& l = learned();
  Synthesizer s(l.model, l.process, 3);
  Eigen::VectorXd lo = l.model.params().colwise().minCoeff(), hi = l.model.params().colwise().maxCoeff();
  Eigen::VectorXd span = hi - lo;
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const Eigen::VectorXd& x = s.step();
    ASSERT_TRUE(x.allFinite()) << "step " << i;
    for (int k = 0; k < x.size(); ++k)
      worst = std::max(worst, std::max(x[k] - hi[k], lo[k] - x[k]) / std::max(span[k], 1e-9));
  }
  std::cout << "200000 steps: furthest excursion beyond the fitted range " << worst << " ranges\n";
  EXPECT_LT(worst, 10.0);
}

TEST(Synthesizer, IntensityScaleBrightensAndManipulationCanChangeWhileRunning) {
  const Learned& l = learned();
  Synthesizer a(l.model, l.process, 5), b(l.model, l.process, 5);
  Manipulation m;
  m.intensityScale = 0.5;
  b.setManipulation(m);
  cv::Mat fa, fb;
  ASSERT_TRUE(a.next(fa).ok());
  ASSERT_TRUE(b.next(fb).ok());
  EXPECT_NEAR(cv::sum(fb)[0] / cv::sum(fa)[0], 0.5, 0.02);
  m = {};
  m.heightScale = 1.5;
  b.setManipulation(m);
  Eigen::VectorXd xa, xb;
  ASSERT_TRUE(a.next(fa, &xa).ok());
  ASSERT_TRUE(b.next(fb, &xb).ok());
  EXPECT_NEAR(xb[0], 1.5 * xa[0], 1e-9);
}

TEST(Synthesizer, MismatchedProcessIsRefused) {
  const Learned& l = learned();
  learning::ArProcess wrong(2, 5);
  Status st = Synthesizer::check(l.model, wrong);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().find("5 dimensions"), std::string::npos);
  model::FlameModel bare = l.model;
  bare.dynamics().reset();
  auto p = processOf(bare, "m.flmodel");
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().find("no learned dynamics"), std::string::npos);
}

TEST(FrameOutput, Mp4IsH264WithEveryFrameAndTheRate) {
  if (!test::haveProgram("ffmpeg") || !test::haveProgram("ffprobe")) GTEST_SKIP() << "ffmpeg not installed";
  std::string dir = test::scratchDir();
  auto cm = Colormap::named("flame");
  OutputOptions oo;
  oo.width = 64;
  oo.height = 48;
  oo.fps = 40;
  FrameOutput out;
  ASSERT_TRUE(out.open(dir + "/a.mp4", oo, *cm).ok());
  cv::Mat f(48, 64, CV_16UC1);
  for (int i = 0; i < 30; ++i) {
    cv::randu(f, 0, 4096);
    ASSERT_TRUE(out.write(f).ok());
  }
  EXPECT_FALSE(fs::exists(dir + "/a.mp4"));  // still under its temporary name
  ASSERT_TRUE(out.close().ok());
  auto probe =
      test::run({"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                 "stream=codec_name,width,height,r_frame_rate,nb_read_frames,pix_fmt", "-of", "json", dir + "/a.mp4"});
  ASSERT_EQ(probe.exitCode, 0) << probe.err;
  auto j = nlohmann::json::parse(probe.out)["streams"][0];
  EXPECT_EQ(j["codec_name"], "h264");
  EXPECT_EQ(j["width"], 64);
  EXPECT_EQ(j["height"], 48);
  EXPECT_EQ(j["r_frame_rate"], "40/1");
  EXPECT_EQ(j["nb_read_frames"], "30");
  EXPECT_EQ(j["pix_fmt"], "yuv420p");
  EXPECT_TRUE(fs::directory_iterator(dir) != fs::directory_iterator());
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "a.mp4");  // no leftovers
}

// What ffmpeg decodes from the MP4 is the colour map's RGB (as a PNG export holds it) up to the
// coding's loss: the YUV handed to it is read as meant, with no shift of range or matrix.
TEST(FrameOutput, TheMp4DecodesToTheColoursOfThePngExport) {
  if (!test::haveProgram("ffmpeg")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string dir = test::scratchDir();
  auto cm = Colormap::named("flame");
  OutputOptions oo;
  oo.width = 96;
  oo.height = 64;
  oo.fps = 25;
  // A smooth flame-like ramp (the coder keeps smooth images almost exactly), the same every frame.
  cv::Mat f(64, 96, CV_16UC1);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) f.at<uint16_t>(y, x) = static_cast<uint16_t>(4095.0 * x / (f.cols - 1));
  for (const char* name : {"/v.mp4", "/pngs"}) {
    FrameOutput out;
    ASSERT_TRUE(out.open(dir + name, oo, *cm).ok());
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(out.write(f).ok());
    ASSERT_TRUE(out.close().ok());
  }
  const std::vector<cv::Mat> decoded = test::decodeVideoFrames(dir + "/v.mp4", dir + "/decoded");
  ASSERT_EQ(decoded.size(), 5u);
  const cv::Mat png = cv::imread(dir + "/pngs/frame_000004.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  cv::Mat diff;
  cv::absdiff(decoded.back(), png, diff);
  const cv::Scalar mean = cv::mean(diff);
  for (int c = 0; c < 3; ++c) EXPECT_LT(mean[c], 3.0) << "channel " << c;
}

// ffmpeg ending while frames still come (killed here; a crash or a full disk alike): the export
// fails with one line naming the video, from write() or at the latest close(), and leaves nothing
// behind, neither the video nor its temporary or log.
TEST(VideoEncoder, FfmpegEndingMidwayIsOneErrorNamingTheVideoAndLeavesNothing) {
  if (!test::haveProgram("ffmpeg")) GTEST_SKIP() << "ffmpeg not installed";
  const std::string dir = test::scratchDir();
  for (const auto input : {VideoEncoder::Input::Yuv420, VideoEncoder::Input::Rgb24}) {
    const bool yuv = input == VideoEncoder::Input::Yuv420;
    SCOPED_TRACE(yuv ? "yuv420" : "rgb24");
    const std::string path = dir + (yuv ? "/y.mp4" : "/r.mp4");
    VideoEncoder enc;
    ASSERT_TRUE(enc.open(path, 64, 48, 25, "ultrafast", "", input).ok());
    cv::Mat frame = yuv ? cv::Mat(72, 64, CV_8UC1) : cv::Mat(48, 64, CV_8UC3);
    cv::randu(frame, 0, 256);
    for (int i = 0; i < 10; ++i) ASSERT_TRUE(enc.write(frame).ok());
    ASSERT_GT(enc.ffmpegPid(), 0);
    ASSERT_EQ(kill(enc.ffmpegPid(), SIGKILL), 0);
    // The writer thread finds the pipe broken at its next frame; until then write() may succeed.
    Status st;
    for (int i = 0; i < 100000 && st; ++i) st = enc.write(frame);
    if (st) st = enc.close();
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.error().find(path + ": ffmpeg failed"), std::string::npos) << st.error();
    EXPECT_EQ(st.error().find('\n'), std::string::npos) << st.error();
    EXPECT_FALSE(enc.close().ok());  // closed already: nothing to rename
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(path + ".partial.mp4"));
    EXPECT_FALSE(fs::exists(path + ".ffmpeg.log"));
  }
}

TEST(FrameOutput, RecordingAndPngFolderAndAbort) {
  std::string dir = test::scratchDir();
  auto cm = Colormap::named("gray");
  OutputOptions oo;
  oo.width = 20;
  oo.height = 10;
  oo.fps = 25;
  cv::Mat f(10, 20, CV_16UC1, cv::Scalar(4095));
  {
    FrameOutput out;
    ASSERT_TRUE(out.open(dir + "/s.flrec", oo, *cm).ok());
    for (int i = 0; i < 4; ++i) ASSERT_TRUE(out.write(f).ok());
    ASSERT_TRUE(out.close().ok());
  }
  auto rec = capture::RecordingReader::open(dir + "/s.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->size(), 4u);
  EXPECT_EQ((*rec)->fps(), 25.0);
  {
    FrameOutput out;
    ASSERT_TRUE(out.open(dir + "/pngs", oo, *cm).ok());
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(out.write(f).ok());
    ASSERT_TRUE(out.close().ok());
  }
  cv::Mat png = cv::imread(dir + "/pngs/frame_000002.png");
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255));
  {
    FrameOutput out;
    ASSERT_TRUE(out.open(dir + "/gone.flrec", oo, *cm).ok());
    ASSERT_TRUE(out.write(f).ok());
  }  // destroyed without close(): nothing may remain
  EXPECT_FALSE(fs::exists(dir + "/gone.flrec"));
  EXPECT_FALSE(fs::exists(dir + "/gone.flrec.partial"));
  FrameOutput again;
  Status st = again.open(dir + "/s.flrec", oo, *cm);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().find("already exists"), std::string::npos);
}

TEST(DisplayMapping, ParsesEverySpellingAndRefusesBadOnesNamingTheOption) {
  auto a = synthesis::DisplayMapping::parse("auto");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->mode, synthesis::DisplayMapping::Mode::Auto);
  auto b = synthesis::DisplayMapping::parse("absolute");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->spec(), "absolute");
  auto c = synthesis::DisplayMapping::parse("12.5,900");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->low, 12.5);
  EXPECT_EQ(c->high, 900.0);
  EXPECT_EQ(c->spec(), "12.5,900");
  for (const char* bad : {"", "Auto", "900", "900,12", "0,0", "-1,5", "0,65536", "1,2,3", "a,b", "1,inf", "nan,3"}) {
    auto r = synthesis::DisplayMapping::parse(bad, "--display");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().rfind("--display: ", 0), 0u) << r.error();
  }
}

TEST(DisplayMapping, AutoStretchesToTheRobustPeakAboveAFewHotPixels) {
  // A dim flame (peak 800 of 4095) on black, with 5 hot pixels at full scale out of 128 x 128.
  cv::Mat frame(128, 128, CV_16UC1, cv::Scalar(0));
  cv::circle(frame, {64, 80}, 20, cv::Scalar(600), cv::FILLED);
  cv::circle(frame, {64, 80}, 8, cv::Scalar(800), cv::FILLED);
  for (int k = 0; k < 5; ++k) frame.at<uint16_t>(5, 10 + 20 * k) = 4095;
  const auto r = synthesis::DisplayMapping{}.resolved({frame}, 12);
  EXPECT_EQ(r.low, 0.0);
  EXPECT_EQ(r.high, 800.0);  // the flame's peak, not the hot pixels' 4095
  const auto abs = synthesis::DisplayMapping{synthesis::DisplayMapping::Mode::Absolute}.resolved({frame}, 12);
  EXPECT_EQ(abs.high, 4095.0);
  // All black: nothing to stretch, the absolute range.
  EXPECT_EQ(synthesis::DisplayMapping{}.resolved({cv::Mat(8, 8, CV_16UC1, cv::Scalar(0))}, 12).high, 4095.0);
  // Through the range, the peak is the colour map's last entry; absolute leaves it at a fifth.
  auto gray = synthesis::Colormap::named("gray");
  ASSERT_TRUE(gray.ok());
  cv::Mat rgb;
  gray->apply(frame, r.low, r.high, rgb);
  EXPECT_EQ(rgb.at<cv::Vec3b>(80, 64)[0], 255);
  gray->apply(frame, 4095.0, rgb);
  EXPECT_LT(rgb.at<cv::Vec3b>(80, 64)[0], 60);
}
