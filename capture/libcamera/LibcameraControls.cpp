// LibcameraControls: ControlInfoMap entries described as Features, text values range-checked into a ControlList.
#include "capture/libcamera/LibcameraControls.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <utility>

#include <libcamera/control_ids.h>

#include "capture/BackendSupport.h"

namespace flame::capture {

namespace lc = libcamera;

namespace {

// libcamera 0.0.3 gives an enumerated control's values as numbers only; these are its enum names.
const std::map<std::string, std::vector<std::pair<int32_t, std::string>>>& enumNames() {
  namespace c = lc::controls;
  static const std::map<std::string, std::vector<std::pair<int32_t, std::string>>> names = {
      {"AeMeteringMode",
       {{c::MeteringCentreWeighted, "CentreWeighted"},
        {c::MeteringSpot, "Spot"},
        {c::MeteringMatrix, "Matrix"},
        {c::MeteringCustom, "Custom"}}},
      {"AeConstraintMode",
       {{c::ConstraintNormal, "Normal"},
        {c::ConstraintHighlight, "Highlight"},
        {c::ConstraintShadows, "Shadows"},
        {c::ConstraintCustom, "Custom"}}},
      {"AeExposureMode",
       {{c::ExposureNormal, "Normal"},
        {c::ExposureShort, "Short"},
        {c::ExposureLong, "Long"},
        {c::ExposureCustom, "Custom"}}},
      {"AwbMode",
       {{c::AwbAuto, "Auto"},
        {c::AwbIncandescent, "Incandescent"},
        {c::AwbTungsten, "Tungsten"},
        {c::AwbFluorescent, "Fluorescent"},
        {c::AwbIndoor, "Indoor"},
        {c::AwbDaylight, "Daylight"},
        {c::AwbCloudy, "Cloudy"},
        {c::AwbCustom, "Custom"}}},
      {"AfMode", {{c::AfModeManual, "Manual"}, {c::AfModeAuto, "Auto"}, {c::AfModeContinuous, "Continuous"}}},
      {"AfRange", {{c::AfRangeNormal, "Normal"}, {c::AfRangeMacro, "Macro"}, {c::AfRangeFull, "Full"}}},
      {"AfSpeed", {{c::AfSpeedNormal, "Normal"}, {c::AfSpeedFast, "Fast"}}},
      {"AfMetering", {{c::AfMeteringAuto, "Auto"}, {c::AfMeteringWindows, "Windows"}}},
      {"AfTrigger", {{c::AfTriggerStart, "Start"}, {c::AfTriggerCancel, "Cancel"}}},
      {"AfPause", {{c::AfPauseImmediate, "Immediate"}, {c::AfPauseDeferred, "Deferred"}, {c::AfPauseResume, "Resume"}}},
  };
  return names;
}

std::string entryName(const std::string& control, int32_t value) {
  const auto& names = enumNames();
  if (auto it = names.find(control); it != names.end())
    for (const auto& [v, n] : it->second)
      if (v == value) return n;
  return std::to_string(value);
}

std::string categoryOf(const std::string& name) {
  auto starts = [&](const char* p) { return name.rfind(p, 0) == 0; };
  if (starts("Ae") || name == "ExposureTime" || name == "ExposureValue" || name == "AnalogueGain" ||
      name == "DigitalGain")
    return "Exposure";
  if (starts("Awb") || starts("Colour") || starts("ColorCorrection")) return "Colour";
  if (starts("FrameDuration") || name == "SensorRollingShutterSkew") return "Timing";
  if (starts("Af") || name == "LensPosition") return "Focus";
  if (name == "Brightness" || name == "Contrast" || name == "Saturation" || name == "Sharpness" ||
      name == "ScalerCrop" || name == "NoiseReductionMode" || name == "SensorBlackLevels")
    return "Image";
  return "Other";
}

const std::vector<std::string>& categoryOrder() {
  static const std::vector<std::string> order = {"Exposure", "Image", "Colour", "Timing", "Focus", "Other"};
  return order;
}

std::string unitOf(const std::string& name) {
  if (name == "ExposureTime" || name == "FrameDuration" || name == "FrameDurationLimits") return "µs";
  if (name == "ColourTemperature") return "K";
  if (name == "LensPosition") return "dioptres";
  if (name == "SensorRollingShutterSkew") return "ns";
  return "";
}

// A scalar value as a double (for ranges); nullopt for none, arrays and other types.
std::optional<double> scalar(const lc::ControlValue& v) {
  if (v.isNone() || v.isArray()) return std::nullopt;
  switch (v.type()) {
    case lc::ControlTypeByte:
      return static_cast<double>(v.get<uint8_t>());
    case lc::ControlTypeInteger32:
      return static_cast<double>(v.get<int32_t>());
    case lc::ControlTypeInteger64:
      return static_cast<double>(v.get<int64_t>());
    case lc::ControlTypeFloat:
      return static_cast<double>(v.get<float>());
    default:
      return std::nullopt;
  }
}

// A value as the feature shows it: numbers as formatNumber writes them, booleans true/false, an
// enumeration by its entry's name, FrameDurationLimits "MIN,MAX", anything else libcamera's text.
std::string valueText(const std::string& name, const lc::ControlValue& v, bool enumerated) {
  if (v.isNone()) return "";
  if (!v.isArray()) {
    if (v.type() == lc::ControlTypeBool) return v.get<bool>() ? "true" : "false";
    if (enumerated && v.type() == lc::ControlTypeInteger32) return entryName(name, v.get<int32_t>());
    if (v.type() == lc::ControlTypeFloat) return formatNumber(static_cast<double>(v.get<float>()), 6);
    if (auto d = scalar(v)) return formatNumber(*d, 15);
  } else if (v.type() == lc::ControlTypeInteger64) {
    std::string out;
    for (int64_t x : v.get<lc::Span<const int64_t>>()) out += (out.empty() ? "" : ",") + std::to_string(x);
    return out;
  }
  return v.toString();
}

// libcamera 0.0.3's ControlId gives the element type only: these controls are arrays of it.
bool isArrayControl(const std::string& name) {
  return name == "ColourGains" || name == "SensorBlackLevels" || name == "ColourCorrectionMatrix" ||
         name == "FrameDurationLimits" || name == "AfWindows";
}

bool enumerated(const lc::ControlId& id, const lc::ControlInfo& info) {
  return id.type() == lc::ControlTypeInteger32 && !info.values().empty();
}

Feature describe(const lc::ControlId& id, const lc::ControlInfo& info, const lc::ControlList& current) {
  Feature f;
  f.name = id.name();
  f.displayName = libcameraDisplayName(f.name);
  f.category = categoryOf(f.name);
  f.depth = 1;
  f.unit = unitOf(f.name);
  f.access = FeatureAccess::ReadWrite;
  const bool isEnum = enumerated(id, info);
  const lc::ControlValue& now = current.contains(id.id()) ? current.get(id.id()) : info.def();
  f.value = valueText(f.name, now, isEnum);
  if (f.name == "FrameDurationLimits") {
    f.type = FeatureType::String;
    f.min = scalar(info.min());
    f.max = scalar(info.max());
    f.description = "the shortest and longest frame duration, MIN,MAX in µs (the frame rate's bounds)";
    return f;
  }
  if (isArrayControl(f.name) || now.isArray()) {
    f.type = FeatureType::String;  // shown as libcamera writes it, set by the backend's own means
    f.access = FeatureAccess::ReadOnly;
    return f;
  }
  switch (id.type()) {
    case lc::ControlTypeBool:
      f.type = FeatureType::Boolean;
      break;
    case lc::ControlTypeByte:
    case lc::ControlTypeInteger32:
    case lc::ControlTypeInteger64:
      if (isEnum) {
        f.type = FeatureType::Enumeration;
        for (const lc::ControlValue& v : info.values())
          if (!v.isArray() && v.type() == lc::ControlTypeInteger32)
            f.entries.push_back(entryName(f.name, v.get<int32_t>()));
        break;
      }
      f.type = FeatureType::Integer;
      f.min = scalar(info.min());
      f.max = scalar(info.max());
      f.increment = 1.0;
      break;
    case lc::ControlTypeFloat:
      f.type = FeatureType::Float;
      f.min = scalar(info.min());
      f.max = scalar(info.max());
      break;
    default:
      // Arrays, rectangles, sizes and strings: shown, set by the backend's own means (ROI, rate).
      f.type = FeatureType::String;
      f.access = FeatureAccess::ReadOnly;
      break;
  }
  return f;
}

bool parseInt64(std::string_view text, int64_t& out) {
  const std::string s(text);
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || end != s.c_str() + s.size()) return false;
  out = v;
  return true;
}

}  // namespace

std::string libcameraDisplayName(std::string_view name) {
  std::string out;
  for (std::size_t i = 0; i < name.size(); ++i) {
    // A new word at an upper-case letter that follows a lower-case one.
    if (i > 0 && std::isupper(static_cast<unsigned char>(name[i])) &&
        std::islower(static_cast<unsigned char>(name[i - 1])))
      out += ' ';
    out += name[i];
  }
  return out;
}

std::vector<Feature> libcameraFeatures(const lc::ControlInfoMap& info, const lc::ControlList& current) {
  std::map<std::string, std::vector<Feature>> byCategory;
  for (const auto& [id, ci] : info) byCategory[categoryOf(id->name())].push_back(describe(*id, ci, current));
  std::vector<Feature> tree;
  for (const std::string& category : categoryOrder()) {
    auto it = byCategory.find(category);
    if (it == byCategory.end()) continue;
    Feature c;
    c.name = category;
    c.displayName = category;
    c.type = FeatureType::Category;
    c.access = FeatureAccess::None;
    tree.push_back(c);
    std::sort(it->second.begin(), it->second.end(), [](const Feature& a, const Feature& b) { return a.name < b.name; });
    for (Feature& f : it->second) tree.push_back(std::move(f));
  }
  return tree;
}

Result<Feature> libcameraControlWrite(const lc::ControlInfoMap& info, const lc::ControlList& current,
                                      std::string_view name, std::string_view value, const std::string& origin,
                                      lc::ControlList& out) {
  const lc::ControlId* id = nullptr;
  const lc::ControlInfo* ci = nullptr;
  for (const auto& [cid, cinfo] : info)
    if (cid->name() == name) {
      id = cid;
      ci = &cinfo;
    }
  if (!id) {
    std::string known;
    std::vector<std::string> names;
    for (const auto& [cid, cinfo] : info) names.push_back(cid->name());
    std::sort(names.begin(), names.end());
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    return fail(origin + ": no control named " + std::string(name) +
                (known.empty() ? " (the camera lists none)" : " (the camera has: " + known + ")"));
  }
  Feature f = describe(*id, *ci, current);
  const std::string v(value);
  lc::ControlValue set;
  if (f.name == "FrameDurationLimits") {
    const std::size_t comma = v.find(',');
    int64_t lo = 0, hi = 0;
    if (comma == std::string::npos || !parseInt64(std::string_view(v).substr(0, comma), lo) ||
        !parseInt64(std::string_view(v).substr(comma + 1), hi))
      return fail(origin + ": " + f.name + ": '" + v + "' is not MIN,MAX (two integers, µs)");
    const double min = f.min.value_or(0.0), max = f.max.value_or(1e18);
    if (lo > hi || static_cast<double>(lo) < min || static_cast<double>(hi) > max)
      return fail(origin + ": " + f.name + ": " + v + " is out of range (MIN <= MAX within [" + formatNumber(min, 15) +
                  ", " + formatNumber(max, 15) + "] µs)");
    const int64_t pair[2] = {lo, hi};
    set = lc::ControlValue(lc::Span<const int64_t, 2>(pair));
    f.value = std::to_string(lo) + "," + std::to_string(hi);
  } else {
    FLAME_TRY(checkFeatureValue(f, v, origin));
    switch (id->type()) {
      case lc::ControlTypeBool:
        set = lc::ControlValue(v == "true" || v == "1");
        break;
      case lc::ControlTypeByte:
      case lc::ControlTypeInteger32:
      case lc::ControlTypeInteger64: {
        int64_t i = 0;
        if (f.type == FeatureType::Enumeration) {
          bool found = false;
          for (const lc::ControlValue& e : ci->values())
            if (!e.isArray() && e.type() == lc::ControlTypeInteger32 && entryName(f.name, e.get<int32_t>()) == v) {
              i = e.get<int32_t>();
              found = true;
            }
          if (!found) return fail(origin + ": " + f.name + ": '" + v + "' is not one of its entries");
        } else {
          // checkFeatureValue took it as an integer (also 0x…): read it the same way.
          i = std::strtoll(v.c_str(), nullptr, 0);
        }
        if (id->type() == lc::ControlTypeByte)
          set = lc::ControlValue(static_cast<uint8_t>(i));
        else if (id->type() == lc::ControlTypeInteger32)
          set = lc::ControlValue(static_cast<int32_t>(i));
        else
          set = lc::ControlValue(i);
        break;
      }
      case lc::ControlTypeFloat:
        set = lc::ControlValue(static_cast<float>(std::strtod(v.c_str(), nullptr)));
        break;
      default:
        return fail(origin + ": " + f.name + " cannot be set from text");
    }
    f.value = valueText(f.name, set, f.type == FeatureType::Enumeration);
  }
  out.set(id->id(), set);
  return f;
}

}  // namespace flame::capture
