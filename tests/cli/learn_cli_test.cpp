// End-to-end tests of `flamectl learn`: series → ARP.json, predictions CSV, --model, and every bad input.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/learning/ArProcess.h"
#include "core/learning/TimeSeries.h"
#include "core/model/FlameModel.h"
#include "core/model/FrameStream.h"
#include "core/model/ModelFile.h"
#include "support/TestSupport.h"
#include "tests/core/model/SyntheticFlame.h"

using flame::learning::ArProcess;
using flame::learning::TimeSeries;
using flame::test::runFlamectl;

namespace {

// A noisy 3-dimensional AR(2) with a 4 Hz oscillation at 40 fps in its first dimension.
TimeSeries makeSeries(int rows, const std::vector<std::string>& names = {"a", "b", "c"}) {
  ArProcess p(2, 3);
  const double r = 0.95, th = 2 * M_PI * 4.0 / 40.0;
  p.A(1).diagonal() << 2 * r * std::cos(th), 0.6, 0.3;
  p.A(2).diagonal() << -r * r, 0.1, 0.2;
  p.A(1)(1, 0) = 0.1;
  p.d << 1.0, 2.0, -1.0;
  p.B = Eigen::Vector3d(0.3, 0.2, 0.4).asDiagonal();
  p.observationNoise = Eigen::Vector3d(0.02, 0.02, 0.02).asDiagonal();
  TimeSeries ts;
  ts.columns = names;
  ts.values = p.sample(rows, 5, true);
  return ts;
}

}  // namespace

TEST(LearnCli, LearnsScoresAndPredicts) {
  const std::string dir = flame::test::scratchDir();
  ASSERT_TRUE(makeSeries(300).writeCsv(dir + "/x.csv").ok());
  auto r = runFlamectl({"learn", "--series", dir + "/x.csv", "--out", dir + "/ARP.json", "--fps", "40"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::cout << r.out;
  EXPECT_NE(r.out.find("iteration   1"), std::string::npos);
  EXPECT_NE(r.out.find("held-out one-step RMSE"), std::string::npos);
  EXPECT_NE(r.out.find("spectral radius"), std::string::npos);
  EXPECT_NE(r.out.find("dominant frequency"), std::string::npos);
  auto p = ArProcess::load(dir + "/ARP.json");
  ASSERT_TRUE(p.ok()) << p.error();
  EXPECT_EQ(p->order(), 2);
  EXPECT_EQ(p->method, "em-kalman");
  EXPECT_NEAR(p->dominantFrequency(40.0), 4.0, 0.5);

  auto pr =
      runFlamectl({"learn", "--series", dir + "/x.csv", "--predict", dir + "/ARP.json", "--out", dir + "/pred.csv"});
  ASSERT_EQ(pr.exitCode, 0) << pr.err;
  std::ifstream in(dir + "/pred.csv");
  std::string header, l1, l2, l3;
  std::getline(in, header);
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  EXPECT_EQ(header, "a,b,c");
  EXPECT_EQ(l1, ",,");
  EXPECT_EQ(l2, ",,");
  EXPECT_NE(l3, ",,");
}

TEST(LearnCli, JsonSummaryForEveryMethod) {
  const std::string dir = flame::test::scratchDir();
  ASSERT_TRUE(makeSeries(200).writeCsv(dir + "/x.csv").ok());
  for (const std::string method : {"em-kalman", "em-condensation", "least-squares"}) {
    auto r = runFlamectl({"learn", "--series", dir + "/x.csv", "--out", dir + "/" + method + ".json", "--method",
                          method, "--particles", "50", "--max-iter", "15", "--seed", "3", "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    auto j = nlohmann::json::parse(r.out, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << r.out;
    EXPECT_EQ(j["method"], method);
    EXPECT_EQ(j["held_out_rows"], 40);
    EXPECT_TRUE(j["held_out"]["one_step_rmse"].is_number());
    EXPECT_TRUE(j["held_out"]["log_likelihood"].is_number());
    EXPECT_LT(j["spectral_radius"].get<double>(), 1.0);
    EXPECT_TRUE(j["dominant_frequency_hz"].is_number());
    EXPECT_GE(j["log_likelihood"].size(), 1u);
    std::printf("%s: held-out RMSE %.4f, LL %.3f, radius %.3f, %.2f Hz, %d iterations\n", method.c_str(),
                j["held_out"]["one_step_rmse"].get<double>(), j["held_out"]["log_likelihood"].get<double>(),
                j["spectral_radius"].get<double>(), j["dominant_frequency_hz"].get<double>(),
                j["iterations"].get<int>());
  }
}

TEST(LearnCli, StoresDynamicsInTheModel) {
  // A real model folder (read and written by ModelFile only): 60 frames of the procedural flame.
  const std::string dir = flame::test::scratchDir();
  const std::string model = dir + "/M.flmodel";
  flame::test::SyntheticFlame gen;
  flame::model::MatFrameStream stream(gen.frames(0, 60), 12, "synthetic");
  flame::model::ModelOptions o;
  o.gridWidth = 32;
  o.gridHeight = 64;
  o.np = o.nw = 4;
  o.ne = 3;
  o.refine = 0;
  auto fitted = flame::model::FlameModel::fit(stream, o);
  ASSERT_TRUE(fitted) << fitted.error();
  fitted->source().recording = "synthetic";
  fitted->source().fps = 30.0;
  ASSERT_TRUE(flame::model::ModelFile::save(*fitted, model));
  auto before = flame::model::ModelFile::load(model);
  ASSERT_TRUE(before) << before.error();
  auto r = runFlamectl({"learn", "--model", model, "--order", "1", "--method", "least-squares", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto back = flame::model::ModelFile::load(model);
  ASSERT_TRUE(back) << back.error();
  ASSERT_TRUE(back->dynamics().has_value());
  EXPECT_EQ(back->dynamics()->dim(), fitted->paramCount());
  EXPECT_EQ(back->dynamics()->columns.front(), "height");
  EXPECT_EQ(back->params(), before->params()) << "the parameters are kept as they were";
  EXPECT_EQ(back->source().recording, "synthetic");
  auto j = nlohmann::json::parse(flame::test::readFile(model + "/model.json"), nullptr, false);
  ASSERT_TRUE(j["dynamics"].is_object());
  EXPECT_EQ(j["dynamics"]["dim"], fitted->paramCount());
  auto s = nlohmann::json::parse(r.out, nullptr, false);
  EXPECT_EQ(s["fps"], 30.0);
  EXPECT_EQ(s["held_out_rows"], 12);
  // The defaults (the studio's too): K chosen among 2, 3 and 4 by cross-validation, toward the light target.
  auto d = runFlamectl({"learn", "--model", model, "--json"});
  ASSERT_EQ(d.exitCode, 0) << d.err;
  auto dj = nlohmann::json::parse(d.out, nullptr, false);
  ASSERT_TRUE(dj["regularisation"]["order_choice"].is_array()) << d.out;
  std::vector<int> orders;
  for (const auto& c : dj["regularisation"]["order_choice"]) orders.push_back(c["order"].get<int>());
  EXPECT_EQ(orders, (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(dj["regularisation"]["target"], "light");
  EXPECT_GE(dj["order"].get<int>(), 2);
  EXPECT_LE(dj["order"].get<int>(), 4);
  // Plain ML cannot choose: it learns at K = 2, with no choice stored.
  auto ml = runFlamectl({"learn", "--model", model, "--regularisation", "none", "--json"});
  ASSERT_EQ(ml.exitCode, 0) << ml.err;
  auto mj = nlohmann::json::parse(ml.out, nullptr, false);
  EXPECT_EQ(mj["order"], 2);
  EXPECT_FALSE(mj["regularisation"].contains("order_choice")) << ml.out;
  // A folder that is not a model is refused naming it; nothing is written into it.
  const std::string fake = dir + "/fake.flmodel";
  std::filesystem::create_directories(fake);
  flame::test::writeFile(fake + "/model.json", R"({"name": "candle", "fps": 30, "dynamics": null})");
  auto bad = runFlamectl({"learn", "--model", fake, "--order", "1"});
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("fake.flmodel/model.json"), std::string::npos) << bad.err;
  EXPECT_EQ(flame::test::readFile(fake + "/model.json"), R"({"name": "candle", "fps": 30, "dynamics": null})");
}

TEST(LearnCli, BadInputsNameTheFileOrOption) {
  const std::string dir = flame::test::scratchDir();
  ASSERT_TRUE(makeSeries(120).writeCsv(dir + "/x.csv").ok());
  flame::test::writeFile(dir + "/ragged.csv", "a,b\n1,2\n3\n4,5\n");
  flame::test::writeFile(dir + "/word.csv", "a,b\n1,2\n3,x\n4,5\n");
  flame::test::writeFile(dir + "/empty.csv", "");
  flame::test::writeFile(dir + "/one.csv", "a,b\n1,2\n");
  std::string constant = "a,b\n";
  for (int t = 0; t < 60; ++t) constant += std::to_string(t % 7) + ",5\n";
  flame::test::writeFile(dir + "/const.csv", constant);
  flame::test::writeFile(dir + "/bad.json", "{\"order\": 1}");
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string expect;
  };
  const std::string x = dir + "/x.csv", out = dir + "/o.json";
  const Case cases[] = {
      {{"--series", dir + "/ragged.csv", "--out", out}, 1, "ragged.csv:3"},
      {{"--series", dir + "/word.csv", "--out", out}, 1, "word.csv:3: column 'b'"},
      {{"--series", dir + "/empty.csv", "--out", out}, 1, "empty.csv: empty file"},
      {{"--series", dir + "/one.csv", "--out", out}, 1, "one.csv: 1 data row"},
      {{"--series", dir + "/const.csv", "--out", out}, 1, "'b' is constant"},
      {{"--series", dir + "/missing.csv", "--out", out}, 1, "missing.csv: cannot open"},
      {{"--series", x, "--out", out, "--method", "magic"}, 2, "--method"},
      {{"--series", x, "--out", out, "--order", "0"}, 2, "--order"},
      {{"--series", x, "--out", out, "--order", "four"}, 2, "--order: must be auto or a whole number"},
      {{"--series", x, "--out", out, "--order", "2.5"}, 2, "--order: must be auto or a whole number"},
      {{"--series", x, "--out", out, "--target", "colour"}, 2, "--target: unknown value 'colour'"},
      {{"--series", x, "--out", out, "--particles", "1"}, 2, "--particles"},
      {{"--series", x, "--out", out, "--max-iter", "0"}, 2, "--max-iter"},
      {{"--series", x, "--out", out, "--patience", "-1"}, 2, "--patience: must be"},
      {{"--series", x, "--out", out, "--holdout", "0.95"}, 2, "--holdout"},
      {{"--series", x, "--out", out, "--fps", "0"}, 2, "--fps"},
      {{"--series", x}, 2, "--out"},
      {{"--out", out}, 2, "--series"},
      {{"--series", x, "--predict", dir + "/bad.json", "--out", dir + "/p.csv"}, 1, "bad.json: missing key"},
      {{"--series", dir + "/one.csv", "--out", out, "--model", dir}, 2, "exactly one"},
      {{"--model", dir + "/none.flmodel"}, 1, "none.flmodel: not a model folder"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args{"learn"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    auto r = runFlamectl(args);
    EXPECT_EQ(r.exitCode, c.code) << c.expect << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
  }
}
