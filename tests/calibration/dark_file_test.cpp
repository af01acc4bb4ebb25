// The .fldark file: round trips, and a clear error naming the file for every kind of damage.
#include <gtest/gtest.h>

#include <random>

#include <nlohmann/json.hpp>

#include "calibration/DarkBuilder.h"
#include "calibration/DarkFile.h"
#include "calibration/SensorModel.h"
#include "support/TestSupport.h"

namespace flame::calibration {
namespace {

MasterDark makeDark(bool withBias) {
  test::SensorModel sensor(41, 40, 30);
  std::shared_ptr<MasterDark> bias;
  if (withBias) {
    DarkBuilderOptions o;
    o.imageType = ImageType::Bias;
    DarkBuilder b(o, {"SimCam", "S9", {}, "bias"});
    for (int i = 0; i < 8; ++i) EXPECT_TRUE(b.add(sensor.frame(10.0, i)));
    auto r = b.finish();
    EXPECT_TRUE(r) << r.error();
    bias = std::make_shared<MasterDark>(*r);
  }
  DarkBuilderOptions o;
  o.bias = bias;
  o.biasPath = withBias ? "bias.fldark" : "";
  o.sensorTemperatureC = 31.5;
  DarkBuilder builder(o, {"SimCam", "S9", {}, "simulated"});
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(builder.add(sensor.frame(50000.0, i)));
  auto dark = builder.finish();
  EXPECT_TRUE(dark) << dark.error();
  return *dark;
}

bool sameMat(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

std::string replaceOnce(std::string s, const std::string& from, const std::string& to) {
  auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

class DarkFileTest : public ::testing::Test {
 protected:
  std::string dir = test::scratchDir();
  std::string path = dir + "/cam.fldark";
  MasterDark dark = makeDark(false);
  void SetUp() override { ASSERT_TRUE(saveDark(path, dark)); }

  std::string loadError(const std::string& bytes, const std::string& name) {
    std::string p = dir + "/" + name;
    test::writeFile(p, bytes);
    auto r = loadDark(p);
    EXPECT_FALSE(r);
    if (r) return {};
    EXPECT_NE(r.error().find(p), std::string::npos) << "message must name the file: " << r.error();
    EXPECT_EQ(r.error().find('\n'), std::string::npos) << "one line: " << r.error();
    return r.error();
  }
};

TEST_F(DarkFileTest, RoundTripsEveryPageAndKey) {
  auto loaded = loadDark(path);
  ASSERT_TRUE(loaded) << loaded.error();
  EXPECT_TRUE(sameMat(loaded->level, dark.level));
  EXPECT_TRUE(sameMat(loaded->noise, dark.noise));
  EXPECT_TRUE(sameMat(loaded->hotMask, dark.hotMask));
  EXPECT_TRUE(loaded->bias.empty());
  EXPECT_EQ(loaded->header.toJson(), dark.header.toJson());
  EXPECT_EQ(loaded->header.sensorTemperatureC.value_or(0.0), 31.5);
  EXPECT_EQ(loaded->header.cameraSerial, "S9");

  MasterDark withBias = makeDark(true);
  std::string p2 = dir + "/scaled.fldark";
  ASSERT_TRUE(saveDark(p2, withBias));
  auto b = loadDark(p2);
  ASSERT_TRUE(b) << b.error();
  EXPECT_TRUE(b->header.hasBias);
  EXPECT_TRUE(sameMat(b->bias, withBias.bias));
  EXPECT_EQ(b->header.biasFile, "bias.fldark");

  Status again = saveDark(path, dark);
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().find("already exists"), std::string::npos);
  EXPECT_TRUE(saveDark(path, dark, true));
}

TEST_F(DarkFileTest, RefusesAnEmptyFile) {
  EXPECT_NE(loadError("", "empty.fldark").find("empty file"), std::string::npos);
}

TEST_F(DarkFileTest, RefusesATruncatedFile) {
  std::string bytes = test::readFile(path);
  for (std::size_t keep : {std::size_t{4}, std::size_t{200}, bytes.size() / 2, bytes.size() * 3 / 4}) {
    std::string e = loadError(bytes.substr(0, keep), "truncated.fldark");
    std::cout << "truncated to " << keep << " bytes: " << e << "\n";
  }
}

TEST_F(DarkFileTest, RefusesGarbage) {
  std::mt19937 rng(5);
  std::string junk(4096, '\0');
  for (char& c : junk) c = static_cast<char>(rng());
  EXPECT_NE(loadError(junk, "junk.fldark").find("not a TIFF"), std::string::npos);
  EXPECT_NE(loadError("II*\0garbage that is not a tiff", "tiffish.fldark").find("tiffish.fldark"), std::string::npos);
}

TEST_F(DarkFileTest, RefusesAHeaderThatIsNotJson) {
  std::string bytes = replaceOnce(test::readFile(path), "{\"BIASEXP\"", "#\"BIASEXP\"");
  EXPECT_NE(loadError(bytes, "badjson.fldark").find("not valid JSON"), std::string::npos);
}

TEST_F(DarkFileTest, RefusesBadHeaderValues) {
  std::string bytes = test::readFile(path);
  std::string e = loadError(replaceOnce(bytes, "\"IMAGETYP\":\"dark\"", "\"IMAGETYP\":\"lite\""), "type.fldark");
  EXPECT_NE(e.find("header key 'IMAGETYP' is 'lite'"), std::string::npos) << e;
  e = loadError(replaceOnce(bytes, "\"BITDEPTH\":12", "\"BITDEPTH\":13"), "depth.fldark");
  EXPECT_NE(e.find("'BITDEPTH' must be 8, 10, 12 or 16"), std::string::npos) << e;
  e = loadError(replaceOnce(bytes, "\"NAXIS1\":40", "\"NAXIS1\":41"), "size.fldark");
  EXPECT_NE(e.find("is 40x30 but the header says 41x30"), std::string::npos) << e;
  e = loadError(replaceOnce(bytes, "\"NCOMBINE\":8", "\"NCOMBIN\":88"), "missing.fldark");
  EXPECT_NE(e.find("header key 'NCOMBINE' is missing"), std::string::npos) << e;
  e = loadError(replaceOnce(bytes, "\"COMBTYPE\":\"sigma-clip\"", "\"COMBTYPE\":\"sigma-cut\" "), "method.fldark");
  EXPECT_NE(e.find("'COMBTYPE' is 'sigma-cut'"), std::string::npos) << e;
}

// #17 item 12: a master dark holds the ROI's pixels, so a ROI of another size than its pages is a
// contradiction, refused naming the file and the key (it was accepted).
TEST_F(DarkFileTest, RefusesARoiThatDisagreesWithThePixelSize) {
  test::SensorModel sensor(41, 40, 30);
  DarkBuilder builder({}, {"SimCam", "S9", capture::Roi{2, 3, 40, 30}, "simulated"});
  for (int i = 0; i < 8; ++i) ASSERT_TRUE(builder.add(sensor.frame(50000.0, i)));
  auto cropped = builder.finish();
  ASSERT_TRUE(cropped) << cropped.error();
  const std::string roiPath = dir + "/roi.fldark";
  ASSERT_TRUE(saveDark(roiPath, *cropped));
  auto back = loadDark(roiPath);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->header.roi.toString(), "2,3,40,30");
  const std::string bytes = test::readFile(roiPath);
  std::string e = loadError(replaceOnce(bytes, "\"ROI\":\"2,3,40,30\"", "\"ROI\":\"2,3,40,31\""), "tall.fldark");
  EXPECT_NE(e.find("header key 'ROI' is 2,3,40,31, 40x31, but NAXIS1 x NAXIS2 is 40x30"), std::string::npos) << e;
  e = loadError(replaceOnce(bytes, "\"ROI\":\"2,3,40,30\"", "\"ROI\":\"2,3,90,30\""), "wide.fldark");
  EXPECT_NE(e.find("header key 'ROI' is 2,3,90,30, 90x30, but NAXIS1 x NAXIS2 is 40x30"), std::string::npos) << e;
  EXPECT_EQ(test::readFile(roiPath), bytes) << "reading never changes the file";
}

TEST_F(DarkFileTest, RefusesTheWrongPageCount) {
  std::string e = loadError(replaceOnce(test::readFile(path), "\"NPAGES\":3", "\"NPAGES\":4"), "pages.fldark");
  EXPECT_NE(e.find("has 3 pages but the header says NPAGES 4"), std::string::npos) << e;
}

TEST_F(DarkFileTest, RefusesAFolderOrAMissingFile) {
  auto r = loadDark(dir);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("is a folder"), std::string::npos);
  r = loadDark(dir + "/nothing.fldark");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("nothing.fldark: no such file"), std::string::npos);
}

// A small deterministic stand-in for the fuzz target: damaged copies must load or fail, never crash.
TEST_F(DarkFileTest, SurvivesRandomDamage) {
  const std::string bytes = test::readFile(path);
  std::mt19937 rng(7);
  int failed = 0;
  for (int i = 0; i < 300; ++i) {
    std::string b = bytes;
    int flips = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] = static_cast<char>(rng());
    if (rng() % 4 == 0) b.resize(rng() % b.size());
    auto r = loadDarkBytes(b, "damaged.fldark");
    if (!r) {
      ++failed;
      EXPECT_EQ(r.error().rfind("damaged.fldark", 0), 0u) << r.error();
    }
  }
  std::cout << "random damage: " << failed << " of 300 damaged copies refused, the rest still valid\n";
  EXPECT_GT(failed, 0);
}

}  // namespace
}  // namespace flame::calibration
