// Roi: a rectangle on the sensor, and the parser for the "x,y,w,h" option strings that name one.
#pragma once

#include <string>
#include <string_view>

#include "capture/Result.h"

namespace flame::capture {

struct Roi {
  int x = 0;
  int y = 0;
  int width = 0;  ///< 0 means "the whole frame"
  int height = 0;

  bool empty() const { return width == 0 || height == 0; }
  bool operator==(const Roi&) const = default;
  std::string toString() const;  ///< "x,y,w,h"
};

/// Parses "x,y,w,h" (non-negative integers, w and h > 0). `what` names the option in the error,
/// e.g. parseRoi("10,20,abc,4", "--roi") → "--roi: expected x,y,w,h with whole numbers, got '10,20,abc,4'".
Result<Roi> parseRoi(std::string_view text, std::string_view what = "--roi");

/// Parses "WxH" such as "1000x1000" (both > 0 and ≤ 65535).
Result<std::pair<int, int>> parseSize(std::string_view text, std::string_view what = "--size");

}  // namespace flame::capture
