// CurationOptions: every threshold of frame analysis, verdicts and run selection, with their defaults.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "capture/Result.h"

namespace flame::curation {

/// The knobs of curation (docs/curation.md explains each). Units: "px" are full-resolution pixels,
/// "DN" are the camera's digital numbers after dark subtraction.
struct CurationOptions {
  // --- Frame analysis -------------------------------------------------------------------------
  /// A pixel belongs to the flame when its signal exceeds max(noiseK × its noise, peakFraction ×
  /// the flame's peak). The noise is the dark calibration's per-pixel noise (or, without a dark,
  /// one level estimated from the frame), propagated through the downsampling.
  double noiseK = 5.0;
  double peakFraction = 0.02;
  /// Noise floor in DN: a pixel's noise is never taken lower than this (quantisation, dead pixels).
  double minNoise = 0.5;
  /// Components smaller than this are specks (noise, hot pixels, sparks) and are ignored.
  int minComponentArea = 16;
  /// A frame holds a flame when its largest component covers at least this many pixels.
  int minFlameArea = 64;
  /// A component counts as a plume when it holds at least this share of the flame's light.
  double plumeLightFraction = 0.05;
  /// Two maxima of one connected flame are separate plumes when the dimmest level on the best path
  /// between them (the saddle) lies below this share of the smaller peak (and more than the noise
  /// below it): a flamelet joined to the flame by a dim bridge is still detached. 0 (the default):
  /// components of the threshold alone — on the fixtures a saddle rule splits flames that their
  /// truth keeps joined (docs/curation.md, "Plumes by the saddle").
  double saddleFraction = 0.0;
  /// With smokePeakFraction > 0: a component dimmer than that share of the brightest one's peak
  /// and drawn out (its blocks' second moments give an axis ratio of at least smokeElongation) is a
  /// smoke streak, not a plume: smoke glows and scatters faintly and is stretched by the plume's
  /// rise, where a detached flamelet burns about as bright as the flame. 0 (the default): no smoke
  /// rule — on the gusty fixture dim, drawn-out shreds of the flame are plumes by its truth
  /// (docs/curation.md, "Smoke streaks").
  double smokePeakFraction = 0.0;
  double smokeElongation = 4.0;
  /// 2: analyse 2×2 block means (fast, what the live path needs); 1: every pixel.
  int downsample = 2;

  // --- Verdicts -------------------------------------------------------------------------------
  /// A frame is rejected as saturated when more than this share of its flame pixels is clipped.
  double maxSaturatedFraction = 0.01;
  /// Reject frames whose flame touches the edge of the analysed region (cut off).
  bool rejectCutOff = true;
  /// Reject frames with a smoke streak beside the flame (a component smokePeakFraction describes).
  bool rejectSmoke = true;
  /// The flame's base may rest on the region's bottom edge (the wick or nozzle is there, or a mask
  /// hides the candle body below it): touching an edge from above does not count as cut off.
  bool baseAtBottom = true;

  // --- Run selection --------------------------------------------------------------------------
  /// Frames in the selected run; 0 selects the whole of the best clean run.
  int runLength = 100;

  /// Validates every field; the message names the field as in the selection file's settings.
  Status check() const;

  nlohmann::json toJson() const;
  /// Reads settings written by toJson(); missing fields keep their defaults. `where` names the file.
  static Result<CurationOptions> fromJson(const nlohmann::json& j, const std::string& where);
};

}  // namespace flame::curation
