// Tests of the libcamera controls as Features, on real libcamera ControlInfoMap / ControlList objects (no camera).
#include <gtest/gtest.h>

#ifdef FLAME_HAVE_LIBCAMERA
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <libcamera/control_ids.h>
#include <libcamera/controls.h>

#include "capture/libcamera/LibcameraControls.h"

namespace flame::capture {
namespace {

namespace lc = libcamera;
namespace ctl = libcamera::controls;

// The controls a raw sensor pipeline typically lists (as libcamera's simple and rkisp1 pipelines do).
lc::ControlInfoMap cameraControls() {
  lc::ControlInfoMap::Map m;
  m.emplace(&ctl::ExposureTime, lc::ControlInfo(int32_t{100}, int32_t{66666}, int32_t{10000}));
  m.emplace(&ctl::AnalogueGain, lc::ControlInfo(1.0f, 16.0f, 1.0f));
  m.emplace(&ctl::AeEnable, lc::ControlInfo(false, true, true));
  m.emplace(&ctl::FrameDurationLimits, lc::ControlInfo(int64_t{33333}, int64_t{1000000}, int64_t{33333}));
  m.emplace(&ctl::Brightness, lc::ControlInfo(-1.0f, 1.0f, 0.0f));
  m.emplace(&ctl::AwbMode, lc::ControlInfo(lc::Span<const lc::ControlValue>(ctl::AwbModeValues)));
  m.emplace(&ctl::ColourGains, lc::ControlInfo(0.0f, 32.0f));
  return lc::ControlInfoMap(std::move(m), ctl::controls);
}

const Feature& feature(const std::vector<Feature>& tree, const std::string& name) {
  const Feature* f = findFeature(tree, name);
  if (!f) {
    static const Feature none;
    ADD_FAILURE() << name << " is not in the tree";
    return none;
  }
  return *f;
}

std::vector<std::string> names(const std::vector<Feature>& tree) {
  std::vector<std::string> out;
  for (const Feature& f : tree) out.push_back(f.name);
  return out;
}

TEST(LibcameraControls, EveryControlBecomesAFeatureUnderItsCategoryWithTypeRangeUnitAndAccess) {
  const lc::ControlInfoMap info = cameraControls();
  const std::vector<Feature> tree = libcameraFeatures(info, lc::ControlList(info));
  EXPECT_EQ(names(tree),
            (std::vector<std::string>{"Exposure", "AeEnable", "AnalogueGain", "ExposureTime", "Image", "Brightness",
                                      "Colour", "AwbMode", "ColourGains", "Timing", "FrameDurationLimits"}));
  const Feature& category = feature(tree, "Exposure");
  EXPECT_EQ(category.type, FeatureType::Category);
  EXPECT_EQ(category.depth, 0);

  const Feature& exposure = feature(tree, "ExposureTime");
  EXPECT_EQ(exposure.displayName, "Exposure Time");
  EXPECT_EQ(exposure.category, "Exposure");
  EXPECT_EQ(exposure.depth, 1);
  EXPECT_EQ(exposure.type, FeatureType::Integer);
  EXPECT_EQ(exposure.access, FeatureAccess::ReadWrite);
  EXPECT_EQ(exposure.min, 100.0);
  EXPECT_EQ(exposure.max, 66666.0);
  EXPECT_EQ(exposure.unit, "µs");
  EXPECT_EQ(exposure.value, "10000") << "no metadata yet: the default";

  const Feature& gain = feature(tree, "AnalogueGain");
  EXPECT_EQ(gain.type, FeatureType::Float);
  EXPECT_EQ(gain.min, 1.0);
  EXPECT_EQ(gain.max, 16.0);
  EXPECT_EQ(gain.value, "1");

  const Feature& ae = feature(tree, "AeEnable");
  EXPECT_EQ(ae.displayName, "Ae Enable");
  EXPECT_EQ(ae.type, FeatureType::Boolean);
  EXPECT_EQ(ae.value, "true");

  const Feature& awb = feature(tree, "AwbMode");
  EXPECT_EQ(awb.type, FeatureType::Enumeration);
  EXPECT_EQ(awb.category, "Colour");
  EXPECT_EQ(awb.entries, (std::vector<std::string>{"Auto", "Incandescent", "Tungsten", "Fluorescent", "Indoor",
                                                   "Daylight", "Cloudy", "Custom"}));

  const Feature& limits = feature(tree, "FrameDurationLimits");
  EXPECT_EQ(limits.type, FeatureType::String);
  EXPECT_EQ(limits.access, FeatureAccess::ReadWrite);
  EXPECT_EQ(limits.category, "Timing");
  EXPECT_EQ(limits.unit, "µs");
  EXPECT_EQ(limits.min, 33333.0);
  EXPECT_EQ(limits.max, 1000000.0);

  const Feature& colourGains = feature(tree, "ColourGains");
  EXPECT_EQ(colourGains.type, FeatureType::String);
  EXPECT_EQ(colourGains.access, FeatureAccess::ReadOnly) << "an array is not set from text";
}

TEST(LibcameraControls, TheValuesShownAreThoseARequestsMetadataReports) {
  const lc::ControlInfoMap info = cameraControls();
  lc::ControlList metadata(ctl::controls);
  metadata.set(ctl::ExposureTime, int32_t{12345});
  metadata.set(ctl::AnalogueGain, 2.5f);
  metadata.set(ctl::AeEnable, false);
  metadata.set(ctl::AwbMode, int32_t{ctl::AwbDaylight});
  const int64_t limits[2] = {40000, 50000};
  metadata.set(ctl::FrameDurationLimits, lc::Span<const int64_t, 2>(limits));
  const std::vector<Feature> tree = libcameraFeatures(info, metadata);
  EXPECT_EQ(feature(tree, "ExposureTime").value, "12345");
  EXPECT_EQ(feature(tree, "AnalogueGain").value, "2.5");
  EXPECT_EQ(feature(tree, "AeEnable").value, "false");
  EXPECT_EQ(feature(tree, "AwbMode").value, "Daylight");
  EXPECT_EQ(feature(tree, "FrameDurationLimits").value, "40000,50000");
  EXPECT_EQ(feature(tree, "Brightness").value, "0") << "not in the metadata: the default";
}

TEST(LibcameraControls, AWriteInRangeIsSetInTheControlListToQueueInTheControlsType) {
  const lc::ControlInfoMap info = cameraControls();
  const lc::ControlList none(info);
  lc::ControlList out(info);
  auto e = libcameraControlWrite(info, none, "ExposureTime", "20000", "libcamera:cam0", out);
  ASSERT_TRUE(e.ok()) << e.error();
  EXPECT_EQ(e->value, "20000");
  EXPECT_EQ(out.get(ctl::ExposureTime), 20000);
  auto g = libcameraControlWrite(info, none, "AnalogueGain", "4.5", "libcamera:cam0", out);
  ASSERT_TRUE(g.ok()) << g.error();
  EXPECT_FLOAT_EQ(out.get(ctl::AnalogueGain).value_or(0.0f), 4.5f);
  ASSERT_TRUE(libcameraControlWrite(info, none, "AeEnable", "false", "libcamera:cam0", out).ok());
  EXPECT_EQ(out.get(ctl::AeEnable), false);
  auto awb = libcameraControlWrite(info, none, "AwbMode", "Daylight", "libcamera:cam0", out);
  ASSERT_TRUE(awb.ok()) << awb.error();
  EXPECT_EQ(awb->value, "Daylight");
  EXPECT_EQ(out.get(ctl::AwbMode), int32_t{ctl::AwbDaylight});
  auto limits = libcameraControlWrite(info, none, "FrameDurationLimits", "33333,50000", "libcamera:cam0", out);
  ASSERT_TRUE(limits.ok()) << limits.error();
  EXPECT_EQ(limits->value, "33333,50000");
  const auto pair = out.get(ctl::FrameDurationLimits);
  ASSERT_TRUE(pair.has_value());
  EXPECT_EQ((*pair)[0], 33333);
  EXPECT_EQ((*pair)[1], 50000);
  EXPECT_EQ(out.size(), 5u);
}

TEST(LibcameraControls, ABadWriteIsRefusedInOneLineNamingTheCameraAndTheControlAndQueuesNothing) {
  const lc::ControlInfoMap info = cameraControls();
  const lc::ControlList none(info);
  struct Case {
    std::string name, value, says;
  };
  const std::vector<Case> cases = {
      {"ExposureTime", "99", "libcamera:cam0: ExposureTime: 99 is out of range [100, 66666] µs"},
      {"ExposureTime", "fast", "ExposureTime: 'fast' is not an integer"},
      {"AnalogueGain", "32", "AnalogueGain: 32 is out of range [1, 16]"},
      {"AeEnable", "maybe", "AeEnable: 'maybe' is not a boolean"},
      {"AwbMode", "Sunny", "AwbMode: 'Sunny' is not one of its entries (Auto, Incandescent"},
      {"FrameDurationLimits", "40000", "FrameDurationLimits: '40000' is not MIN,MAX"},
      {"FrameDurationLimits", "50000,40000", "FrameDurationLimits: 50000,40000 is out of range (MIN <= MAX"},
      {"FrameDurationLimits", "1000,40000", "is out of range (MIN <= MAX within [33333, 1000000] µs)"},
      {"ColourGains", "1,1", "libcamera:cam0: ColourGains is read-only"},
      {"Nope", "1", "libcamera:cam0: no control named Nope (the camera has: AeEnable, AnalogueGain, AwbMode"},
  };
  for (const Case& c : cases) {
    lc::ControlList out(info);
    auto r = libcameraControlWrite(info, none, c.name, c.value, "libcamera:cam0", out);
    ASSERT_FALSE(r.ok()) << c.name << "=" << c.value << " was accepted";
    EXPECT_NE(r.error().find(c.says), std::string::npos) << "wanted '" << c.says << "' in " << r.error();
    EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
    EXPECT_TRUE(out.empty()) << c.name << "=" << c.value << " queued something";
  }
}

TEST(LibcameraControls, DisplayNamesSplitTheControlNameIntoWords) {
  EXPECT_EQ(libcameraDisplayName("FrameDurationLimits"), "Frame Duration Limits");
  EXPECT_EQ(libcameraDisplayName("AeEnable"), "Ae Enable");
  EXPECT_EQ(libcameraDisplayName("Brightness"), "Brightness");
  EXPECT_EQ(libcameraDisplayName(""), "");
}

}  // namespace
}  // namespace flame::capture
#endif
