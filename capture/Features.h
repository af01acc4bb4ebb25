// Features: a camera's settings as one tree (GenICam for Aravis), read, range-checked and set by name.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "capture/Result.h"

namespace flame::capture {

enum class FeatureType { Category, Integer, Float, Boolean, Enumeration, String, Command };
enum class FeatureAccess { None, ReadOnly, WriteOnly, ReadWrite };

/// One node of a source's feature tree, as read when it was listed. Categories hold the features
/// listed after them with a larger depth. Numbers are given as text in `value` exactly as the
/// camera reports them; ranges are those the camera reports at that moment (they may depend on
/// other features: Width's maximum on OffsetX).
struct Feature {
  std::string name;         ///< the feature's name, as `flamectl features SOURCE NAME` takes it
  std::string displayName;  ///< for people ("Exposure Time")
  std::string description;
  std::string category;  ///< the name of the category it is listed under ("" at the top)
  int depth = 0;         ///< 0 for the top categories
  FeatureType type = FeatureType::String;
  FeatureAccess access = FeatureAccess::None;
  bool available = true;  ///< false: implemented, but not usable now (another feature's value locks it)
  std::string value;      ///< the current value as text; "" for categories, commands and write-only features
  std::optional<double> min, max, increment;  ///< Integer and Float
  std::string unit;
  std::vector<std::string> entries;  ///< Enumeration: the entries that may be set now

  bool readable() const { return access == FeatureAccess::ReadOnly || access == FeatureAccess::ReadWrite; }
  bool writable() const { return access == FeatureAccess::WriteOnly || access == FeatureAccess::ReadWrite; }
};

std::string featureTypeName(FeatureType type);
std::string featureAccessName(FeatureAccess access);  ///< "RO", "WO", "RW" or "NA"

/// Checks `value` for a write to `feature` before it reaches the camera: writable and available,
/// of its type (an integer, a number, true/false/1/0, one of the entries; a command takes
/// "execute" or nothing), within [min, max] and on the increment's grid from min. The error is one
/// line naming `origin` (the source) and the feature, with what it accepts.
Status checkFeatureValue(const Feature& feature, std::string_view value, const std::string& origin);

/// Splits "NAME=VALUE" (value may be empty) or "NAME" (no value: a read). An empty name is an error.
struct FeatureRequest {
  std::string name;
  std::optional<std::string> value;
};
Result<FeatureRequest> parseFeatureRequest(std::string_view text);

/// The feature named `name` in `tree`, or nullptr.
const Feature* findFeature(const std::vector<Feature>& tree, std::string_view name);

}  // namespace flame::capture
