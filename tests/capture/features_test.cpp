// The value check every backend applies before writing a feature, and "NAME=VALUE" requests.
#include <gtest/gtest.h>

#include "capture/Features.h"

using namespace flame::capture;

namespace {

Feature integer(double lo, double hi, double inc) {
  Feature f;
  f.name = "Width";
  f.type = FeatureType::Integer;
  f.access = FeatureAccess::ReadWrite;
  f.min = lo;
  f.max = hi;
  f.increment = inc;
  f.unit = "px";
  f.value = "512";
  return f;
}

std::string refusal(const Feature& f, const char* value) {
  const auto s = checkFeatureValue(f, value, "fake:cam");
  return s.ok() ? std::string() : s.error();
}

}  // namespace

TEST(Features, IntegersAreCheckedForRangeGridAndSyntaxNamingTheSourceAndFeature) {
  const Feature w = integer(16, 2048, 4);
  EXPECT_EQ(refusal(w, "16"), "");
  EXPECT_EQ(refusal(w, "2048"), "");
  EXPECT_EQ(refusal(w, "0x40"), "");  // 64, as C reads it
  EXPECT_EQ(refusal(w, "4096"), "fake:cam: Width: 4096 is out of range [16, 2048] in steps of 4 px");
  EXPECT_EQ(refusal(w, "8"), "fake:cam: Width: 8 is out of range [16, 2048] in steps of 4 px");
  EXPECT_EQ(refusal(w, "18"), "fake:cam: Width: 18 is not on its grid [16, 2048] in steps of 4 px");
  EXPECT_EQ(refusal(w, "5.5"), "fake:cam: Width: '5.5' is not an integer");
  EXPECT_EQ(refusal(w, ""), "fake:cam: Width: '' is not an integer");
  EXPECT_EQ(refusal(w, "99999999999999999999999"), "fake:cam: Width: '99999999999999999999999' is not an integer");
}

TEST(Features, FloatsBooleansEnumerationsAndCommandsTakeOnlyTheirOwnValues) {
  Feature e;
  e.name = "ExposureTimeAbs";
  e.type = FeatureType::Float;
  e.access = FeatureAccess::ReadWrite;
  e.min = 10.0;
  e.max = 1e6;
  e.unit = "us";
  EXPECT_EQ(refusal(e, "2500.5"), "");
  EXPECT_EQ(refusal(e, "nan"), "fake:cam: ExposureTimeAbs: 'nan' is not a number");
  EXPECT_EQ(refusal(e, "inf"), "fake:cam: ExposureTimeAbs: 'inf' is not a number");
  EXPECT_EQ(refusal(e, "1"), "fake:cam: ExposureTimeAbs: 1 is out of range [10, 1000000] us");

  Feature b;
  b.name = "ReverseX";
  b.type = FeatureType::Boolean;
  b.access = FeatureAccess::ReadWrite;
  for (const char* ok : {"true", "false", "1", "0"}) EXPECT_EQ(refusal(b, ok), "") << ok;
  EXPECT_EQ(refusal(b, "yes"), "fake:cam: ReverseX: 'yes' is not a boolean (true, false, 1 or 0)");

  Feature p;
  p.name = "PixelFormat";
  p.type = FeatureType::Enumeration;
  p.access = FeatureAccess::ReadWrite;
  p.entries = {"Mono8", "Mono16"};
  EXPECT_EQ(refusal(p, "Mono16"), "");
  EXPECT_EQ(refusal(p, "mono16"), "fake:cam: PixelFormat: 'mono16' is not one of its entries (Mono8, Mono16)");

  Feature c;
  c.name = "TriggerSoftware";
  c.type = FeatureType::Command;
  c.access = FeatureAccess::WriteOnly;
  EXPECT_EQ(refusal(c, ""), "");
  EXPECT_EQ(refusal(c, "execute"), "");
  EXPECT_EQ(refusal(c, "3"), "fake:cam: TriggerSoftware is a command: set it to 'execute' (or nothing) to run it");
}

TEST(Features, ReadOnlyUnavailableAndCategoryFeaturesAreRefusedWithWhy) {
  Feature ro = integer(0, 4096, 1);
  ro.name = "SensorWidth";
  ro.access = FeatureAccess::ReadOnly;
  ro.value = "2048";
  EXPECT_EQ(refusal(ro, "1024"), "fake:cam: SensorWidth is read-only (its value is 2048)");
  Feature locked = integer(16, 2048, 4);
  locked.available = false;
  EXPECT_EQ(refusal(locked, "64"), "fake:cam: Width is not available now (another feature's setting locks it)");
  Feature cat;
  cat.name = "ImageFormatControl";
  cat.type = FeatureType::Category;
  EXPECT_EQ(refusal(cat, "1"), "fake:cam: ImageFormatControl is a category, not a feature that can be set");
}

TEST(Features, RequestsSplitAtTheFirstEqualsSign) {
  auto r = parseFeatureRequest("Width");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->name, "Width");
  EXPECT_FALSE(r->value.has_value());
  r = parseFeatureRequest("DeviceUserID=a=b");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->name, "DeviceUserID");
  EXPECT_EQ(*r->value, "a=b");
  r = parseFeatureRequest("TriggerSoftware=");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r->value, "");
  EXPECT_FALSE(parseFeatureRequest("=5").ok());
  EXPECT_EQ(parseFeatureRequest("=5").error(), "'=5': expected NAME or NAME=VALUE");
}
