// LibcameraControls: libcamera controls as capture::Features, and a feature write as the ControlList to queue.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <libcamera/controls.h>

#include "capture/Features.h"

namespace flame::capture {

/// "ExposureTime" → "Exposure Time": a control's name spelled for people.
std::string libcameraDisplayName(std::string_view name);

/// Every control of `info` (Camera::controls()) as a Feature, under a category ("Exposure",
/// "Image", "Colour", "Timing", "Focus", "Other"), categories in that order, controls by name
/// within each. The feature's name is the control's ("ExposureTime", as `flamectl features`
/// takes it). Types: bool → boolean; an integer control with a list of values (AeMeteringMode,
/// AwbMode, …) → enumeration of the values' names (libcamera's enum names without the common
/// prefix, "CentreWeighted"; the number for a value libcamera does not name); other integers →
/// integer; float → float; FrameDurationLimits → string "MIN,MAX" (µs), writable; any other array,
/// rectangle or size → string, read-only. Ranges are ControlInfo's min and max. `value` is the one
/// `current` holds (a completed request's metadata, or what was queued), else the control's
/// default, else "". Every control listed is read-write: libcamera lists the controls a request may
/// carry (read-only values such as SensorTemperature appear only in metadata, and are not listed).
std::vector<Feature> libcameraFeatures(const libcamera::ControlInfoMap& info, const libcamera::ControlList& current);

/// A write of `value` to the control `name`: checked against the feature as libcameraFeatures()
/// describes it (checkFeatureValue; FrameDurationLimits: two integers MIN ≤ MAX within the range),
/// converted to the control's type and set in `out` (a ControlList to merge into the next request).
/// Returns the feature with the value queued. An unknown name, a read-only control or a value out
/// of range is an Error of one line naming `origin` and the control, with what it accepts; `out`
/// is then left as it was.
Result<Feature> libcameraControlWrite(const libcamera::ControlInfoMap& info, const libcamera::ControlList& current,
                                      std::string_view name, std::string_view value, const std::string& origin,
                                      libcamera::ControlList& out);

}  // namespace flame::capture
