// Learner: option checks and the name → learner table.
#include "core/learning/Learner.h"

#include <cmath>

#include "core/learning/EmCondensationLearner.h"
#include "core/learning/EmKalmanLearner.h"
#include "core/learning/LeastSquaresLearner.h"

namespace flame::learning {

Status LearnOptions::check() const {
  if (order < 1 || order > 16) return fail("--order: must be in 1..16, got " + std::to_string(order));
  if (particles < 2 || particles > 1000000)
    return fail("--particles: must be in 2..1000000, got " + std::to_string(particles));
  if (maxIterations < 1 || maxIterations > 100000)
    return fail("--max-iter: must be in 1..100000, got " + std::to_string(maxIterations));
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance)) return fail("tolerance: must be a finite number ≥ 0");
  if (patience < 0) return fail("--patience: must be ≥ 1 (0: the learner's own)");
  if (!(ridge >= 0.0) || !std::isfinite(ridge)) return fail("ridge: must be a finite number ≥ 0");
  if (!(minVariance > 0.0) || !std::isfinite(minVariance)) return fail("minVariance: must be a finite number > 0");
  if (!(maxObservationNoise >= minVariance) || !(maxObservationNoise <= 1.0))
    return fail("--max-observation-noise: must lie in [minVariance, 1] (a fraction of each parameter's variance)");
  if (!(initialObservationNoise > 0.0) || !std::isfinite(initialObservationNoise))
    return fail("initialObservationNoise: must be a finite number > 0");
  if (!(maxSpectralRadius > 0.0 && maxSpectralRadius < 1.0)) return fail("maxSpectralRadius: must be in (0, 1)");
  if (!(couplingPenalty >= 0.0) || !std::isfinite(couplingPenalty))
    return fail("couplingPenalty: must be a finite number ≥ 0");
  if (!(groupPenalty >= 0.0) || !std::isfinite(groupPenalty)) return fail("groupPenalty: must be a finite number ≥ 0");
  if (!(covarianceShrinkage <= 1.0) || !std::isfinite(covarianceShrinkage))
    return fail("covarianceShrinkage: must be at most 1 (< 0: estimated)");
  for (int k : orderChoices)
    if (k < 1 || k > 16) return fail("--order: every choice must be in 1..16, got " + std::to_string(k));
  if (lightGradient.size() > 0 && !lightGradient.allFinite())
    return fail("learn: the light gradient has non-finite values");
  if (backwardPaths < 0 || backwardPaths > 1000000) return fail("backwardPaths: must be in 0..1000000");
  return {};
}

Result<Regularisation> parseRegularisation(const std::string& name) {
  if (name == "auto") return Regularisation::Auto;
  if (name == "none") return Regularisation::None;
  return fail("--regularisation: unknown value '" + name + "' (auto, none)");
}

std::string regularisationName(Regularisation r) {
  switch (r) {
    case Regularisation::None:
      return "none";
    case Regularisation::Auto:
      return "auto";
    case Regularisation::Fixed:
      return "fixed";
  }
  return "?";
}

Result<PriorTarget> parsePriorTarget(const std::string& name) {
  if (name == "light") return PriorTarget::Light;
  if (name == "parameters") return PriorTarget::Parameters;
  return fail("--target: unknown value '" + name + "' (light, parameters)");
}

std::string priorTargetName(PriorTarget t) { return t == PriorTarget::Light ? "light" : "parameters"; }

Result<ParticleSmoother> parseSmoother(const std::string& name) {
  if (name == "ffbsi") return ParticleSmoother::BackwardSimulation;
  if (name == "genealogy") return ParticleSmoother::Genealogy;
  return fail("--smoother: unknown value '" + name + "' (ffbsi, genealogy)");
}

std::string smootherName(ParticleSmoother s) { return s == ParticleSmoother::Genealogy ? "genealogy" : "ffbsi"; }

std::vector<std::string> learnerNames() { return {"em-kalman", "em-condensation", "least-squares"}; }

Result<std::unique_ptr<Learner>> makeLearner(const std::string& name) {
  if (name == "em-kalman") return std::unique_ptr<Learner>(std::make_unique<EmKalmanLearner>());
  if (name == "em-condensation") return std::unique_ptr<Learner>(std::make_unique<EmCondensationLearner>());
  if (name == "least-squares") return std::unique_ptr<Learner>(std::make_unique<LeastSquaresLearner>());
  return fail("--method: unknown learner '" + name + "' (em-kalman, em-condensation, least-squares)");
}

}  // namespace flame::learning
