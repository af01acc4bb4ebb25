// FlameBlend: interpolation between two learned flames — appearance and dynamics blended with a weight w.
#pragma once

#include <string>

#include "capture/Result.h"
#include "core/model/FlameModel.h"

namespace flame::synthesis {

/// (1 − w)·a + w·b: the appearance by FlameModel::blendAppearance, the dynamics by blending
/// A_k, d, the innovation covariance BBᵀ, the observation noise and the scaling, after b's
/// eigen dimensions are signed like a's; the result is stabilised like any learned process. Both
/// models need learned dynamics of the same order and matching Np, Nw, Ne and geometry; errors
/// name the model at fault. w = 0 gives a, w = 1 gives b.
Result<model::FlameModel> blendFlames(const model::FlameModel& a, const std::string& pathA, const model::FlameModel& b,
                                      const std::string& pathB, double w);

/// Parses "OTHER.flmodel:W" (the --blend option) into the path and the weight.
Status parseBlend(const std::string& text, std::string& path, double& weight);

}  // namespace flame::synthesis
