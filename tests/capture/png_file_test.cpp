// PngFile: libpng encode and decode checked against OpenCV's codec, bounded reads, and checked writes.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/PngFile.h"
#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

namespace {

std::vector<std::pair<std::string, cv::Mat>> images() {
  cv::Mat grey8(37, 53, CV_8UC1), grey16(37, 53, CV_16UC1), bgr8(37, 53, CV_8UC3), bgr16(37, 53, CV_16UC3),
      bgra8(37, 53, CV_8UC4);
  cv::randu(grey8, 0, 255);
  cv::randu(grey16, 0, 65535);
  cv::randu(bgr8, 0, 255);
  cv::randu(bgr16, 0, 65535);
  cv::randu(bgra8, 0, 255);
  return {{"grey8", grey8}, {"grey16", grey16}, {"bgr8", bgr8}, {"bgr16", bgr16}, {"bgra8", bgra8}};
}

}  // namespace

TEST(PngFile, EncodedImagesDecodeBitForBitHereAndInOpenCv) {
  for (const auto& [name, image] : images()) {
    auto bytes = capture::encodePng(image, 6, name);
    ASSERT_TRUE(bytes.ok()) << name << ": " << bytes.error();
    // OpenCV's own decoder reads what libpng wrote here: same type, same channel order, same pixels.
    const cv::Mat theirs = cv::imdecode(*bytes, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(theirs.type(), image.type()) << name;
    EXPECT_EQ(cv::norm(theirs, image, cv::NORM_INF), 0.0) << name;
    auto ours = capture::decodePng(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), name);
    ASSERT_TRUE(ours.ok()) << name << ": " << ours.error();
    // The reader drops alpha, as cv::imread(IMREAD_ANYDEPTH | IMREAD_ANYCOLOR) does.
    cv::Mat want = image;
    if (image.channels() == 4) cv::cvtColor(image, want, cv::COLOR_BGRA2BGR);
    ASSERT_EQ(ours->type(), want.type()) << name;
    EXPECT_EQ(cv::norm(*ours, want, cv::NORM_INF), 0.0) << name;
  }
}

TEST(PngFile, ImagesThatPngCannotHoldAreRefusedByName) {
  auto floats = capture::encodePng(cv::Mat(4, 4, CV_32FC1, cv::Scalar(0.5)), 3, "f.png");
  ASSERT_FALSE(floats.ok());
  EXPECT_EQ(floats.error(), "f.png: cannot encode PNG: only 8- or 16-bit images of 1, 3 or 4 channels are written");
  auto empty = capture::encodePng(cv::Mat(), 3, "e.png");
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.error().find("e.png: cannot encode PNG"), std::string::npos) << empty.error();
}

TEST(PngFile, ADeviceAFifoAndAFolderAreRefusedUnread) {
  const std::string dir = test::scratchDir();
  const std::string fifo = dir + "/mask.png";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Opened without a writer: a blocking open or read would wait here for ever.
  auto f = capture::readPng(fifo);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error(), fifo + ": is not a regular file (a device, FIFO or socket)");
  auto zero = capture::readPng("/dev/zero");
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error(), "/dev/zero: is not a regular file (a device, FIFO or socket)");
  fs::create_directories(dir + "/folder.png");
  auto folder = capture::readPng(dir + "/folder.png");
  ASSERT_FALSE(folder.ok());
  EXPECT_EQ(folder.error(), dir + "/folder.png: is a folder, not a file");
}

TEST(PngFile, ATruncatedPngIsOneErrorNamingTheFile) {
  const std::string path = test::scratchDir() + "/cut.png";
  auto bytes = capture::encodePng(images()[1].second, 0, path);
  ASSERT_TRUE(bytes.ok());
  test::writeFile(path, std::string(reinterpret_cast<const char*>(bytes->data()), bytes->size() / 2));
  auto cut = capture::readPng(path);
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.error().find(path + ": not a readable PNG (libpng: "), std::string::npos) << cut.error();
}

TEST(PngFile, WritePngReplacesAWholeFileAndAFullDiskKeepsTheOldOne) {
  const std::string dir = test::scratchDir();
  const std::string path = dir + "/snap.png";
  const cv::Mat small(8, 8, CV_16UC1, cv::Scalar(1234));
  ASSERT_TRUE(capture::writePng(path, small).ok());
  const std::string before = test::readFile(path);
  EXPECT_EQ(cv::imread(path, cv::IMREAD_UNCHANGED).at<uint16_t>(3, 3), 1234);
  // A 16-bit noise image cannot be compressed below the limit, so the write fails part-way.
  const bool named = test::underFileSizeLimit(16384, [&] {
    cv::Mat noise(200, 200, CV_16UC1);
    cv::randu(noise, 0, 65535);
    auto s = capture::writePng(path, noise);
    return !s.ok() && s.error().find(path) != std::string::npos &&
           s.error().find("file too large") != std::string::npos;
  });
  EXPECT_TRUE(named) << "the error did not name the file and the cause";
  EXPECT_EQ(test::readFile(path), before) << "the previous PNG was replaced by a short one";
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "snap.png") << "left behind";
}
