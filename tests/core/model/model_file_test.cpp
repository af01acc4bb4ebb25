// Tests of the .flmodel folder: round trip, atomic replace, every missing or inconsistent file, and a mutation fuzz of
// the loader.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <random>

#include "core/model/FlameModel.h"
#include "core/model/ModelFile.h"
#include "support/TestSupport.h"
#include "tests/core/model/SyntheticFlame.h"

using namespace flame::model;
namespace fs = std::filesystem;

namespace {

const FlameModel& smallModel() {
  static const FlameModel model = [] {
    flame::test::SyntheticFlame gen;
    MatFrameStream stream(gen.frames(0, 12), 12, "synthetic.flrec", {5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16});
    ModelOptions o;
    o.gridWidth = 32;
    o.gridHeight = 64;
    o.ne = 3;
    auto m = FlameModel::fit(stream, o);
    EXPECT_TRUE(m) << m.error();
    FlameModel fitted = std::move(*m);
    fitted.source().recording = "synthetic.flrec";
    fitted.source().firstIndex = 0;
    fitted.source().lastIndex = 11;
    return fitted;
  }();
  return model;
}

/// A process over the small model's parameters, as a learner would leave it.
flame::learning::ArProcess someProcess(int order, double a) {
  flame::learning::ArProcess p(order, smallModel().paramCount());
  p.A(1).diagonal().setConstant(a);
  p.mean = smallModel().params().colwise().mean().transpose();
  p.stdev = Eigen::VectorXd::Ones(p.dim());
  p.method = "test";
  p.columns = smallModel().paramNames();
  return p;
}

std::string saved(const std::string& tag) {
  const std::string dir = flame::test::scratchDir(tag) + "/m.flmodel";
  flame::Status s = ModelFile::save(smallModel(), dir);
  EXPECT_TRUE(s) << s.error();
  return dir;
}

void expectLoadError(const std::string& dir, const std::string& needle) {
  auto r = ModelFile::load(dir);
  ASSERT_FALSE(r) << "loaded a broken model";
  EXPECT_NE(r.error().find(needle), std::string::npos) << r.error();
}

}  // namespace

TEST(ModelFile, RoundTripKeepsEverything) {
  FlameModel m = smallModel();
  m.dynamics() = someProcess(2, 0.5);
  const std::string dir = flame::test::scratchDir() + "/m.flmodel";
  ASSERT_TRUE(ModelFile::save(m, dir));
  for (const char* f : {"model.json", "mean.tif", "eigenflames.tif", "params.csv"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  EXPECT_EQ(flame::test::readFile(dir + "/params.csv").substr(0, 30), "frame_id,height,path_0,path_1,");
  auto back = ModelFile::load(dir);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->frameIds(), m.frameIds());
  EXPECT_LT((back->params() - m.params()).cwiseAbs().maxCoeff(), 1e-6 * m.params().cwiseAbs().maxCoeff());
  ASSERT_TRUE(back->dynamics().has_value());
  EXPECT_EQ(back->dynamics()->order(), 2);
  EXPECT_EQ(back->dynamics()->method, "test");
  EXPECT_EQ(back->dynamics()->A(1), m.dynamics()->A(1));
  EXPECT_EQ(back->dynamics()->columns, m.paramNames());
  EXPECT_EQ(back->source().recording, "synthetic.flrec");
  EXPECT_EQ(back->workScale(), m.workScale());
  const Eigen::VectorXd x = m.params().row(4).transpose();
  cv::Mat a = m.render(x), b = back->render(x);
  EXPECT_LT(cv::norm(a, b, cv::NORM_INF), 1e-2);
}

TEST(ModelFile, RefusesToOverwriteUnlessAskedAndReplacesWhole) {
  const std::string dir = saved("a");
  flame::Status s = ModelFile::save(smallModel(), dir);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().find("already exists"), std::string::npos);
  FlameModel m = smallModel();
  m.dynamics() = someProcess(1, 0.25);
  ASSERT_TRUE(ModelFile::save(m, dir, true));
  auto back = ModelFile::load(dir);
  ASSERT_TRUE(back) << back.error();
  ASSERT_TRUE(back->dynamics().has_value());
  EXPECT_EQ(back->dynamics()->order(), 1);
  EXPECT_DOUBLE_EQ(back->dynamics()->A(1)(0, 0), 0.25);
  for (const auto& e : fs::directory_iterator(fs::path(dir).parent_path()))
    EXPECT_EQ(e.path().filename(), "m.flmodel") << "left behind: " << e.path();
}

TEST(ModelFile, OverwriteReplacesOnlyAModelFolder) {
  const std::string dir = flame::test::scratchDir() + "/P1";
  fs::create_directories(dir + "/sub");
  flame::test::writeFile(dir + "/notes.txt", "my notes");
  flame::test::writeFile(dir + "/sub/data.bin", "data");
  flame::Status s = ModelFile::save(smallModel(), dir, true);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error(), dir + ": is a folder holding notes.txt and 1 more, not a model folder; it was not replaced");
  EXPECT_EQ(flame::test::readFile(dir + "/notes.txt"), "my notes");
  EXPECT_EQ(flame::test::readFile(dir + "/sub/data.bin"), "data");
}

TEST(ModelFile, ParamsOfAMillionFramesAreWithinTheReadLimit) {
  // The widest row params.csv writes: a 7-digit frame id and 26 cells of %.9g at their longest.
  const std::size_t row = std::string("9999999").size() + 26 * std::string(",-1.23456789e-100").size() + 1;
  const std::size_t header = 400;
  EXPECT_GE(ModelFile::maxParamsBytes(1000000, 26), header + 1000000 * row);
  // A file far larger than its rows can be is not read: 200 frames' worth is a few MB at most.
  EXPECT_LT(ModelFile::maxParamsBytes(200, 26), std::size_t{4} << 20);
}

TEST(ModelFile, NonRegularFilesAreRefusedUnread) {
  const std::string dir = saved("fifo");
  fs::remove(dir + "/params.csv");
  fs::create_symlink("/dev/zero", dir + "/params.csv");
  expectLoadError(dir, "params.csv: is not a regular file");
  fs::remove(dir + "/model.json");
  fs::create_directory(dir + "/model.json");
  expectLoadError(dir, "model.json: is a folder, not a file");
}

TEST(ModelFile, MissingFolderOrFileIsNamed) {
  expectLoadError(flame::test::scratchDir() + "/none.flmodel", "none.flmodel: not a model folder");
  for (const char* f : {"model.json", "mean.tif", "eigenflames.tif", "params.csv"}) {
    const std::string dir = saved(f);
    fs::remove(dir + "/" + f);
    expectLoadError(dir, std::string(f) + ": missing");
  }
}

// What a front end reads to know what a model holds: model.json alone, its errors as load()'s.
TEST(ModelFile, TheDescriptionIsModelJsonAloneWithLoadsErrors) {
  FlameModel m = smallModel();
  m.dynamics() = someProcess(2, 0.5);
  const std::string dir = flame::test::scratchDir() + "/d.flmodel";
  ASSERT_TRUE(ModelFile::save(m, dir));
  for (const char* f : {"mean.tif", "eigenflames.tif", "params.csv"}) fs::remove(dir + "/" + f);
  auto d = ModelFile::loadDescription(dir);
  ASSERT_TRUE(d) << d.error();
  EXPECT_EQ(d->paramNames(), m.paramNames());
  ASSERT_TRUE(d->dynamics().has_value());
  EXPECT_EQ(d->dynamics()->A(1), m.dynamics()->A(1));
  EXPECT_FALSE(d->colour().has_value());
  EXPECT_FALSE(ModelFile::load(dir)) << "load() still needs the images";
  auto none = ModelFile::loadDescription(flame::test::scratchDir() + "/none.flmodel");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().find("none.flmodel: not a model folder"), std::string::npos) << none.error();
  flame::test::writeFile(dir + "/model.json", "{ not json");
  auto broken = ModelFile::loadDescription(dir);
  ASSERT_FALSE(broken);
  EXPECT_NE(broken.error().find("model.json"), std::string::npos) << broken.error();
}

TEST(ModelFile, InconsistentFilesAreNamed) {
  {
    const std::string dir = saved("pages");
    std::vector<cv::Mat> two(2, cv::Mat::zeros(64, 32, CV_32F));
    ASSERT_TRUE(ModelFile::writePages(dir + "/eigenflames.tif", two));
    expectLoadError(dir, "eigenflames.tif: holds 2 pages but model.json announces 3");
  }
  {
    const std::string dir = saved("grid");
    ASSERT_TRUE(ModelFile::writePages(dir + "/mean.tif", {cv::Mat::zeros(60, 32, CV_32F)}));
    expectLoadError(dir, "mean.tif: page 0 is 32x60 but model.json's grid is 32x64");
  }
  {
    const std::string dir = saved("rows");
    std::string csv = flame::test::readFile(dir + "/params.csv");
    csv = csv.substr(0, csv.rfind('\n', csv.size() - 2) + 1);  // drop the last row
    flame::test::writeFile(dir + "/params.csv", csv);
    expectLoadError(dir, "params.csv: holds 11 frames but model.json says 12");
  }
  {
    const std::string dir = saved("header");
    std::string csv = flame::test::readFile(dir + "/params.csv");
    csv.replace(0, 8, "frame_no");
    flame::test::writeFile(dir + "/params.csv", csv);
    expectLoadError(dir, "params.csv: the header does not match model.json");
  }
  {
    const std::string dir = saved("cell");
    std::string csv = flame::test::readFile(dir + "/params.csv");
    const std::size_t p = csv.find('\n') + 1;
    csv.replace(csv.find(',', p) + 1, 1, "x");
    flame::test::writeFile(dir + "/params.csv", csv);
    expectLoadError(dir, "params.csv: line 2");
  }
  {
    const std::string dir = saved("json");
    flame::test::writeFile(dir + "/model.json", "{\"format\": \"flame-model\", ");
    expectLoadError(dir, "model.json: not valid JSON");
  }
  {
    const std::string dir = saved("version");
    auto j = nlohmann::json::parse(flame::test::readFile(dir + "/model.json"));
    j["format_version"] = 99;
    flame::test::writeFile(dir + "/model.json", j.dump());
    expectLoadError(dir, "model.json: format_version 99 is not supported");
  }
  {
    const std::string dir = saved("ne");
    auto j = nlohmann::json::parse(flame::test::readFile(dir + "/model.json"));
    j["config"]["ne"] = 4;
    flame::test::writeFile(dir + "/model.json", j.dump());
    expectLoadError(dir, "model.json: eigen.eigenvalues must list 4 numbers");
  }
  {
    const std::string dir = saved("axis");
    auto j = nlohmann::json::parse(flame::test::readFile(dir + "/model.json"));
    j["pose"]["axis"] = {0.0, -2.0};
    flame::test::writeFile(dir + "/model.json", j.dump());
    expectLoadError(dir, "model.json: pose.axis is not a unit vector");
  }
  {
    // #17 item 12: synth wrote a recording at this rate that info then refused.
    const std::string dir = saved("fps");
    auto j = nlohmann::json::parse(flame::test::readFile(dir + "/model.json"));
    j["fps"] = 1e300;
    flame::test::writeFile(dir + "/model.json", j.dump());
    expectLoadError(dir, "model.json: fps 1e+300 is more than 1000000 frames per second");
  }
  {
    const std::string dir = saved("notiff");
    flame::test::writeFile(dir + "/mean.tif", "not a tiff at all");
    expectLoadError(dir, "mean.tif: not a readable TIFF");
  }
}

// Random byte flips, truncations and insertions in each file: load() must answer with a value or
// an error, never crash or read out of bounds (the ASan build checks the latter).
TEST(ModelFile, MutationFuzzNeverCrashes) {
  const std::string dir = saved("fuzz");
  std::map<std::string, std::string> original;
  for (const char* f : {"model.json", "mean.tif", "eigenflames.tif", "params.csv"})
    original[f] = flame::test::readFile(dir + "/" + f);
  std::mt19937 rng(1234);
  int errors = 0, loaded = 0;
  for (int iter = 0; iter < 240; ++iter) {
    auto it = original.begin();
    std::advance(it, iter % 4);
    std::string bytes = it->second;
    std::uniform_int_distribution<std::size_t> pos(0, bytes.size() - 1);
    switch (iter / 4 % 3) {
      case 0:
        for (int k = 0; k < 1 + static_cast<int>(rng() % 8); ++k) bytes[pos(rng)] = static_cast<char>(rng());
        break;
      case 1:
        bytes.resize(pos(rng));
        break;
      default:
        bytes.insert(pos(rng), std::string(1 + rng() % 16, static_cast<char>(rng())));
        break;
    }
    flame::test::writeFile(dir + "/" + it->first, bytes);
    auto r = ModelFile::load(dir);
    if (r) {
      ++loaded;
      // Whatever loads must render without trouble.
      (void)r->render(Eigen::VectorXd(r->params().row(0).transpose()));
    } else {
      ++errors;
      EXPECT_EQ(r.error().find('\n'), std::string::npos) << "multi-line error: " << r.error();
    }
    flame::test::writeFile(dir + "/" + it->first, it->second);
  }
  std::cout << "fuzz: " << errors << " mutations refused, " << loaded << " still valid\n";
  EXPECT_GT(errors, 100);
}
