// DisplayMapping: percentile stretch over a histogram, the --display spelling, and the metadata an export records.
#include "core/synthesis/DisplayMapping.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <nlohmann/json.hpp>

namespace flame::synthesis {

namespace {

// Value below which `fraction` of the pixels lie.
int percentile(const std::vector<uint64_t>& counts, uint64_t total, double fraction) {
  const auto target = static_cast<uint64_t>(fraction * static_cast<double>(total));
  uint64_t seen = 0;
  for (std::size_t v = 0; v < counts.size(); ++v) {
    seen += counts[v];
    if (seen > target) return static_cast<int>(v);
  }
  return static_cast<int>(counts.size()) - 1;
}

bool parseNumber(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(out);
}

}  // namespace

StretchRange stretchRange(const std::vector<uint64_t>& counts) {
  StretchRange r;
  if (counts.empty()) return r;
  uint64_t total = 0;
  for (uint64_t c : counts) total += c;
  const int maxValue = static_cast<int>(counts.size()) - 1;
  r.low = percentile(counts, total, 0.005);
  r.high = percentile(counts, total, 0.999);
  if (r.high <= r.low) r.high = std::min(maxValue, r.low + 1);
  if (r.high <= r.low) r.low = std::max(0, r.high - 1);
  return r;
}

void addToHistogram(const cv::Mat& image, int maxValue, std::vector<uint64_t>& counts) {
  if (counts.size() != static_cast<std::size_t>(maxValue) + 1) counts.assign(static_cast<std::size_t>(maxValue) + 1, 0);
  if (image.type() == CV_16UC1) {
    for (int y = 0; y < image.rows; ++y) {
      const uint16_t* row = image.ptr<uint16_t>(y);
      for (int x = 0; x < image.cols; ++x) ++counts[static_cast<std::size_t>(std::min<int>(row[x], maxValue))];
    }
  } else if (image.type() == CV_32FC1) {
    const float top = static_cast<float>(maxValue);
    for (int y = 0; y < image.rows; ++y) {
      const float* row = image.ptr<float>(y);
      for (int x = 0; x < image.cols; ++x) {
        const float v = row[x];
        const float c = !(v > 0.f) ? 0.f : (v > top ? top : v);  // NaN and negatives count as black
        ++counts[static_cast<std::size_t>(std::lround(c))];
      }
    }
  }
}

Result<DisplayMapping> DisplayMapping::parse(const std::string& spec, const std::string& option) {
  DisplayMapping m;
  if (spec == "auto") return m;
  if (spec == "absolute") {
    m.mode = Mode::Absolute;
    return m;
  }
  const auto comma = spec.find(',');
  double lo = 0, hi = 0;
  if (comma == std::string::npos || !parseNumber(spec.substr(0, comma), lo) || !parseNumber(spec.substr(comma + 1), hi))
    return fail(option + ": '" + spec + "' is not auto, absolute or MIN,MAX (digital numbers, e.g. 0,900)");
  if (lo < 0 || hi > 65535 || !(lo < hi)) return fail(option + ": '" + spec + "': need 0 <= MIN < MAX <= 65535");
  m.mode = Mode::Range;
  m.low = lo;
  m.high = hi;
  return m;
}

std::string DisplayMapping::spec() const {
  switch (mode) {
    case Mode::Auto:
      return "auto";
    case Mode::Absolute:
      return "absolute";
    case Mode::Range:
      break;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g,%.10g", low, high);
  return buf;
}

DisplayMapping DisplayMapping::resolved(const std::vector<cv::Mat>& samples, int bitDepth) const {
  DisplayMapping r = *this;
  const int full = (1 << bitDepth) - 1;
  if (mode == Mode::Range) return r;
  r.low = 0;
  r.high = full;
  if (mode == Mode::Absolute || samples.empty()) return r;
  std::vector<uint64_t> counts;
  for (const cv::Mat& s : samples) addToHistogram(s, full, counts);
  uint64_t total = 0;
  for (uint64_t c : counts) total += c;
  if (total == 0 || counts[0] == total) return r;  // all black: nothing to stretch to
  const StretchRange s = stretchRange(counts);
  r.low = s.low;
  r.high = s.high;
  return r;
}

nlohmann::json DisplayMapping::toJson(int bitDepth) const {
  return {{"mode", mode == Mode::Auto       ? "auto"
                   : mode == Mode::Absolute ? "absolute"
                                            : "range"},
          {"low", low},
          {"high", high},
          {"full_scale", (1 << bitDepth) - 1}};
}

}  // namespace flame::synthesis
