// CurationOptions: validation and the JSON form stored in a selection file's settings.
#include "core/curation/CurationOptions.h"

#include <cmath>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace flame::curation {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

Status CurationOptions::check() const {
  auto bad = [](const char* field, const std::string& rule, double got) {
    return fail(std::string("curation option ") + field + ": " + rule + ", got " + num(got));
  };
  if (!(noiseK > 0.0) || !std::isfinite(noiseK)) return bad("noise_k", "must be a number > 0", noiseK);
  if (!(peakFraction >= 0.0 && peakFraction < 1.0)) return bad("peak_fraction", "must lie in [0, 1)", peakFraction);
  if (!(minNoise > 0.0) || !std::isfinite(minNoise)) return bad("min_noise", "must be a number > 0", minNoise);
  if (minComponentArea < 1) return bad("min_component_area", "must be ≥ 1 pixel", minComponentArea);
  if (minFlameArea < minComponentArea)
    return bad("min_flame_area", "must be ≥ min_component_area (" + std::to_string(minComponentArea) + ")",
               minFlameArea);
  if (!(plumeLightFraction > 0.0 && plumeLightFraction <= 0.5))
    return bad("plume_light_fraction", "must lie in (0, 0.5]", plumeLightFraction);
  if (!(saddleFraction >= 0.0 && saddleFraction < 1.0))
    return bad("saddle_fraction", "must lie in [0, 1)", saddleFraction);
  if (!(smokePeakFraction >= 0.0 && smokePeakFraction < 1.0))
    return bad("smoke_peak_fraction", "must lie in [0, 1) (0: no smoke rule)", smokePeakFraction);
  if (!(smokeElongation >= 1.0) || !std::isfinite(smokeElongation))
    return bad("smoke_elongation", "must be a number >= 1", smokeElongation);
  if (downsample != 1 && downsample != 2) return bad("downsample", "must be 1 or 2", downsample);
  if (!(maxSaturatedFraction >= 0.0 && maxSaturatedFraction <= 1.0))
    return bad("max_saturated_fraction", "must lie in [0, 1]", maxSaturatedFraction);
  if (runLength < 0) return bad("length", "must be ≥ 0 (0: the whole best run)", runLength);
  return {};
}

nlohmann::json CurationOptions::toJson() const {
  return {{"noise_k", noiseK},
          {"peak_fraction", peakFraction},
          {"min_noise", minNoise},
          {"min_component_area", minComponentArea},
          {"min_flame_area", minFlameArea},
          {"plume_light_fraction", plumeLightFraction},
          {"saddle_fraction", saddleFraction},
          {"smoke_peak_fraction", smokePeakFraction},
          {"smoke_elongation", smokeElongation},
          {"downsample", downsample},
          {"max_saturated_fraction", maxSaturatedFraction},
          {"reject_cut_off", rejectCutOff},
          {"reject_smoke", rejectSmoke},
          {"base_at_bottom", baseAtBottom},
          {"length", runLength}};
}

Result<CurationOptions> CurationOptions::fromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) return fail(where + ": settings must be an object");
  CurationOptions o;
  auto number = [&](const char* key, double& out) -> Status {
    if (!j.contains(key)) return {};
    const auto& v = j.at(key);
    if (!v.is_number()) return fail(where + ": settings." + key + " must be a number");
    out = v.get<double>();
    return {};
  };
  auto integer = [&](const char* key, int& out) -> Status {
    if (!j.contains(key)) return {};
    const auto& v = j.at(key);
    if (!v.is_number_integer() || v.get<int64_t>() < -1000000000 || v.get<int64_t>() > 1000000000)
      return fail(where + ": settings." + key + " must be a whole number");
    out = static_cast<int>(v.get<int64_t>());
    return {};
  };
  FLAME_TRY(number("noise_k", o.noiseK));
  FLAME_TRY(number("peak_fraction", o.peakFraction));
  FLAME_TRY(number("min_noise", o.minNoise));
  FLAME_TRY(integer("min_component_area", o.minComponentArea));
  FLAME_TRY(integer("min_flame_area", o.minFlameArea));
  FLAME_TRY(number("plume_light_fraction", o.plumeLightFraction));
  FLAME_TRY(number("saddle_fraction", o.saddleFraction));
  FLAME_TRY(number("smoke_peak_fraction", o.smokePeakFraction));
  FLAME_TRY(number("smoke_elongation", o.smokeElongation));
  FLAME_TRY(integer("downsample", o.downsample));
  FLAME_TRY(number("max_saturated_fraction", o.maxSaturatedFraction));
  if (j.contains("reject_cut_off")) {
    if (!j.at("reject_cut_off").is_boolean()) return fail(where + ": settings.reject_cut_off must be true or false");
    o.rejectCutOff = j.at("reject_cut_off").get<bool>();
  }
  if (j.contains("reject_smoke")) {
    if (!j.at("reject_smoke").is_boolean()) return fail(where + ": settings.reject_smoke must be true or false");
    o.rejectSmoke = j.at("reject_smoke").get<bool>();
  }
  if (j.contains("base_at_bottom")) {
    if (!j.at("base_at_bottom").is_boolean()) return fail(where + ": settings.base_at_bottom must be true or false");
    o.baseAtBottom = j.at("base_at_bottom").get<bool>();
  }
  FLAME_TRY(integer("length", o.runLength));
  Status valid = o.check();
  if (!valid) return fail(where + ": " + valid.error());
  return o;
}

}  // namespace flame::curation
