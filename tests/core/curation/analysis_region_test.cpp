// Tests of AnalysisRegion: whole frame, ROI and mask images, and their error messages.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/stat.h>

#include "core/curation/AnalysisRegion.h"
#include "support/TestSupport.h"

namespace flame::curation {
namespace {

TEST(AnalysisRegion, WholeAndRoi) {
  auto w = AnalysisRegion::whole(64, 48);
  EXPECT_EQ(w.pixelCount(), 64 * 48);
  EXPECT_EQ(w.description(), "whole frame");
  auto r = AnalysisRegion::fromRoi({4, 6, 20, 10}, 64, 48);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->bounds(), cv::Rect(4, 6, 20, 10));
  EXPECT_EQ(r->pixelCount(), 200);
  EXPECT_EQ(r->roi().toString(), "4,6,20,10");
  EXPECT_EQ(r->description(), "roi 4,6,20,10");
}

TEST(AnalysisRegion, RoiOutsideTheFrameNamesTheOption) {
  auto r = AnalysisRegion::fromRoi({50, 0, 20, 10}, 64, 48);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "--roi: 50,0,20,10 does not lie inside the 64x48 frame");
}

TEST(AnalysisRegion, MaskFileNonzeroIsAnalysed) {
  const std::string dir = test::scratchDir();
  cv::Mat m(48, 64, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::rectangle(m, cv::Rect(10, 10, 5, 5), cv::Scalar(0, 7, 0), cv::FILLED);
  ASSERT_TRUE(cv::imwrite(dir + "/mask.png", m));
  auto r = AnalysisRegion::loadMask(dir + "/mask.png", 64, 48);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->pixelCount(), 25);
  EXPECT_EQ(r->bounds(), cv::Rect(10, 10, 5, 5));
  EXPECT_TRUE(r->rectangular());
}

TEST(AnalysisRegion, BadMasksNameTheFile) {
  const std::string dir = test::scratchDir();
  auto missing = AnalysisRegion::loadMask(dir + "/nope.png", 64, 48);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error(), dir + "/nope.png: cannot open: No such file or directory");

  test::writeFile(dir + "/text.png", "not an image");
  auto garbage = AnalysisRegion::loadMask(dir + "/text.png", 64, 48);
  ASSERT_FALSE(garbage.ok());
  EXPECT_NE(garbage.error().find(dir + "/text.png: not a readable PNG (libpng: "), std::string::npos)
      << garbage.error();

  // A FIFO is refused unread (cv::imread opened it and waited for a writer for ever).
  ASSERT_EQ(::mkfifo((dir + "/fifo.png").c_str(), 0600), 0);
  auto fifo = AnalysisRegion::loadMask(dir + "/fifo.png", 64, 48);
  ASSERT_FALSE(fifo.ok());
  EXPECT_EQ(fifo.error(), dir + "/fifo.png: is not a regular file (a device, FIFO or socket)");

  ASSERT_TRUE(cv::imwrite(dir + "/mask.bmp", cv::Mat(48, 64, CV_8UC1, cv::Scalar(255))));
  auto bmp = AnalysisRegion::loadMask(dir + "/mask.bmp", 64, 48);
  ASSERT_FALSE(bmp.ok());
  EXPECT_EQ(
      bmp.error(),
      dir + "/mask.bmp: a mask is read as PNG (8- or 16-bit, grey or colour; nonzero = analysed): save it as .png");

  ASSERT_TRUE(cv::imwrite(dir + "/small.png", cv::Mat(10, 10, CV_8UC1, cv::Scalar(255))));
  auto small = AnalysisRegion::loadMask(dir + "/small.png", 64, 48);
  ASSERT_FALSE(small.ok());
  EXPECT_EQ(small.error(), dir + "/small.png: the mask is 10x10 but the frames are 64x48");

  ASSERT_TRUE(cv::imwrite(dir + "/zero.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(0))));
  auto zero = AnalysisRegion::loadMask(dir + "/zero.png", 64, 48);
  ASSERT_FALSE(zero.ok());
  EXPECT_NE(zero.error().find("zero.png: the mask selects no pixel"), std::string::npos);
}

}  // namespace
}  // namespace flame::curation
