// Tests of the libcamera format and gain conversions (built when libcamera is).
#include <gtest/gtest.h>

#ifdef FLAME_HAVE_LIBCAMERA
#include <cstdint>
#include <vector>

#include "capture/libcamera/LibcameraFormats.h"
#include "capture/libcamera/LibcameraSource.h"

namespace flame::capture {
namespace {

std::string layoutName(std::string_view libcameraName) {
  const PixelFormat* f = libcameraLayout(libcameraName);
  return f ? std::string(f->name) : "none";
}

TEST(LibcameraFormats, MapsRawFormatsOntoTheUnpackers) {
  EXPECT_EQ(layoutName("R8"), "GREY");
  EXPECT_EQ(layoutName("R10"), "Y10");
  EXPECT_EQ(layoutName("R12"), "Y12");
  EXPECT_EQ(layoutName("R10_CSI2P"), "Y10P");
  EXPECT_EQ(layoutName("R12_CSI2P"), "Y12P");
  EXPECT_EQ(layoutName("SRGGB12"), "Y12");
  EXPECT_EQ(layoutName("SBGGR12_CSI2P"), "Y12P");
  EXPECT_EQ(layoutName("SGRBG10_CSI2P"), "Y10P");
  EXPECT_EQ(layoutName("SGBRG16"), "Y16");
  EXPECT_EQ(layoutName("SRGGB8"), "GREY");
  EXPECT_EQ(layoutName("SRGGB10_IPU3"), "none");
  EXPECT_EQ(layoutName("YUYV"), "none");
  EXPECT_EQ(layoutName("XRGB8888"), "none");
  EXPECT_EQ(layoutName("R14"), "none");
  EXPECT_EQ(layoutName(""), "none");
  EXPECT_TRUE(isBayerFormat("SRGGB12_CSI2P"));
  EXPECT_FALSE(isBayerFormat("R12"));
}

TEST(LibcameraFormats, UnpacksCsi2PackedRaw12BitExact) {
  // libcamera's R12_CSI2P / SRGGB12_CSI2P is MIPI RAW12: B0 = P0[11:4], B1 = P1[11:4], B2 = lows.
  const std::vector<uint8_t> bytes = {0xAB, 0x12, 0x3C};
  cv::Mat out;
  auto r = unpackFrame(*libcameraLayout("SRGGB12_CSI2P"), bytes.data(), bytes.size(), 2, 1, 0, out);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(out.at<uint16_t>(0, 0), 0xABC);
  EXPECT_EQ(out.at<uint16_t>(0, 1), 0x123);
}

TEST(LibcameraFormats, PrefersTwelveBitMonochromeUnpacked) {
  EXPECT_EQ(preferredLibcameraFormat({"SRGGB10_CSI2P", "SRGGB12_CSI2P", "YUYV"}), "SRGGB12_CSI2P");
  EXPECT_EQ(preferredLibcameraFormat({"R8", "R10_CSI2P", "R12"}), "R12");
  EXPECT_EQ(preferredLibcameraFormat({"SRGGB12", "R12_CSI2P"}), "R12_CSI2P");
  EXPECT_EQ(preferredLibcameraFormat({"R12_CSI2P", "R12"}), "R12");
  EXPECT_EQ(preferredLibcameraFormat({"NV12", "YUYV"}), "");
  EXPECT_EQ(preferredLibcameraFormat({}), "");
}

TEST(LibcameraFormats, GainInDecibels) {
  EXPECT_DOUBLE_EQ(linearGainToDb(1.0), 0.0);
  EXPECT_NEAR(linearGainToDb(2.0), 6.0206, 1e-4);
  EXPECT_NEAR(linearGainToDb(16.0), 24.0824, 1e-4);
  EXPECT_NEAR(dbToLinearGain(linearGainToDb(3.7)), 3.7, 1e-12);
  EXPECT_DOUBLE_EQ(linearGainToDb(0.0), 0.0);
}

TEST(LibcameraSource, WithoutACameraListsNoneAndSaysSo) {
  std::vector<std::string> notes;
  const auto found = LibcameraSource::list(&notes);
  if (!found.empty()) GTEST_SKIP() << "this machine has a libcamera camera";
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_EQ(notes[0], "libcamera: no cameras found");
  auto s = LibcameraSource::open("imx477@1");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error(), "libcamera:imx477@1: no such camera (libcamera found none)");
}

}  // namespace
}  // namespace flame::capture
#endif
