// ModelOptions: validation and JSON form of the flame model's configuration.
#include "core/model/ModelOptions.h"

#include <algorithm>
#include <cmath>

namespace flame::model {

int ModelOptions::workScaleFor(int width, int height) const {
  if (workScale > 0) return workScale;
  // About 250 pixels on the short side keeps moments and warps cheap and still resolves the flame
  // better than the canonical grid does.
  return std::max(1, std::min(width, height) / 250);
}

Status ModelOptions::check() const {
  if (np < 2 || np > 64) return fail("np: path samples must lie in 2..64, got " + std::to_string(np));
  if (nw < 2 || nw > 64) return fail("nw: width samples must lie in 2..64, got " + std::to_string(nw));
  if (ne < 1 || ne > 256) return fail("ne: eigenflames must lie in 1..256, got " + std::to_string(ne));
  if (gridWidth < 8 || gridWidth > 2048 || gridHeight < 8 || gridHeight > 4096)
    return fail("grid: canonical grid must be 8..2048 x 8..4096, got " + std::to_string(gridWidth) + "x" +
                std::to_string(gridHeight));
  if (!(tMin < 0.0 && tMin > -1.0)) return fail("grid: t_min must lie in (-1, 0), got " + std::to_string(tMin));
  if (!(tMax > 1.0 && tMax < 3.0)) return fail("grid: t_max must lie in (1, 3), got " + std::to_string(tMax));
  if (!(uMax >= 0.5 && uMax <= 5.0)) return fail("grid: u_max must lie in [0.5, 5], got " + std::to_string(uMax));
  if (!(sliceSpan >= 1.0 && sliceSpan <= tMax))
    return fail("slice_span: must lie in [1, t_max = " + std::to_string(tMax) + "], got " + std::to_string(sliceSpan));
  if (!(threshold >= 0.0 && threshold < 0.5))
    return fail("threshold: must lie in [0, 0.5), got " + std::to_string(threshold));
  if (!(fragmentShare >= 0.0 && fragmentShare < 0.5))
    return fail("fragment_share: must lie in [0, 0.5), got " + std::to_string(fragmentShare));
  if (!(minPeak > 0.0 && minPeak < 1.0)) return fail("min_peak: must lie in (0, 1), got " + std::to_string(minPeak));
  if (!(edgeTolerance >= 0.0 && edgeTolerance <= 1.0))
    return fail("edge_tolerance: must lie in [0, 1], got " + std::to_string(edgeTolerance));
  if (refine < 0 || refine > 100) return fail("refine: iterations must lie in 0..100, got " + std::to_string(refine));
  if (workScale < 0 || workScale > 32) return fail("work_scale: must lie in 0..32, got " + std::to_string(workScale));
  if (threads < 1 || threads > 64) return fail("threads: must lie in 1..64, got " + std::to_string(threads));
  return {};
}

nlohmann::json ModelOptions::toJson() const {
  return {{"np", np},
          {"nw", nw},
          {"ne", ne},
          {"threshold", threshold},
          {"edge_tolerance", edgeTolerance},
          {"fragment_share", fragmentShare},
          {"refine", refine},
          {"slice_span", sliceSpan},
          {"min_peak", minPeak},
          {"work_scale", workScale},
          {"grid", {{"width", gridWidth}, {"height", gridHeight}, {"t_min", tMin}, {"t_max", tMax}, {"u_max", uMax}}}};
}

Result<ModelOptions> ModelOptions::fromJson(const nlohmann::json& j, const std::string& file) {
  ModelOptions o;
  if (!j.is_object()) return fail(file + ": \"config\" must be an object");
  auto getInt = [&](const nlohmann::json& obj, const char* key, int& out) -> Status {
    if (!obj.contains(key) || !obj[key].is_number_integer())
      return fail(file + ": config." + key + " is missing or not an integer");
    out = obj[key].get<int>();
    return {};
  };
  auto getNum = [&](const nlohmann::json& obj, const char* key, double& out) -> Status {
    if (!obj.contains(key) || !obj[key].is_number())
      return fail(file + ": config." + key + " is missing or not a number");
    out = obj[key].get<double>();
    if (!std::isfinite(out)) return fail(file + ": config." + key + " is not finite");
    return {};
  };
  FLAME_TRY(getInt(j, "np", o.np));
  FLAME_TRY(getInt(j, "nw", o.nw));
  FLAME_TRY(getInt(j, "ne", o.ne));
  FLAME_TRY(getNum(j, "threshold", o.threshold));
  FLAME_TRY(getNum(j, "edge_tolerance", o.edgeTolerance));
  FLAME_TRY(getNum(j, "min_peak", o.minPeak));
  // Models written before fragments were left out, shapes refined and slices extended past the
  // moment height kept every part of the flame, the moments' shape and slices up to the height.
  o.fragmentShare = 0.0;
  if (j.contains("fragment_share")) FLAME_TRY(getNum(j, "fragment_share", o.fragmentShare));
  o.refine = 0;
  o.sliceSpan = 1.0;
  if (j.contains("slice_span")) FLAME_TRY(getNum(j, "slice_span", o.sliceSpan));
  if (j.contains("refine")) FLAME_TRY(getInt(j, "refine", o.refine));
  FLAME_TRY(getInt(j, "work_scale", o.workScale));
  if (!j.contains("grid") || !j["grid"].is_object()) return fail(file + ": config.grid is missing");
  const auto& g = j["grid"];
  FLAME_TRY(getInt(g, "width", o.gridWidth));
  FLAME_TRY(getInt(g, "height", o.gridHeight));
  FLAME_TRY(getNum(g, "t_min", o.tMin));
  FLAME_TRY(getNum(g, "t_max", o.tMax));
  FLAME_TRY(getNum(g, "u_max", o.uMax));
  Status s = o.check();
  if (!s) return fail(file + ": config: " + s.error());
  return o;
}

}  // namespace flame::model
