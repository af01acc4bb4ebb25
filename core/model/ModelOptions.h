// ModelOptions: the configuration of the generic flame model (sample counts, canonical grid, thresholds).
#pragma once

#include <nlohmann/json.hpp>

#include "capture/Result.h"

namespace flame::model {

/// Everything that shapes a fit. Stored in model.json ("config" and "grid") so that a model can be
/// re-projected and rendered exactly as it was fitted. docs/flame-model.md explains each field.
struct ModelOptions {
  int np = 10;  ///< path samples (--np)
  int nw = 10;  ///< width samples (--nw)
  int ne = 5;   ///< eigenflames (--ne)

  int gridWidth = 128;   ///< canonical grid columns
  int gridHeight = 256;  ///< canonical grid rows
  /// Axial extent of the grid in units of the flame height: t = 0 at the base, t = 1 at the tip.
  double tMin = -0.15;
  double tMax = 1.35;
  /// Lateral half-extent of the grid in units of the local flame width.
  double uMax = 1.5;

  /// The slices (and so the path and width samples) cover the flame from its base up to this
  /// multiple of the moment height (docs/flame-model.md, "Shape").
  double sliceSpan = 1.25;

  /// Pixels below this fraction of a frame's peak do not count in the moments (camera noise).
  double threshold = 0.03;
  /// Connected parts of the thresholded flame holding less than this share of its light are
  /// fragments (a fading neighbour flame, a stray reflection) and are left out of the shape
  /// moments; 0 keeps every part. The normalised image still samples them.
  double fragmentShare = 0.05;
  /// A frame whose peak is below this fraction of full scale holds no flame (black or dark frame).
  double minPeak = 0.01;
  /// A frame is refused when more than this fraction of its flame mass lies on an image border
  /// other than the one its base faces (a burner at the bottom edge is normal).
  double edgeTolerance = 0.002;
  /// Levenberg–Marquardt iterations refining each frame's moment-based shape and coefficients
  /// against the frame (ShapeRefiner); 0 keeps the moments' shape, as the paper does (--refine).
  int refine = 6;
  /// Downsampling factor for moments and normalisation; 0 picks one from the frame size.
  int workScale = 0;
  /// Worker threads for the two passes over the frames.
  int threads = 2;

  int paramCount() const { return 1 + np + nw + ne; }
  /// The factor actually used for a frame of the given size.
  int workScaleFor(int width, int height) const;

  /// Validates every field; the message names the option (--np, --nw, --ne or the field).
  Status check() const;

  nlohmann::json toJson() const;
  /// Reads what toJson wrote; `file` names model.json in errors.
  static Result<ModelOptions> fromJson(const nlohmann::json& j, const std::string& file);
};

}  // namespace flame::model
