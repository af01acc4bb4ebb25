// Manipulation: wind/bend, height, width, intensity and overall scale applied to a flame's parameters frame by frame.
#pragma once

#include <string>
#include <string_view>

#include <Eigen/Core>

#include "capture/Result.h"
#include "core/model/ModelOptions.h"

namespace flame::synthesis {

/// How a synthesized flame is steered (paper §5.1). Applied to each sampled x before rendering:
/// - wind: the path samples gain an offset growing with the square of the relative height,
///   `windStrength · height · t²` along the image-plane direction `windDirectionDeg` (0° blows to
///   the right, 180° to the left; the vertical component stretches (up) or squashes (down) the
///   height by `1 + 0.25 · strength · sin θ`);
/// - heightScale multiplies the height, widthScale the widths; scale multiplies height, path and
///   widths together (a bigger or smaller flame on the same base);
/// - intensityScale multiplies the rendered brightness (applied by the renderer, not to x).
struct Manipulation {
  double windStrength = 0.0;  ///< tip offset in units of the flame's height; 0: calm
  double windDirectionDeg = 0.0;
  double heightScale = 1.0;
  double widthScale = 1.0;
  double intensityScale = 1.0;
  double scale = 1.0;

  /// Every factor > 0 and finite, strength in [0, 5]; the message names the flamectl option.
  Status check() const;
  bool identity() const;
  /// Applies the shape changes to x = [height, path…, width…, eigen…].
  void apply(Eigen::VectorXd& x, const model::ModelOptions& layout) const;
};

/// Parses the `--wind STRENGTH[,DIR]` option (DIR in degrees, default 0).
Status parseWind(std::string_view text, Manipulation& out);

}  // namespace flame::synthesis
