// ROI and size option parsing: strict, with the option named in every error.
#include <gtest/gtest.h>

#include "capture/Roi.h"

using namespace flame::capture;

TEST(Roi, ParsesFourNumbers) {
  auto r = parseRoi("10,20,300,400");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, (Roi{10, 20, 300, 400}));
  EXPECT_EQ(r->toString(), "10,20,300,400");
}

TEST(Roi, RefusesMalformedText) {
  for (const char* bad :
       {"", "1,2,3", "1,2,3,4,5", "a,2,3,4", "1,2,3,4x", "-1,2,3,4", "1,2,0,4", "1,,3,4", " 1,2,3,4"}) {
    auto r = parseRoi(bad, "--roi");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().find("--roi"), std::string::npos) << r.error();
  }
}

TEST(Size, ParsesAndRefuses) {
  auto s = parseSize("1000x800");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->first, 1000);
  EXPECT_EQ(s->second, 800);
  for (const char* bad : {"0x10", "10x0", "10", "10x", "x10", "10x10x10", "100000x10", "axb"}) {
    auto r = parseSize(bad, "--size");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().find("--size"), std::string::npos);
  }
}
