// V4l2Controls: a V4L2 device's controls as capture::Feature, in the tree flamectl features shows.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <linux/videodev2.h>

#include "capture/Features.h"
#include "capture/v4l2/V4l2Device.h"

namespace flame::capture {

/// The feature name of a V4L2 control, as v4l2-ctl spells it: its name in lower case with every
/// run of other characters one '_' ("Exposure, Absolute" → "exposure_absolute").
std::string v4l2ControlName(std::string_view name);

/// One control as a Feature: integer (and 64-bit integer) with min, max and step; boolean; menu
/// and integer menu as an enumeration of `menu` (its items' names; the value is the current
/// item's); button as a command; string; a control class as a category. Read-only, write-only,
/// disabled, inactive and grabbed flags become the access mode and availability. `value` is the
/// control's current value (unused for categories, buttons and write-only controls).
Feature v4l2Feature(const v4l2_queryctrl& q, int64_t value, const std::vector<std::string>& menu,
                    const std::string& category);

/// Every control of the open device `fd`, enumerated with V4L2_CTRL_FLAG_NEXT_CTRL, each under a
/// category for its control class (the class's own entry when the driver lists it).
Result<std::vector<Feature>> readV4l2Features(V4l2Device& device, int fd, const std::string& origin);

/// Checks `value` (checkFeatureValue against the control as read now), sets it with VIDIOC_S_CTRL
/// (a menu by its item's name, a button by pressing it) and returns the control read back.
Result<Feature> writeV4l2Feature(V4l2Device& device, int fd, std::string_view name, std::string_view value,
                                 const std::string& origin);

}  // namespace flame::capture
