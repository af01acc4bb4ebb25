// FlameBlend: blending two learned flames, appearance and dynamics.
#include "core/synthesis/FlameBlend.h"

#include <charconv>
#include <cmath>

#include "core/synthesis/Synthesizer.h"

namespace flame::synthesis {

Status parseBlend(const std::string& text, std::string& path, double& weight) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= text.size())
    return fail("--blend: expected OTHER.flmodel:W such as other.flmodel:0.5, got '" + text + "'");
  const std::string w = text.substr(colon + 1);
  auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), weight);
  if (ec != std::errc() || p != w.data() + w.size() || !std::isfinite(weight) || weight < 0 || weight > 1)
    return fail("--blend: the weight must be a number in [0, 1], got '" + w + "'");
  path = text.substr(0, colon);
  return {};
}

Result<model::FlameModel> blendFlames(const model::FlameModel& a, const std::string& pathA, const model::FlameModel& b,
                                      const std::string& pathB, double w) {
  auto pa = processOf(a, pathA);
  if (!pa) return std::move(pa).takeError();
  auto pb = processOf(b, pathB);
  if (!pb) return std::move(pb).takeError();
  if (pa->order() != pb->order())
    return fail("--blend: " + pathA + " learned an order-" + std::to_string(pa->order()) + " process, " + pathB +
                " order " + std::to_string(pb->order()));
  std::vector<int> flips;
  auto m = model::FlameModel::blendAppearance(a, b, w, &flips);
  if (!m) return m;
  if (pa->dim() != a.paramCount() || pb->dim() != b.paramCount())
    return fail("--blend: a model's dynamics do not fit its parameters");

  // b's process in a's signs: x_b' = S x_b with S = diag(±1) on the eigen dimensions.
  const int n = pa->dim();
  Eigen::VectorXd sign = Eigen::VectorXd::Ones(n);
  const int eigen0 = n - static_cast<int>(flips.size());
  for (size_t i = 0; i < flips.size(); ++i) sign[eigen0 + static_cast<int>(i)] = flips[i];
  const Eigen::MatrixXd S = sign.asDiagonal();
  learning::ArProcess out = *pa;
  for (int k = 1; k <= pa->order(); ++k) out.A(k) = (1 - w) * pa->A(k) + w * (S * pb->A(k) * S);
  out.d = (1 - w) * pa->d + w * (S * pb->d);
  out.setInnovationCovariance((1 - w) * pa->innovationCovariance() + w * (S * pb->innovationCovariance() * S));
  out.observationNoise = (1 - w) * pa->observationNoise + w * (S * pb->observationNoise * S);
  out.mean = (1 - w) * pa->mean + w * (S * pb->mean);
  out.stdev = (1 - w) * pa->stdev + w * pb->stdev;
  out.spread = pa->spread.size() == n && pb->spread.size() == n ? Eigen::VectorXd((1 - w) * pa->spread + w * pb->spread)
                                                                : Eigen::VectorXd();
  out.method = "blend(" + pa->method + ", " + pb->method + ", " + std::to_string(w) + ")";
  out.logLikelihoodHistory.clear();
  out.stabilise();
  FLAME_TRY(out.validate("--blend"));
  m->dynamics() = std::move(out);
  return m;
}

}  // namespace flame::synthesis
