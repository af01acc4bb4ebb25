// Parsers for ROI and size option strings; strict so that typos never pass as numbers.
#include "capture/Roi.h"

#include <charconv>
#include <vector>

namespace flame::capture {

namespace {

bool parseInt(std::string_view s, int& out) {
  if (s.empty() || s.size() > 9) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size() && out >= 0;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  size_t start = 0;
  while (true) {
    size_t pos = s.find(sep, start);
    parts.push_back(s.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return parts;
}

}  // namespace

std::string Roi::toString() const {
  return std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(width) + "," + std::to_string(height);
}

Result<Roi> parseRoi(std::string_view text, std::string_view what) {
  auto parts = split(text, ',');
  Roi roi;
  if (parts.size() != 4 || !parseInt(parts[0], roi.x) || !parseInt(parts[1], roi.y) || !parseInt(parts[2], roi.width) ||
      !parseInt(parts[3], roi.height))
    return fail(std::string(what) + ": expected x,y,w,h with whole numbers, got '" + std::string(text) + "'");
  if (roi.width == 0 || roi.height == 0)
    return fail(std::string(what) + ": width and height must be greater than 0, got '" + std::string(text) + "'");
  return roi;
}

Result<std::pair<int, int>> parseSize(std::string_view text, std::string_view what) {
  auto parts = split(text, 'x');
  int w = 0, h = 0;
  if (parts.size() != 2 || !parseInt(parts[0], w) || !parseInt(parts[1], h))
    return fail(std::string(what) + ": expected WIDTHxHEIGHT such as 1000x1000, got '" + std::string(text) + "'");
  if (w <= 0 || h <= 0 || w > 65535 || h > 65535)
    return fail(std::string(what) + ": width and height must lie in 1..65535, got '" + std::string(text) + "'");
  return std::pair{w, h};
}

}  // namespace flame::capture
