// Features: names, the value check every backend applies before a write, and "NAME=VALUE" requests.
#include "capture/Features.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "capture/BackendSupport.h"

namespace flame::capture {

namespace {

bool parseInteger(std::string_view text, long long& out) {
  const std::string s(text);
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(s.c_str(), &end, 0);
  return errno == 0 && end == s.c_str() + s.size();
}

bool parseNumber(std::string_view text, double& out) {
  const std::string s(text);
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

std::string rangeText(const Feature& f) {
  std::string r;
  if (f.min && f.max) r = "[" + formatNumber(*f.min, 10) + ", " + formatNumber(*f.max, 10) + "]";
  if (f.increment && *f.increment > 0 && f.type == FeatureType::Integer && *f.increment != 1)
    r += " in steps of " + formatNumber(*f.increment, 10);
  if (!f.unit.empty()) r += " " + f.unit;
  return r;
}

}  // namespace

std::string featureTypeName(FeatureType type) {
  switch (type) {
    case FeatureType::Category:
      return "category";
    case FeatureType::Integer:
      return "integer";
    case FeatureType::Float:
      return "float";
    case FeatureType::Boolean:
      return "boolean";
    case FeatureType::Enumeration:
      return "enumeration";
    case FeatureType::String:
      return "string";
    case FeatureType::Command:
      return "command";
  }
  return "string";
}

std::string featureAccessName(FeatureAccess access) {
  switch (access) {
    case FeatureAccess::ReadOnly:
      return "RO";
    case FeatureAccess::WriteOnly:
      return "WO";
    case FeatureAccess::ReadWrite:
      return "RW";
    case FeatureAccess::None:
      break;
  }
  return "NA";
}

Status checkFeatureValue(const Feature& f, std::string_view value, const std::string& origin) {
  const std::string who = origin + ": " + f.name;
  if (f.type == FeatureType::Category) return fail(who + " is a category, not a feature that can be set");
  if (!f.writable())
    return fail(who + " is " + (f.access == FeatureAccess::ReadOnly ? "read-only" : "not accessible") +
                (f.value.empty() ? "" : " (its value is " + f.value + ")"));
  if (!f.available) return fail(who + " is not available now (another feature's setting locks it)");
  const std::string v(value);
  switch (f.type) {
    case FeatureType::Integer: {
      long long i = 0;
      if (!parseInteger(v, i)) return fail(who + ": '" + v + "' is not an integer");
      const double d = static_cast<double>(i);
      if ((f.min && d < *f.min) || (f.max && d > *f.max))
        return fail(who + ": " + v + " is out of range " + rangeText(f));
      if (f.min && f.increment && *f.increment > 1) {
        const double steps = (d - *f.min) / *f.increment;
        if (std::abs(steps - std::round(steps)) > 1e-9)
          return fail(who + ": " + v + " is not on its grid " + rangeText(f));
      }
      return {};
    }
    case FeatureType::Float: {
      double d = 0;
      if (!parseNumber(v, d)) return fail(who + ": '" + v + "' is not a number");
      if ((f.min && d < *f.min) || (f.max && d > *f.max))
        return fail(who + ": " + v + " is out of range " + rangeText(f));
      return {};
    }
    case FeatureType::Boolean:
      if (v == "true" || v == "false" || v == "1" || v == "0") return {};
      return fail(who + ": '" + v + "' is not a boolean (true, false, 1 or 0)");
    case FeatureType::Enumeration: {
      for (const auto& e : f.entries)
        if (e == v) return {};
      std::string list;
      for (const auto& e : f.entries) list += (list.empty() ? "" : ", ") + e;
      return fail(who + ": '" + v + "' is not one of its entries (" + list + ")");
    }
    case FeatureType::Command:
      if (v.empty() || v == "execute") return {};
      return fail(who + " is a command: set it to 'execute' (or nothing) to run it");
    case FeatureType::String:
    case FeatureType::Category:
      return {};
  }
  return {};
}

Result<FeatureRequest> parseFeatureRequest(std::string_view text) {
  FeatureRequest r;
  const auto eq = text.find('=');
  r.name = std::string(text.substr(0, eq));
  if (eq != std::string_view::npos) r.value = std::string(text.substr(eq + 1));
  if (r.name.empty()) return fail("'" + std::string(text) + "': expected NAME or NAME=VALUE");
  return r;
}

const Feature* findFeature(const std::vector<Feature>& tree, std::string_view name) {
  for (const auto& f : tree)
    if (f.name == name) return &f;
  return nullptr;
}

}  // namespace flame::capture
