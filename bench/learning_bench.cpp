// learning_bench: EM on T = 100, n = 26, K = 2 (the flame model's size) — em-kalman and em-condensation times, the
// choice of the regularisation included; then flamectl learn's and the studio's defaults, --order auto --target light
// (K chosen among 2, 3, 4, the light target), the choice of K included, and the cost when K = 4 is the one chosen.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <utility>
#include <vector>

#include "core/learning/ArProcess.h"
#include "core/learning/GaussianRng.h"
#include "core/learning/Learner.h"

using namespace flame::learning;

namespace {

// A stable, coupled AR(2) over 26 dimensions with noisy observations, like fitted flame parameters.
ArProcess benchProcess() {
  const int n = 26;
  ArProcess p(2, n);
  GaussianRng rng(42);
  for (int i = 0; i < n; ++i) {
    p.A(1)(i, i) = 1.2;
    p.A(2)(i, i) = -0.45;
    for (int j = 0; j < n; ++j)
      if (j != i) p.A(1)(i, j) = 0.02 * rng.normal();
  }
  p.stabilise(0.95);
  for (int i = 0; i < n; ++i) p.d(i) = rng.normal();
  Eigen::MatrixXd q = Eigen::MatrixXd::Identity(n, n) * 0.05;
  p.setInnovationCovariance(q);
  p.observationNoise = Eigen::MatrixXd::Identity(n, n) * 0.02;
  return p;
}

struct Run {
  double seconds = 0;
  double cpuSeconds = 0;  // process CPU time: meaningful when the machine is shared
  int iterations = 0;
  double firstLl = 0, lastLl = 0, finalLl = 0;
  double coupling = 0, rho = 0;
  int kept = 0;
  int order = 0;
  bool ok = false;
};

// Runs `method` `repeats` times; the figures are those of the median run by wall time.
Run time(const std::string& method, const Eigen::MatrixXd& y, const LearnOptions& o, int repeats) {
  std::vector<Run> runs;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    auto res = (*makeLearner(method))->learn(y, o);
    Run run;
    run.cpuSeconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!res) {
      std::printf("%s failed: %s\n", method.c_str(), res.error().c_str());
      return Run{};
    }
    run.iterations = res->iterations;
    run.firstLl = res->process.logLikelihoodHistory.front();
    run.lastLl = res->process.logLikelihoodHistory.back();
    run.finalLl = res->finalLogLikelihood;
    run.coupling = res->prior.coupling;
    run.rho = res->prior.covarianceShrinkage;
    run.kept = res->bestIteration;
    run.order = res->process.order();
    run.ok = std::isfinite(res->finalLogLikelihood) && res->process.stackedA().allFinite();
    runs.push_back(run);
  }
  std::sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) { return a.seconds < b.seconds; });
  return runs[runs.size() / 2];
}

}  // namespace

int main() {
  const ArProcess truth = benchProcess();
  // T = 100 as `flamectl learn` splits it: 80 training rows, the last 20 held out to choose EM's iteration.
  const Eigen::MatrixXd all = truth.sample(100, 7, true);
  const Eigen::MatrixXd y = all.topRows(80), held = all.bottomRows(20);
  LearnOptions o;
  o.order = 2;
  o.validation = &held;
  int status = 0;

  const Run k = time("em-kalman", y, o, 5);
  std::printf(
      "em-kalman T=100 n=26 K=2, regularisation auto (median of 5): %.3f s wall, %.3f s CPU, %d iterations (%.2f "
      "ms/iteration), kept %d, "
      "coupling penalty %.3g, rho %.2f, LL %.2f -> %.2f, exact final %.2f\n",
      k.seconds, k.cpuSeconds, k.iterations, 1e3 * k.seconds / std::max(1, k.iterations), k.kept, k.coupling, k.rho,
      k.firstLl, k.lastLl, k.finalLl);
  if (!k.ok || k.lastLl <= k.firstLl) {
    std::printf("FAIL: em-kalman did not improve the likelihood\n");
    status = 1;
  }
  if (std::min(k.seconds, k.cpuSeconds) > 0.5) {
    std::printf("FAIL: em-kalman over its 0.5 s budget\n");
    status = 1;
  }

  LearnOptions plain = o;
  plain.regularisation = Regularisation::None;
  const Run kn = time("em-kalman", y, plain, 5);
  std::printf("em-kalman, regularisation none (median of 5): %.3f s wall, %.3f s CPU, %d iterations, kept %d\n",
              kn.seconds, kn.cpuSeconds, kn.iterations, kn.kept);

  o.particles = 200;
  const Run c = time("em-condensation", y, o, 3);
  std::printf(
      "em-condensation Nc=200 T=100 n=26 K=2, FFBSi smoother, regularisation auto (median of 3): %.3f s wall, %.3f s "
      "CPU, %d iterations (%.1f ms/iteration), kept %d, particle LL %.2f -> %.2f, exact final %.2f\n",
      c.seconds, c.cpuSeconds, c.iterations, 1e3 * c.seconds / std::max(1, c.iterations), c.kept, c.firstLl, c.lastLl,
      c.finalLl);
  if (!c.ok) {
    std::printf("FAIL: em-condensation produced no finite model\n");
    status = 1;
  }
  if (std::min(c.seconds, c.cpuSeconds) > 5.0) {
    std::printf("FAIL: em-condensation over its 5 s budget\n");
    status = 1;
  }
  LearnOptions genealogy = o;
  genealogy.smoother = ParticleSmoother::Genealogy;
  const Run cg = time("em-condensation", y, genealogy, 3);
  std::printf("em-condensation Nc=200, genealogy smoother (median of 3): %.3f s wall, %.3f s CPU, %d iterations\n",
              cg.seconds, cg.cpuSeconds, cg.iterations);
  const Run l = time("least-squares", y, o, 5);
  std::printf("least-squares T=100 n=26 K=2: %.4f s, exact LL %.2f\n", l.seconds, l.finalLl);

  // flamectl learn --order auto --target light: K chosen among 2, 3 and 4 by the prior's cross-validation (in the
  // time), the light target for a light gradient over every parameter; and the same with K = 4 the only choice (what
  // the fixtures' 100-frame windows choose), which sets the cost of the choice's worst case.
  LearnOptions chosen = o;
  chosen.orderChoices = {2, 3, 4};
  chosen.lightGradient = Eigen::VectorXd::LinSpaced(26, 1.0, 2.0);
  chosen.target = PriorTarget::Light;
  LearnOptions four = chosen;
  four.orderChoices = {4};
  for (int k : {2, 3}) {
    LearnOptions one = chosen;
    one.orderChoices = {k};
    const Run r = time("em-kalman", y, one, 3);
    std::printf(
        "em-kalman, the defaults (--order auto --target light), K = %d (median of 3): %.3f s wall, %.3f s CPU, %d "
        "iterations\n",
        k, r.seconds, r.cpuSeconds, r.iterations);
  }
  for (const auto& [label, opts] :
       {std::pair<const char*, const LearnOptions*>{"K chosen among 2, 3, 4", &chosen}, {"K = 4", &four}}) {
    const Run ka = time("em-kalman", y, *opts, 3);
    std::printf(
        "em-kalman, the defaults (--order auto --target light), %s (median of 3): order %d, %.3f s wall, %.3f s CPU, "
        "%d iterations "
        "(budget 0.5 s at K = 2)\n",
        label, ka.order, ka.seconds, ka.cpuSeconds, ka.iterations);
    LearnOptions particles = *opts;
    particles.particles = 200;
    const Run ca = time("em-condensation", y, particles, 1);
    std::printf(
        "em-condensation Nc=200, the defaults (--order auto --target light), %s: order %d, %.3f s wall, %.3f s CPU, %d "
        "iterations "
        "(budget "
        "5 s at K = 2)\n",
        label, ca.order, ca.seconds, ca.cpuSeconds, ca.iterations);
  }
  return status;
}
