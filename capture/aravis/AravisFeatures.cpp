// AravisFeatures: walks ArvGc categories from "Root"; values, ranges, units and entries per node type.
#include "capture/aravis/AravisFeatures.h"

#include <cmath>
#include <cstdlib>
#include <set>

#include <arv.h>

namespace flame::capture {

std::string takeMessage(GError*& error) {
  std::string message = error != nullptr && error->message != nullptr ? error->message : "unknown error";
  g_clear_error(&error);
  return message;
}

namespace {

std::string text(const char* s) { return s != nullptr ? s : ""; }

FeatureAccess accessOf(ArvGcFeatureNode* node) {
  switch (arv_gc_feature_node_get_actual_access_mode(node)) {
    case ARV_GC_ACCESS_MODE_RO:
      return FeatureAccess::ReadOnly;
    case ARV_GC_ACCESS_MODE_WO:
      return FeatureAccess::WriteOnly;
    case ARV_GC_ACCESS_MODE_RW:
      return FeatureAccess::ReadWrite;
    default:
      return FeatureAccess::None;
  }
}

// The feature behind one node; false when the node is not a feature or is not implemented.
bool describe(ArvGcNode* node, Feature& f) {
  if (!ARV_IS_GC_FEATURE_NODE(node)) return false;
  auto* fn = ARV_GC_FEATURE_NODE(node);
  GError* err = nullptr;
  const bool implemented = arv_gc_feature_node_is_implemented(fn, &err);
  if (err != nullptr) g_clear_error(&err);
  if (!implemented) return false;
  f.name = text(arv_gc_feature_node_get_name(fn));
  f.displayName = text(arv_gc_feature_node_get_display_name(fn));
  if (f.displayName.empty()) f.displayName = f.name;
  f.description = text(arv_gc_feature_node_get_description(fn));
  if (f.description.empty()) f.description = text(arv_gc_feature_node_get_tooltip(fn));
  f.available = arv_gc_feature_node_is_available(fn, &err);
  if (err != nullptr) {
    g_clear_error(&err);
    f.available = false;
  }
  f.access = accessOf(fn);
  if (ARV_IS_GC_CATEGORY(node)) {
    f.type = FeatureType::Category;
    f.access = FeatureAccess::None;
    return true;
  }
  const bool read = f.available && f.readable();
  if (ARV_IS_GC_ENUMERATION(node)) {
    f.type = FeatureType::Enumeration;
    auto* e = ARV_GC_ENUMERATION(node);
    guint n = 0;
    const char** values = arv_gc_enumeration_dup_available_string_values(e, &n, &err);
    if (err != nullptr) g_clear_error(&err);
    for (guint i = 0; values != nullptr && i < n; ++i) f.entries.push_back(text(values[i]));
    g_free(values);
    if (read) {
      f.value = text(arv_gc_enumeration_get_string_value(e, &err));
      if (err != nullptr) g_clear_error(&err);
    }
  } else if (ARV_IS_GC_BOOLEAN(node)) {
    f.type = FeatureType::Boolean;
    if (read) {
      const gboolean v = arv_gc_boolean_get_value(ARV_GC_BOOLEAN(node), &err);
      f.value = err != nullptr ? "" : (v ? "true" : "false");
      if (err != nullptr) g_clear_error(&err);
    }
  } else if (ARV_IS_GC_COMMAND(node)) {
    f.type = FeatureType::Command;
  } else if (ARV_IS_GC_INTEGER(node)) {
    f.type = FeatureType::Integer;
    auto* i = ARV_GC_INTEGER(node);
    const gint64 lo = arv_gc_integer_get_min(i, &err);
    if (err == nullptr) f.min = static_cast<double>(lo);
    g_clear_error(&err);
    const gint64 hi = arv_gc_integer_get_max(i, &err);
    if (err == nullptr) f.max = static_cast<double>(hi);
    g_clear_error(&err);
    const gint64 inc = arv_gc_integer_get_inc(i, &err);
    if (err == nullptr && inc > 0) f.increment = static_cast<double>(inc);
    g_clear_error(&err);
    f.unit = text(arv_gc_integer_get_unit(i));
    if (read) {
      const gint64 v = arv_gc_integer_get_value(i, &err);
      f.value = err != nullptr ? "" : std::to_string(v);
      g_clear_error(&err);
    }
  } else if (ARV_IS_GC_FLOAT(node)) {
    f.type = FeatureType::Float;
    auto* x = ARV_GC_FLOAT(node);
    const double lo = arv_gc_float_get_min(x, &err);
    if (err == nullptr && std::isfinite(lo) && std::abs(lo) < 1e300) f.min = lo;
    g_clear_error(&err);
    const double hi = arv_gc_float_get_max(x, &err);
    if (err == nullptr && std::isfinite(hi) && std::abs(hi) < 1e300) f.max = hi;
    g_clear_error(&err);
    f.unit = text(arv_gc_float_get_unit(x));
    if (read) {
      const double v = arv_gc_float_get_value(x, &err);
      if (err == nullptr) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.10g", v);
        f.value = buf;
      }
      g_clear_error(&err);
    }
  } else if (ARV_IS_GC_STRING(node)) {
    f.type = FeatureType::String;
    if (read) {
      f.value = text(arv_gc_string_get_value(ARV_GC_STRING(node), &err));
      g_clear_error(&err);
    }
  } else {
    // Another kind of feature node (a register): its value as text, as Aravis gives it.
    f.type = FeatureType::String;
    if (read) {
      f.value = text(arv_gc_feature_node_get_value_as_string(fn, &err));
      g_clear_error(&err);
    }
  }
  return true;
}

void walk(ArvGc* gc, const char* name, const std::string& parent, int depth, std::set<std::string>& seen,
          std::vector<Feature>& out) {
  if (name == nullptr || !seen.insert(name).second || depth > 32) return;
  ArvGcNode* node = arv_gc_get_node(gc, name);
  if (node == nullptr) return;
  Feature f;
  if (!describe(node, f)) return;
  f.category = parent;
  f.depth = depth;
  const bool category = f.type == FeatureType::Category;
  const std::string self = f.name;
  out.push_back(std::move(f));
  if (!category) return;
  for (const GSList* l = arv_gc_category_get_features(ARV_GC_CATEGORY(node)); l != nullptr; l = l->next)
    walk(gc, static_cast<const char*>(l->data), self, depth + 1, seen, out);
}

}  // namespace

Result<std::vector<Feature>> readGenicamFeatures(ArvDevice* device, const std::string& origin) {
  ArvGc* gc = device != nullptr ? arv_device_get_genicam(device) : nullptr;
  if (gc == nullptr) return fail(origin + ": the camera has no GenICam description");
  std::vector<Feature> out;
  std::set<std::string> seen;
  ArvGcNode* root = arv_gc_get_node(gc, "Root");
  if (root == nullptr || !ARV_IS_GC_CATEGORY(root))
    return fail(origin + ": the camera's GenICam description has no Root category");
  for (const GSList* l = arv_gc_category_get_features(ARV_GC_CATEGORY(root)); l != nullptr; l = l->next)
    walk(gc, static_cast<const char*>(l->data), "", 0, seen, out);
  return out;
}

Result<Feature> readGenicamFeature(ArvDevice* device, std::string_view name, const std::string& origin) {
  ArvGc* gc = device != nullptr ? arv_device_get_genicam(device) : nullptr;
  if (gc == nullptr) return fail(origin + ": the camera has no GenICam description");
  const std::string n(name);
  ArvGcNode* node = arv_gc_get_node(gc, n.c_str());
  Feature f;
  if (node == nullptr || !describe(node, f))
    return fail(origin + ": the camera has no feature '" + n + "' (flamectl features " + origin + " lists them)");
  return f;
}

Result<Feature> writeGenicamFeature(ArvDevice* device, std::string_view name, std::string_view value,
                                    const std::string& origin) {
  auto before = readGenicamFeature(device, name, origin);
  if (!before) return before;
  FLAME_TRY(checkFeatureValue(*before, value, origin));
  ArvGcNode* node = arv_gc_get_node(arv_device_get_genicam(device), before->name.c_str());
  const std::string v(value);
  GError* err = nullptr;
  switch (before->type) {
    case FeatureType::Integer:
      arv_gc_integer_set_value(ARV_GC_INTEGER(node), std::strtoll(v.c_str(), nullptr, 0), &err);
      break;
    case FeatureType::Float:
      arv_gc_float_set_value(ARV_GC_FLOAT(node), std::strtod(v.c_str(), nullptr), &err);
      break;
    case FeatureType::Boolean:
      arv_gc_boolean_set_value(ARV_GC_BOOLEAN(node), v == "true" || v == "1", &err);
      break;
    case FeatureType::Enumeration:
      arv_gc_enumeration_set_string_value(ARV_GC_ENUMERATION(node), v.c_str(), &err);
      break;
    case FeatureType::Command:
      arv_gc_command_execute(ARV_GC_COMMAND(node), &err);
      break;
    case FeatureType::String:
      if (ARV_IS_GC_STRING(node))
        arv_gc_string_set_value(ARV_GC_STRING(node), v.c_str(), &err);
      else
        arv_gc_feature_node_set_value_from_string(ARV_GC_FEATURE_NODE(node), v.c_str(), &err);
      break;
    case FeatureType::Category:
      break;
  }
  if (err != nullptr) return fail(origin + ": cannot set " + before->name + " to '" + v + "': " + takeMessage(err));
  return readGenicamFeature(device, name, origin);
}

}  // namespace flame::capture
