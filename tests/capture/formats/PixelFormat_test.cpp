// Bit-exact tests of every pixel layout against hand-written byte vectors, plus strides and short buffers.
#include "capture/formats/PixelFormat.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "capture/formats/Unpackers.h"

namespace flame::capture {
namespace {

std::vector<uint16_t> unpackRow(std::string_view name, const std::vector<uint8_t>& bytes, int width) {
  const PixelFormat* f = findPixelFormat(name);
  EXPECT_NE(f, nullptr) << name;
  if (!f) return {};
  cv::Mat out;
  // An exact-size heap copy lets AddressSanitizer catch any read past the end.
  std::vector<uint8_t> exact(bytes);
  auto r = unpackFrame(*f, exact.data(), exact.size(), width, 1, 0, out);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error());
  if (!r.ok()) return {};
  EXPECT_TRUE(r->complete);
  return std::vector<uint16_t>(out.ptr<uint16_t>(0), out.ptr<uint16_t>(0) + width);
}

using V = std::vector<uint16_t>;

TEST(PixelFormat, Mono8AndGrey) {
  EXPECT_EQ(unpackRow("Mono8", {0x00, 0x7F, 0xFF}, 3), (V{0, 127, 255}));
  EXPECT_EQ(unpackRow("GREY", {0x01, 0x80}, 2), (V{1, 128}));
}

TEST(PixelFormat, Mono10AndY10KeepTheLow10Bits) {
  EXPECT_EQ(unpackRow("Mono10", {0xFF, 0x03, 0x00, 0x02, 0x34, 0x01}, 3), (V{0x3FF, 0x200, 0x134}));
  // Bits above the depth are padding (zero by the spec); a device that sets them does not break
  // the Frame invariant.
  EXPECT_EQ(unpackRow("Y10", {0xFF, 0xFF, 0x01, 0x00}, 2), (V{0x3FF, 0x001}));
}

TEST(PixelFormat, Mono12AndY12) {
  EXPECT_EQ(unpackRow("Mono12", {0xFF, 0x0F, 0x21, 0x03}, 2), (V{0xFFF, 0x321}));
  EXPECT_EQ(unpackRow("Y12", {0xBC, 0xFA, 0x00, 0x08}, 2), (V{0xABC, 0x800}));
}

TEST(PixelFormat, Mono16AndY16AreLittleEndian) {
  EXPECT_EQ(unpackRow("Mono16", {0x34, 0x12, 0xFF, 0xFF}, 2), (V{0x1234, 0xFFFF}));
  EXPECT_EQ(unpackRow("Y16", {0x01, 0x80}, 1), (V{0x8001}));
}

TEST(PixelFormat, Mono12PackedGigEVisionLayout) {
  // P0 = 0xABC, P1 = 0x123 → B0 = P0[11:4], B1 = P1[3:0]<<4 | P0[3:0], B2 = P1[11:4].
  EXPECT_EQ(unpackRow("Mono12Packed", {0xAB, 0x3C, 0x12}, 2), (V{0xABC, 0x123}));
  // Eight pixels: the first four go through the 8-byte fast path, the rest through the tail.
  EXPECT_EQ(unpackRow("Mono12Packed", {0xAB, 0x3C, 0x12, 0xFF, 0x1F, 0x00, 0x80, 0x00, 0x7F, 0x56, 0x87, 0x34}, 8),
            (V{0xABC, 0x123, 0xFFF, 0x001, 0x800, 0x7F0, 0x567, 0x348}));
  // An odd count ends with a half group of 2 bytes.
  EXPECT_EQ(unpackRow("Mono12Packed", {0xAB, 0x3C, 0x12, 0x56, 0x07}, 3), (V{0xABC, 0x123, 0x567}));
}

TEST(PixelFormat, Mono12pIsLsbFirst) {
  // P0 = 0xABC, P1 = 0x123 → B0 = P0[7:0], B1 = P1[3:0]<<4 | P0[11:8], B2 = P1[11:4].
  EXPECT_EQ(unpackRow("Mono12p", {0xBC, 0x3A, 0x12}, 2), (V{0xABC, 0x123}));
  EXPECT_EQ(unpackRow("Mono12p", {0xBC, 0x3A, 0x12, 0xFF, 0x1F, 0x00, 0x00, 0x08, 0x7F, 0x67, 0x85, 0x34}, 8),
            (V{0xABC, 0x123, 0xFFF, 0x001, 0x800, 0x7F0, 0x567, 0x348}));
  EXPECT_EQ(unpackRow("Mono12p", {0xBC, 0x3A, 0x12, 0x67, 0x05}, 3), (V{0xABC, 0x123, 0x567}));
}

TEST(PixelFormat, Y12PIsMipiRaw12) {
  // P0 = 0xABC, P1 = 0x123 → B0 = P0[11:4], B1 = P1[11:4], B2 = P1[3:0]<<4 | P0[3:0].
  EXPECT_EQ(unpackRow("Y12P", {0xAB, 0x12, 0x3C}, 2), (V{0xABC, 0x123}));
  EXPECT_EQ(unpackRow("Y12P", {0xAB, 0x12, 0x3C, 0xFF, 0x00, 0x1F, 0x80, 0x7F, 0x00, 0x56, 0x34, 0x87}, 8),
            (V{0xABC, 0x123, 0xFFF, 0x001, 0x800, 0x7F0, 0x567, 0x348}));
  // A row of odd width still occupies whole 3-byte groups.
  EXPECT_EQ(unpackRow("Y12P", {0xAB, 0x12, 0x3C, 0x56, 0x00, 0x07}, 3), (V{0xABC, 0x123, 0x567}));
}

TEST(PixelFormat, Y10PIsMipiRaw10) {
  // B0..B3 = P0..P3[9:2], B4 = P3[1:0]<<6 | P2[1:0]<<4 | P1[1:0]<<2 | P0[1:0].
  EXPECT_EQ(unpackRow("Y10P", {0x80, 0x3F, 0xF1, 0x5E, 0x99}, 4), (V{0x201, 0x0FE, 0x3C5, 0x17A}));
  EXPECT_EQ(unpackRow("Y10P", {0xFF, 0x00, 0xAA, 0x55, 0x63, 0x80, 0x00, 0x00, 0x00, 0x02}, 5),
            (V{0x3FF, 0x000, 0x2AA, 0x155, 0x202}));
}

TEST(PixelFormat, TableLookups) {
  EXPECT_EQ(fourcc::Y12P, 0x50323159u);
  EXPECT_EQ(pfnc::Mono12p, 0x010C0047u);
  ASSERT_NE(findPixelFormatByPfnc(0x010C0047), nullptr);
  EXPECT_EQ(findPixelFormatByPfnc(0x010C0047)->name, "Mono12p");
  EXPECT_EQ(findPixelFormatByPfnc(0x010C0006)->name, "Mono12Packed");
  EXPECT_EQ(findPixelFormatByFourcc(fourcc::make('Y', '1', '0', 'P'))->name, "Y10P");
  EXPECT_EQ(findPixelFormatByFourcc(fourcc::make('G', 'R', 'E', 'Y'))->bitDepth, 8);
  EXPECT_EQ(findPixelFormat("Y12")->fourcc, fourcc::make('Y', '1', '2', ' '));
  EXPECT_EQ(findPixelFormat("Mono16")->bitDepth, 16);
  EXPECT_EQ(findPixelFormat("mono12p"), nullptr);
  EXPECT_EQ(findPixelFormatByPfnc(0), nullptr);
  EXPECT_EQ(findPixelFormatByFourcc(fourcc::make('Y', 'U', 'Y', 'V')), nullptr);
  EXPECT_EQ(fourccToString(fourcc::Y12), "Y12");
  EXPECT_EQ(fourccToString(fourcc::Y12P), "Y12P");
  EXPECT_EQ(pixelFormats().size(), 12u);
  for (const PixelFormat& f : pixelFormats()) {
    EXPECT_TRUE(f.pfnc != 0 || f.fourcc != 0) << f.name;
    EXPECT_EQ(findPixelFormat(f.name), &f);
  }
}

TEST(PixelFormat, FrameBytes) {
  EXPECT_EQ(findPixelFormat("Mono12p")->frameBytes(1000, 1000), 1500000u);
  EXPECT_EQ(findPixelFormat("Mono12Packed")->frameBytes(1000, 1000), 1500000u);
  EXPECT_EQ(findPixelFormat("Y12P")->frameBytes(1000, 1000), 1500000u);
  EXPECT_EQ(findPixelFormat("Y10P")->frameBytes(1000, 2), 2500u);
  EXPECT_EQ(findPixelFormat("Y10P")->minRowBytes(6), 10u);
  EXPECT_EQ(findPixelFormat("Y12P")->frameBytes(3, 2), 12u);     // rows padded to whole groups
  EXPECT_EQ(findPixelFormat("Mono12p")->frameBytes(3, 3), 14u);  // one stream of 9 pixels
  EXPECT_EQ(findPixelFormat("Mono16")->frameBytes(7, 3), 42u);
  EXPECT_EQ(findPixelFormat("GREY")->frameBytes(0, 3), 0u);
}

TEST(PixelFormat, Mono12pOddWidthRunsAcrossRows) {
  // 3x2 image = one stream of 6 pixels: row 1 starts in the middle of byte 4.
  const std::vector<uint8_t> bytes = {0xBC, 0x3A, 0x12, 0x67, 0xF5, 0xFF, 0x00, 0x08, 0x7F};
  cv::Mat out;
  auto r = unpackFrame(*findPixelFormat("Mono12p"), bytes.data(), bytes.size(), 3, 2, 0, out);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->complete);
  EXPECT_EQ(out.at<uint16_t>(0, 0), 0xABC);
  EXPECT_EQ(out.at<uint16_t>(0, 1), 0x123);
  EXPECT_EQ(out.at<uint16_t>(0, 2), 0x567);
  EXPECT_EQ(out.at<uint16_t>(1, 0), 0xFFF);
  EXPECT_EQ(out.at<uint16_t>(1, 1), 0x800);
  EXPECT_EQ(out.at<uint16_t>(1, 2), 0x7F0);
}

TEST(PixelFormat, StrideSkipsRowPadding) {
  // Y12 2 pixels wide, bytesperline 8: 4 bytes of pixels and 4 of padding per row.
  const std::vector<uint8_t> bytes = {
      0x01, 0x00, 0x02, 0x00, 0xEE, 0xEE, 0xEE, 0xEE, 0x03, 0x00,
      0x04, 0x00, 0xEE, 0xEE, 0xEE, 0xEE, 0x05, 0x00, 0x06, 0x00};  // last row without its padding
  cv::Mat out;
  auto r = unpackFrame(*findPixelFormat("Y12"), bytes.data(), bytes.size(), 2, 3, 8, out);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->complete);
  EXPECT_EQ(out.at<uint16_t>(0, 1), 2);
  EXPECT_EQ(out.at<uint16_t>(1, 0), 3);
  EXPECT_EQ(out.at<uint16_t>(2, 1), 6);
}

TEST(PixelFormat, StrideShorterThanARowIsRefused) {
  std::vector<uint8_t> bytes(100);
  cv::Mat out;
  auto r = unpackFrame(*findPixelFormat("Y10P"), bytes.data(), bytes.size(), 8, 2, 9, out);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("Y10P"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("10 bytes"), std::string::npos) << r.error();
  auto bad = unpackFrame(*findPixelFormat("Mono8"), bytes.data(), bytes.size(), 0, 2, 0, out);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("Mono8 0x2"), std::string::npos) << bad.error();
}

// #17 item 15: a camera (or a damaged header) announcing 65535 x 65535 is refused by name before
// the 8 GiB frame is allocated; a short buffer would otherwise be zero-filled to that size.
TEST(PixelFormat, AFrameSizeBeyondTheLimitIsRefusedBeforeAllocating) {
  std::vector<uint8_t> bytes(100);
  cv::Mat out;
  auto r = unpackFrame(*findPixelFormat("Mono16"), bytes.data(), bytes.size(), 65535, 65535, 0, out);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("Mono16 65535x65535"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("4294836225 pixels, more than the 67108864 (8192x8192) a frame may have"), std::string::npos)
      << r.error();
  EXPECT_TRUE(out.empty());
  // The largest frame allowed is still unpacked (short: zero-filled, marked incomplete).
  auto ok = unpackFrame(*findPixelFormat("Mono8"), bytes.data(), bytes.size(), 8192, 8192, 0, out);
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_FALSE(ok->complete);
  EXPECT_EQ(out.cols, 8192);
}

TEST(PixelFormat, ShortBufferFillsWhatArrivedAndZeroesTheRest) {
  for (const PixelFormat& f : pixelFormats()) {
    const int w = 6, h = 4;
    std::vector<uint8_t> full(f.frameBytes(w, h), 0xFF);
    for (std::size_t size : {std::size_t{0}, full.size() / 2, full.size() - 1}) {
      std::vector<uint8_t> shortBuf(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(size));
      cv::Mat out(h, w, CV_16UC1, cv::Scalar(7));
      auto r = unpackFrame(f, shortBuf.data(), shortBuf.size(), w, h, 0, out);
      ASSERT_TRUE(r.ok()) << f.name;
      EXPECT_FALSE(r->complete) << f.name << " size " << size;
      EXPECT_LT(r->rows, h);
      const uint16_t ones = static_cast<uint16_t>((1u << f.bitDepth) - 1);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          ASSERT_EQ(out.at<uint16_t>(y, x), y < r->rows ? ones : 0) << f.name << " " << x << "," << y;
    }
    // With a stride, a buffer cut inside a row's padding still holds that row.
    const std::size_t stride = f.minRowBytes(w) + 3;
    std::vector<uint8_t> padded(stride * (h - 1) + f.minRowBytes(w), 0x00);
    cv::Mat out;
    auto r = unpackFrame(f, padded.data(), padded.size(), w, h, stride, out);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->complete) << f.name;
    auto cut = unpackFrame(f, padded.data(), padded.size() - 1, w, h, stride, out);
    ASSERT_TRUE(cut.ok());
    EXPECT_EQ(cut->rows, h - 1) << f.name;
  }
}

TEST(PixelFormat, FastKernelsMatchTheReferenceForEveryLength) {
  std::mt19937 rng(42);
  std::vector<uint8_t> bytes(200);
  for (auto& b : bytes) b = static_cast<uint8_t>(rng());
  struct Pair {
    void (*fast)(const uint8_t*, uint16_t*, std::size_t);
    void (*ref)(const uint8_t*, uint16_t*, std::size_t);
    const char* name;
  };
  for (Pair p : {Pair{unpack::mono12Packed, unpack::mono12PackedReference, "Mono12Packed"},
                 Pair{unpack::mono12p, unpack::mono12pReference, "Mono12p"},
                 Pair{unpack::mipi12, unpack::mipi12Reference, "Y12P"}}) {
    for (std::size_t n = 1; n <= 120; ++n) {
      const std::size_t need = findPixelFormat(p.name)->packedBytes(n);
      std::vector<uint8_t> exact(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(need));
      std::vector<uint16_t> a(n), b(n);
      p.fast(exact.data(), a.data(), n);
      p.ref(exact.data(), b.data(), n);
      ASSERT_EQ(a, b) << p.name << " n=" << n;
    }
  }
}

}  // namespace
}  // namespace flame::capture
