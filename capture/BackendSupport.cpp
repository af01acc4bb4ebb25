// BackendSupport: host timestamps, numbers in messages and range checks shared by the camera backends.
#include "capture/BackendSupport.h"

#include <time.h>

#include <cmath>
#include <sstream>

namespace flame::capture {

int64_t hostTimeNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::string formatNumber(double v, int precision) {
  if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

Error rangeError(std::string_view uri, std::string_view what, double value, const Range& range, std::string_view unit,
                 std::string_view note) {
  const std::string u = unit.empty() ? std::string() : " " + std::string(unit);
  std::string message = std::string(uri) + ": " + std::string(what) + " " + formatNumber(value) + u +
                        " is out of range [" + formatNumber(range.min) + ", " + formatNumber(range.max) + "]" + u;
  if (!note.empty()) message += " " + std::string(note);
  return Error{std::move(message)};
}

Status checkInRange(std::string_view uri, std::string_view what, double value, const Range& range,
                    std::string_view unit, std::string_view note) {
  if (std::isfinite(value) && range.contains(value)) return {};
  return rangeError(uri, what, value, range, unit, note);
}

}  // namespace flame::capture
