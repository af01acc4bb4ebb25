// V4l2Controls: VIDIOC_QUERYCTRL enumeration, VIDIOC_QUERYMENU items, VIDIOC_G_CTRL / S_CTRL values.
#include "capture/v4l2/V4l2Controls.h"

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace flame::capture {

namespace {

std::string className(uint32_t cls) {
  switch (cls) {
    case V4L2_CTRL_CLASS_USER:
      return "user_controls";
    case V4L2_CTRL_CLASS_CAMERA:
      return "camera_controls";
    case V4L2_CTRL_CLASS_IMAGE_SOURCE:
      return "image_source_controls";
    case V4L2_CTRL_CLASS_IMAGE_PROC:
      return "image_processing_controls";
    default:
      return "controls_" + std::to_string(cls >> 16);
  }
}

std::string nameOf(const v4l2_queryctrl& q) {
  return std::string(reinterpret_cast<const char*>(q.name),
                     strnlen(reinterpret_cast<const char*>(q.name), sizeof q.name));
}

std::vector<std::string> menuOf(V4l2Device& device, int fd, const v4l2_queryctrl& q) {
  std::vector<std::string> items;
  if (q.type != V4L2_CTRL_TYPE_MENU && q.type != V4L2_CTRL_TYPE_INTEGER_MENU) return items;
  for (int64_t i = q.minimum; i <= q.maximum && i - q.minimum < 256; ++i) {
    v4l2_querymenu m{};
    m.id = q.id;
    m.index = static_cast<uint32_t>(i);
    if (device.ioctl(fd, VIDIOC_QUERYMENU, &m) != 0) {
      items.emplace_back();  // an index the driver skips: keep the positions
      continue;
    }
    if (q.type == V4L2_CTRL_TYPE_INTEGER_MENU)
      items.push_back(std::to_string(m.value));
    else
      items.emplace_back(reinterpret_cast<const char*>(m.name),
                         strnlen(reinterpret_cast<const char*>(m.name), sizeof m.name));
  }
  return items;
}

bool readable(const v4l2_queryctrl& q) {
  return q.type != V4L2_CTRL_TYPE_BUTTON && q.type != V4L2_CTRL_TYPE_CTRL_CLASS &&
         !(q.flags & V4L2_CTRL_FLAG_WRITE_ONLY);
}

// The control's feature as it is now, or false when `name` is none of them.
bool find(V4l2Device& device, int fd, std::string_view name, v4l2_queryctrl& out) {
  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (device.ioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
    if (!(q.flags & V4L2_CTRL_FLAG_DISABLED) && q.type != V4L2_CTRL_TYPE_CTRL_CLASS &&
        v4l2ControlName(nameOf(q)) == name) {
      out = q;
      return true;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  return false;
}

Feature describe(V4l2Device& device, int fd, const v4l2_queryctrl& q, const std::string& category) {
  int64_t value = 0;
  bool read = false;
  if (readable(q)) {
    v4l2_control v{};
    v.id = q.id;
    read = device.ioctl(fd, VIDIOC_G_CTRL, &v) == 0;
    if (read) value = v.value;
  }
  Feature f = v4l2Feature(q, value, menuOf(device, fd, q), category);
  if (!read) f.value.clear();  // a 64-bit or compound control (VIDIOC_G_EXT_CTRLS), or a failed read
  return f;
}

}  // namespace

std::string v4l2ControlName(std::string_view name) {
  std::string out;
  bool gap = false;
  for (unsigned char c : name) {
    if (std::isalnum(c)) {
      if (gap && !out.empty()) out += '_';
      out += static_cast<char>(std::tolower(c));
      gap = false;
    } else {
      gap = true;
    }
  }
  return out;
}

Feature v4l2Feature(const v4l2_queryctrl& q, int64_t value, const std::vector<std::string>& menu,
                    const std::string& category) {
  Feature f;
  f.displayName = nameOf(q);
  f.name = v4l2ControlName(f.displayName);
  f.category = category;
  f.depth = category.empty() ? 0 : 1;
  const bool ro = (q.flags & V4L2_CTRL_FLAG_READ_ONLY) != 0, wo = (q.flags & V4L2_CTRL_FLAG_WRITE_ONLY) != 0;
  f.access = ro ? FeatureAccess::ReadOnly : wo ? FeatureAccess::WriteOnly : FeatureAccess::ReadWrite;
  f.available = !(q.flags & (V4L2_CTRL_FLAG_INACTIVE | V4L2_CTRL_FLAG_GRABBED | V4L2_CTRL_FLAG_DISABLED));
  switch (q.type) {
    case V4L2_CTRL_TYPE_CTRL_CLASS:
      f.type = FeatureType::Category;
      f.name = className(V4L2_CTRL_ID2CLASS(q.id));
      f.category.clear();
      f.depth = 0;
      f.access = FeatureAccess::None;
      return f;
    case V4L2_CTRL_TYPE_BOOLEAN:
      f.type = FeatureType::Boolean;
      f.value = value != 0 ? "true" : "false";
      break;
    case V4L2_CTRL_TYPE_MENU:
    case V4L2_CTRL_TYPE_INTEGER_MENU: {
      f.type = FeatureType::Enumeration;
      for (const auto& item : menu)
        if (!item.empty()) f.entries.push_back(item);
      const int64_t index = value - q.minimum;
      if (index >= 0 && index < static_cast<int64_t>(menu.size())) f.value = menu[static_cast<size_t>(index)];
      break;
    }
    case V4L2_CTRL_TYPE_BUTTON:
      f.type = FeatureType::Command;
      f.access = FeatureAccess::WriteOnly;
      break;
    case V4L2_CTRL_TYPE_STRING:
      f.type = FeatureType::String;
      f.access = FeatureAccess::ReadOnly;  // strings need VIDIOC_G_EXT_CTRLS, not read here
      f.available = false;
      break;
    default:  // INTEGER, INTEGER64, BITMASK, U8/U16/U32
      f.type = FeatureType::Integer;
      f.min = static_cast<double>(q.minimum);
      f.max = static_cast<double>(q.maximum);
      f.increment = static_cast<double>(q.step > 0 ? q.step : 1);
      f.value = std::to_string(value);
      break;
  }
  if (!readable(q)) f.value.clear();
  return f;
}

Result<std::vector<Feature>> readV4l2Features(V4l2Device& device, int fd, const std::string& origin) {
  std::vector<Feature> out;
  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  uint32_t currentClass = 0;
  std::string category;
  int guard = 0;
  while (device.ioctl(fd, VIDIOC_QUERYCTRL, &q) == 0 && ++guard < 4096) {
    if (!(q.flags & V4L2_CTRL_FLAG_DISABLED)) {
      const uint32_t cls = V4L2_CTRL_ID2CLASS(q.id);
      if (cls != currentClass || q.type == V4L2_CTRL_TYPE_CTRL_CLASS) {
        currentClass = cls;
        if (q.type == V4L2_CTRL_TYPE_CTRL_CLASS) {
          out.push_back(v4l2Feature(q, 0, {}, ""));
        } else {
          Feature c;
          c.type = FeatureType::Category;
          c.name = c.displayName = className(cls);
          out.push_back(c);
        }
        category = out.back().name;
      }
      if (q.type != V4L2_CTRL_TYPE_CTRL_CLASS) out.push_back(describe(device, fd, q, category));
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  if (out.empty()) return fail(origin + ": the device lists no controls");
  return out;
}

Result<Feature> writeV4l2Feature(V4l2Device& device, int fd, std::string_view name, std::string_view value,
                                 const std::string& origin) {
  v4l2_queryctrl q{};
  if (!find(device, fd, name, q))
    return fail(origin + ": the device has no control '" + std::string(name) + "' (flamectl features " + origin +
                " lists them)");
  const Feature before = describe(device, fd, q, "");
  FLAME_TRY(checkFeatureValue(before, value, origin));
  const std::string v(value);
  v4l2_control c{};
  c.id = q.id;
  switch (before.type) {
    case FeatureType::Boolean:
      c.value = (v == "true" || v == "1") ? 1 : 0;
      break;
    case FeatureType::Enumeration: {
      const auto menu = menuOf(device, fd, q);
      for (size_t i = 0; i < menu.size(); ++i)
        if (menu[i] == v) c.value = static_cast<int32_t>(q.minimum + static_cast<int64_t>(i));
      break;
    }
    case FeatureType::Command:
      c.value = 1;
      break;
    default:
      c.value = static_cast<int32_t>(std::strtoll(v.c_str(), nullptr, 0));
      break;
  }
  if (device.ioctl(fd, VIDIOC_S_CTRL, &c) != 0)
    return fail(origin + ": cannot set " + before.name + " to '" + v + "': " + std::strerror(errno));
  return describe(device, fd, q, "");
}

}  // namespace flame::capture
