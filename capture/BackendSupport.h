// BackendSupport: what the camera backends (Aravis, V4L2, libcamera) share — host timestamps, numbers in messages,
// range-checked setters.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "capture/CaptureSource.h"
#include "capture/Result.h"

namespace flame::capture {

/// The host's wall clock (CLOCK_REALTIME) in ns since the epoch: FrameInfo::hostTimestampNs of a
/// frame whose backend has no timestamp of its own for it.
int64_t hostTimeNs();

/// A number as user messages show it: whole numbers without an exponent ("1000000", not
/// "1e+06"), others as the stream prints them with `precision` significant digits ("0.5",
/// "1e-07"; the feature tree uses 10, so that a camera's float limits are shown as it states them).
std::string formatNumber(double v, int precision = 6);

/// The refusal of a control value: "URI: WHAT VALUE UNIT is out of range [MIN, MAX] UNIT", then
/// " NOTE" when given ("(the driver's units)"); with an empty unit, no unit is written.
Error rangeError(std::string_view uri, std::string_view what, double value, const Range& range, std::string_view unit,
                 std::string_view note = {});

/// Ok when `value` is a finite number within `range` (bounds included), else rangeError().
Status checkInRange(std::string_view uri, std::string_view what, double value, const Range& range,
                    std::string_view unit, std::string_view note = {});

}  // namespace flame::capture
