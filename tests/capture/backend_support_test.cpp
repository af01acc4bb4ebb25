// BackendSupport: the range check, message numbers and host clock the camera backends share.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "capture/BackendSupport.h"

using namespace flame;
using namespace flame::capture;

TEST(BackendSupport, WholeNumbersAreWrittenWithoutAnExponentAndOthersAsTheStreamPrintsThem) {
  EXPECT_EQ(formatNumber(1000000), "1000000");
  EXPECT_EQ(formatNumber(-40), "-40");
  EXPECT_EQ(formatNumber(0), "0");
  EXPECT_EQ(formatNumber(0.5), "0.5");
  EXPECT_EQ(formatNumber(1e-7), "1e-07");
  EXPECT_EQ(formatNumber(1e20), "1e+20");  // too large to be written out
  EXPECT_EQ(formatNumber(std::numeric_limits<double>::infinity()), "inf");
}

TEST(BackendSupport, ARangeIncludesItsBoundsAndRefusesWhatLiesOutsideNamingTheSourceTheControlAndTheRange) {
  const Range r{100, 1000000};
  EXPECT_TRUE(checkInRange("v4l2:/dev/video0", "exposure", 100, r, "µs").ok());
  EXPECT_TRUE(checkInRange("v4l2:/dev/video0", "exposure", 1000000, r, "µs").ok());
  EXPECT_TRUE(checkInRange("v4l2:/dev/video0", "exposure", 5000.5, r, "µs").ok());
  Status low = checkInRange("v4l2:/dev/video0", "exposure", 99.5, r, "µs");
  ASSERT_FALSE(low.ok());
  EXPECT_EQ(low.error(), "v4l2:/dev/video0: exposure 99.5 µs is out of range [100, 1000000] µs");
  EXPECT_EQ(checkInRange("fake:demo", "frame rate", 2e6, Range{1, 1000}, "fps").error(),
            "fake:demo: frame rate 2000000 fps is out of range [1, 1000] fps");
}

TEST(BackendSupport, NotANumberIsRefusedAndAControlWithoutUnitsCarriesItsNote) {
  const Range r{0, 100};
  EXPECT_FALSE(checkInRange("aravis:x", "gain", std::nan(""), r, "dB").ok());
  EXPECT_FALSE(checkInRange("aravis:x", "gain", std::numeric_limits<double>::infinity(), r, "dB").ok());
  EXPECT_EQ(checkInRange("v4l2:/dev/video0", "gain", 101, r, "", "(the driver's units)").error(),
            "v4l2:/dev/video0: gain 101 is out of range [0, 100] (the driver's units)");
  EXPECT_EQ(rangeError("libcamera:cam", "gain", -1, Range{1, 16}, "dB").message,
            "libcamera:cam: gain -1 dB is out of range [1, 16] dB");
}

TEST(BackendSupport, TheHostClockIsTheWallClockInNanoseconds) {
  const auto wall = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
  };
  const int64_t before = wall();
  const int64_t host = hostTimeNs();
  const int64_t after = wall();
  // The two read the same clock (CLOCK_REALTIME); allow for a coarse system_clock.
  EXPECT_GE(host, before - 1000000);
  EXPECT_LE(host, after + 1000000);
  EXPECT_GT(host, int64_t{1700000000} * 1000000000);  // after 2023: ns since the epoch, not since boot
}
