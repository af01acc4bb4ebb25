// ArrivedBytes tests: lost byte runs found in a pattern-filled buffer, widened to exact bounds, mapped to pixels and
// rows.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "capture/aravis/ArrivedBytes.h"

using namespace flame::capture;

namespace {

// A buffer as the transport leaves it: the pattern, with `arrived` ranges overwritten by data.
std::vector<uint8_t> received(ArrivedBytes& arrived, std::size_t size,
                              const std::vector<std::pair<std::size_t, std::size_t>>& written, uint8_t value = 0x5A) {
  std::vector<uint8_t> buffer = arrived.pattern(size);
  for (auto [b, e] : written) std::memset(buffer.data() + b, value, e - b);
  return buffer;
}

}  // namespace

TEST(ArrivedBytes, AWholeBufferHasNoMissingBytes) {
  ArrivedBytes arrived;
  auto buffer = received(arrived, 1000, {{0, 1000}});
  EXPECT_TRUE(arrived.missing(buffer.data(), buffer.size()).empty());
}

TEST(ArrivedBytes, LostPacketsAreFoundToTheByteWhateverTheirAlignment) {
  ArrivedBytes arrived;
  // Packets of 1000 bytes, the 2nd and the 5th lost; a lost run starting and ending off the 16-byte grid.
  auto buffer = received(arrived, 6003, {{0, 1000}, {2000, 4000}, {5000, 6003}});
  auto runs = arrived.missing(buffer.data(), buffer.size());
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0], (std::pair<std::size_t, std::size_t>{1000, 2000}));
  EXPECT_EQ(runs[1], (std::pair<std::size_t, std::size_t>{4000, 5000}));
  auto odd = received(arrived, 6003, {{0, 1007}, {2013, 6003}});
  runs = arrived.missing(odd.data(), odd.size());
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0], (std::pair<std::size_t, std::size_t>{1007, 2013}));
  // The last, short packet of a frame lost.
  auto tail = received(arrived, 6003, {{0, 6000}});
  runs = arrived.missing(tail.data(), tail.size());
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0], (std::pair<std::size_t, std::size_t>{6000, 6003}));
}

TEST(ArrivedBytes, MissingBytesBecomeZeroPixelsAndTheirRowsAreListed) {
  ArrivedBytes arrived;
  // Mono8, 100 × 10: bytes 250..449 lost → pixels 250..449 → rows 2, 3 and 4.
  cv::Mat image(10, 100, CV_16UC1, cv::Scalar(7));
  FrameInfo info;
  EXPECT_EQ(ArrivedBytes::applyMissing({{250, 450}}, *findPixelFormat("Mono8"), image, info), 3u);
  EXPECT_EQ(info.missingLines, 3u);
  ASSERT_EQ(info.missingRows.count, 1);
  EXPECT_EQ(info.missingRows.ranges[0], (std::array<uint16_t, 2>{2, 4}));
  EXPECT_EQ(image.at<uint16_t>(2, 49), 7);
  EXPECT_EQ(image.at<uint16_t>(2, 50), 0);
  EXPECT_EQ(image.at<uint16_t>(4, 49), 0);
  EXPECT_EQ(image.at<uint16_t>(4, 50), 7);
  // Mono12p, 10 × 4 (15 bytes a row): byte 16 holds bits of pixels 10 and 11 → row 1 only.
  cv::Mat packed(4, 10, CV_16UC1, cv::Scalar(7));
  FrameInfo p;
  EXPECT_EQ(ArrivedBytes::applyMissing({{16, 17}}, *findPixelFormat("Mono12p"), packed, p), 1u);
  EXPECT_EQ(p.missingRows.ranges[0], (std::array<uint16_t, 2>{1, 1}));
  EXPECT_EQ(packed.at<uint16_t>(1, 0), 0);  // pixel 10
  EXPECT_EQ(packed.at<uint16_t>(1, 1), 0);  // pixel 11
  EXPECT_EQ(packed.at<uint16_t>(1, 2), 7);
  EXPECT_EQ(cv::countNonZero(packed == 0), 2);
}

TEST(ArrivedBytes, MoreRunsThanTheMaskHoldsMergeIntoTheLastOneAndNeverHideAMissingRow) {
  MissingRows rows;
  for (int y = 0; y < 100; y += 3) rows.add(y);  // 34 runs of one row
  EXPECT_EQ(rows.count, MissingRows::kMaxRanges);
  EXPECT_EQ(rows.ranges[MissingRows::kMaxRanges - 1][1], 99);
  EXPECT_EQ(rows.ranges[MissingRows::kMaxRanges - 1][0], 3 * (MissingRows::kMaxRanges - 1));
  rows = MissingRows{};
  rows.add(4);
  rows.add(5);
  rows.add(9);
  ASSERT_EQ(rows.count, 2);
  EXPECT_EQ(rows.ranges[0], (std::array<uint16_t, 2>{4, 5}));
}
