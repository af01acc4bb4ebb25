// Manipulation of a flame's shape parameters: bend by wind, scale height, width and size.
#include "core/synthesis/Manipulation.h"

#include <charconv>
#include <cmath>
#include <string>

#include "core/model/ShapeEstimator.h"

namespace flame::synthesis {

namespace {
Status positive(double v, const char* option) {
  if (!std::isfinite(v) || v <= 0)
    return fail(std::string(option) + ": must be greater than 0, got " + std::to_string(v));
  return {};
}

bool parseDouble(std::string_view s, double& out) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(out);
}
}  // namespace

Status Manipulation::check() const {
  FLAME_TRY(positive(heightScale, "--height-scale"));
  FLAME_TRY(positive(widthScale, "--width-scale"));
  FLAME_TRY(positive(intensityScale, "--intensity-scale"));
  FLAME_TRY(positive(scale, "--scale"));
  if (!std::isfinite(windStrength) || windStrength < 0 || windStrength > 5)
    return fail("--wind: strength must lie in [0, 5], got " + std::to_string(windStrength));
  if (!std::isfinite(windDirectionDeg)) return fail("--wind: direction must be a number of degrees");
  return {};
}

bool Manipulation::identity() const { return windStrength == 0 && heightScale == 1 && widthScale == 1 && scale == 1; }

void Manipulation::apply(Eigen::VectorXd& x, const model::ModelOptions& layout) const {
  if (identity()) return;
  const double theta = windDirectionDeg * M_PI / 180.0;
  const double lift = 1.0 + 0.25 * windStrength * std::sin(theta);
  double& height = x[0];
  height *= heightScale * scale * (lift > 0.05 ? lift : 0.05);
  const double bend = windStrength * std::cos(theta) * height;
  const std::vector<double> t = model::ShapeEstimator::sampleHeights(layout.np, layout.sliceSpan);
  for (int j = 0; j < layout.np; ++j)
    x[1 + j] = x[1 + j] * scale + bend * t[static_cast<size_t>(j)] * t[static_cast<size_t>(j)];
  for (int j = 0; j < layout.nw; ++j) x[1 + layout.np + j] *= widthScale * scale;
}

Status parseWind(std::string_view text, Manipulation& out) {
  std::string_view strength = text, dir;
  if (auto comma = text.find(','); comma != std::string_view::npos) {
    strength = text.substr(0, comma);
    dir = text.substr(comma + 1);
  }
  double s = 0, d = 0;
  if (!parseDouble(strength, s) || (!dir.empty() && !parseDouble(dir, d)) ||
      (text.find(',') != std::string_view::npos && dir.empty()))
    return fail("--wind: expected STRENGTH[,DIRECTION_DEGREES] such as 0.3 or 0.3,180, got '" + std::string(text) +
                "'");
  out.windStrength = s;
  out.windDirectionDeg = d;
  return out.check();
}

}  // namespace flame::synthesis
