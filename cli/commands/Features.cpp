// flamectl features: a camera's feature tree (GenICam for Aravis cameras and the demo camera), one
// feature read, or set and read back.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "capture/BackendSupport.h"
#include "capture/CaptureSource.h"
#include "capture/Features.h"
#include "cli/Command.h"
#include "cli/Output.h"

namespace flame::cli {
namespace {

struct FeaturesArgs {
  std::string source;
  std::vector<std::string> items;
  bool json = false;
};

nlohmann::json toJson(const capture::Feature& f) {
  nlohmann::json j = {{"name", f.name},
                      {"display_name", f.displayName},
                      {"category", f.category},
                      {"depth", f.depth},
                      {"type", capture::featureTypeName(f.type)},
                      {"access", capture::featureAccessName(f.access)},
                      {"available", f.available}};
  if (f.type != capture::FeatureType::Category && f.type != capture::FeatureType::Command) j["value"] = f.value;
  if (f.min) j["min"] = *f.min;
  if (f.max) j["max"] = *f.max;
  if (f.increment) j["increment"] = *f.increment;
  if (!f.unit.empty()) j["unit"] = f.unit;
  if (f.type == capture::FeatureType::Enumeration) j["entries"] = f.entries;
  if (!f.description.empty()) j["description"] = f.description;
  return j;
}

// "Width  integer RW  512  [16, 2048] step 4 px"
std::string line(const capture::Feature& f) {
  if (f.type == capture::FeatureType::Category)
    return f.name + (f.displayName != f.name ? "  (" + f.displayName + ")" : "");
  std::string s = f.name + "  " + capture::featureTypeName(f.type) + " " + capture::featureAccessName(f.access);
  if (!f.available) s += " (not available now)";
  if (f.type == capture::FeatureType::String && f.readable())
    s += "  \"" + f.value + "\"";
  else if (!f.value.empty())
    s += "  " + f.value;
  if (f.min && f.max) s += "  [" + capture::formatNumber(*f.min, 10) + ", " + capture::formatNumber(*f.max, 10) + "]";
  if (f.increment && *f.increment != 1 && f.type == capture::FeatureType::Integer)
    s += " step " + capture::formatNumber(*f.increment, 10);
  if (!f.unit.empty()) s += " " + f.unit;
  if (!f.entries.empty()) {
    s += "  {";
    for (size_t i = 0; i < f.entries.size(); ++i) s += (i ? ", " : "") + f.entries[i];
    s += "}";
  }
  return s;
}

int runFeatures(const FeaturesArgs& a) {
  std::vector<capture::FeatureRequest> requests;
  for (const auto& item : a.items) {
    auto r = capture::parseFeatureRequest(item);
    if (!r) return reportError("features: " + r.error(), kUsageError);
    requests.push_back(*r);
  }
  auto source = capture::openSource(a.source);
  if (!source) return reportError(source.error());
  auto tree = (*source)->features();
  if (!tree) return reportError(tree.error());
  if (requests.empty()) {
    if (a.json) {
      nlohmann::json list = nlohmann::json::array();
      for (const auto& f : *tree) list.push_back(toJson(f));
      std::printf("%s\n", nlohmann::json{{"source", a.source}, {"features", list}}.dump(2).c_str());
    } else {
      for (const auto& f : *tree) std::printf("%*s%s\n", 2 * f.depth, "", line(f).c_str());
    }
    return kOk;
  }
  // Reads and writes in the order given; the first refused one stops the rest (nothing after it is set).
  nlohmann::json out = nlohmann::json::array();
  for (const auto& r : requests) {
    const capture::Feature* known = capture::findFeature(*tree, r.name);
    if (known == nullptr)
      return reportError(a.source + ": the camera has no feature '" + r.name + "' (flamectl features " + a.source +
                         " lists them)");
    capture::Feature f = *known;
    if (r.value) {
      auto set = (*source)->setFeature(r.name, *r.value);
      if (!set) return reportError(set.error());
      f = *set;
      f.category = known->category;
      f.depth = known->depth;
      // A write may change other features (Width's range follows OffsetX): read the tree again.
      auto again = (*source)->features();
      if (!again) return reportError(again.error());
      tree = std::move(again);
    }
    if (a.json)
      out.push_back(toJson(f));
    else
      std::printf("%s\n", line(f).c_str());
  }
  if (a.json) std::printf("%s\n", nlohmann::json{{"source", a.source}, {"features", out}}.dump(2).c_str());
  return kOk;
}

const bool registered = registerCommand(
    {"features", "List a camera's features, read one, or set one (NAME=VALUE) and read it back", 17,
     [](CLI::App& app, const GlobalOptions&) -> std::function<int()> {
       auto a = std::make_shared<FeaturesArgs>();
       app.add_option("source", a->source, "Camera URI: fake:NAME (the demo camera), aravis:ID, v4l2:…, libcamera:…")
           ->required();
       app.add_option("items", a->items,
                      "NAME reads a feature; NAME=VALUE sets it (range-checked) and reads it back; "
                      "none lists the tree");
       app.add_flag("--json", a->json, "Print JSON");
       return [a] { return runFeatures(*a); };
     }});

}  // namespace
}  // namespace flame::cli
