// Tests of MAP-EM at the paper's size (T = 100, n = 26, K = 2): the cross-validated prior, recovery against the oracle,
// FFBSi against genealogy.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/learning/ArProcess.h"
#include "core/learning/AugmentedKalman.h"
#include "core/learning/EmCondensationLearner.h"
#include "core/learning/GaussianRng.h"
#include "core/learning/Learner.h"
#include "core/learning/Regularisation.h"
#include "core/learning/SufficientStats.h"

using namespace flame::learning;

namespace {

// The flame model's 26 columns (core/model: height, path_*, width_*, eigen_*).
std::vector<std::string> flameColumns() {
  std::vector<std::string> c{"height"};
  for (int i = 0; i < 10; ++i) c.push_back("path_" + std::to_string(i));
  for (int i = 0; i < 10; ++i) c.push_back("width_" + std::to_string(i));
  for (int i = 0; i < 5; ++i) c.push_back("eigen_" + std::to_string(i));
  return c;
}

// A flame-like AR(2) over 26 parameters: each a damped oscillator (4–14 Hz at 40 fps) or a slow
// drift, weak coupling inside its group, innovations sharing one common factor (the flame's light),
// observation noise of a fitted parameter. Stable by construction.
ArProcess flameLikeTruth(uint64_t seed) {
  const int n = 26;
  const auto groups = parameterGroups(flameColumns(), n);
  ArProcess p(2, n);
  GaussianRng rng(seed);
  for (int i = 0; i < n; ++i) {
    const double r = 0.75 + 0.2 * rng.uniform();
    const double hz = i % 3 == 2 ? 0.5 : 4.0 + 10.0 * rng.uniform();
    const double th = 2 * M_PI * hz / 40.0;
    p.A(1)(i, i) = 2 * r * std::cos(th);
    p.A(2)(i, i) = -r * r;
    for (int j = 0; j < n; ++j)
      if (j != i && groups[static_cast<size_t>(j)] == groups[static_cast<size_t>(i)])
        p.A(1)(i, j) = 0.03 * rng.normal();
  }
  p.stabilise(0.97);
  for (int i = 0; i < n; ++i) p.d(i) = rng.normal();
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = 0.5 * rng.normal();
  p.setInnovationCovariance(Eigen::MatrixXd::Identity(n, n) * 0.1 + v * v.transpose() * 0.1);
  p.observationNoise = Eigen::MatrixXd::Identity(n, n) * 0.05;
  return p;
}

LearnResult learnOrDie(const std::string& method, const Eigen::MatrixXd& y, const LearnOptions& o,
                       const std::vector<std::string>& columns = {}) {
  auto learner = makeLearner(method);
  EXPECT_TRUE(learner.ok());
  auto r = (*learner)->learn(y, o, columns);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? *r : LearnResult{};
}

double oneStepMse(const ArProcess& p, const Eigen::MatrixXd& y) {
  const Eigen::MatrixXd pred = *p.predict(y);
  const int k = p.order();
  return (y.bottomRows(y.rows() - k) - pred.bottomRows(y.rows() - k)).array().square().mean();
}

// Relative Frobenius error of the particle moments against the exact (RTS) ones.
double momentError(const SufficientStats& a, const SufficientStats& exact) {
  return (a.xphi - exact.xphi).norm() / exact.xphi.norm() + (a.phiphi - exact.phiphi).norm() / exact.phiphi.norm() +
         (a.xx - exact.xx).norm() / exact.xx.norm();
}

}  // namespace

TEST(Regularisation, GroupsComeFromTheColumnNames) {
  const auto g = parameterGroups(flameColumns(), 26);
  EXPECT_EQ(g[0], 0);
  EXPECT_EQ(g[1], g[10]);
  EXPECT_NE(g[1], g[11]);
  EXPECT_EQ(g[11], g[20]);
  EXPECT_EQ(g[21], g[25]);
  EXPECT_NE(g[0], g[1]);
  const auto unnamed = parameterGroups({}, 3);
  EXPECT_EQ(unnamed, (std::vector<int>{0, 1, 2}));
  const auto odd = parameterGroups({"a_1", "a_22", "_3", "b"}, 4);
  EXPECT_EQ(odd[0], odd[1]);
  EXPECT_NE(odd[2], odd[0]);
  EXPECT_NE(odd[3], odd[0]);
}

TEST(Regularisation, ShrinkageIntensityFollowsTheCorrelation) {
  GaussianRng rng(3);
  Eigen::MatrixXd independent(200, 6), common(200, 6);
  for (int t = 0; t < 200; ++t) {
    const double f = rng.normal();
    for (int j = 0; j < 6; ++j) {
      independent(t, j) = rng.normal();
      common(t, j) = f + 0.1 * rng.normal();
    }
  }
  const double ri = diagonalShrinkageIntensity(independent), rc = diagonalShrinkageIntensity(common);
  std::printf("Schäfer–Strimmer intensity: independent columns %.3f, one common factor %.3f\n", ri, rc);
  EXPECT_GT(ri, 0.5);
  EXPECT_LT(rc, 0.05);
}

TEST(Regularisation, CrossValidationChoosesTheStrengthFromTheData) {
  // A diagonal truth wants strong coupling penalties; a strongly coupled one weak penalties.
  const int n = 8;
  ArProcess diag(2, n), coupled(2, n);
  GaussianRng rng(11);
  for (int i = 0; i < n; ++i) {
    diag.A(1)(i, i) = coupled.A(1)(i, i) = 1.2;
    diag.A(2)(i, i) = coupled.A(2)(i, i) = -0.5;
    coupled.A(1)(i, (i + 1) % n) = 0.45;
    coupled.A(1)(i, (i + 3) % n) = -0.35;
  }
  coupled.stabilise(0.9);
  LearnOptions o;
  auto z = [](const ArProcess& p) {
    Eigen::MatrixXd y = p.sample(400, 5, false);
    y = (y.rowwise() - y.colwise().mean()).array().rowwise() / (y.array().square().colwise().mean().sqrt() + 1e-12);
    return y;
  };
  const auto groups = parameterGroups({}, n);
  auto pd = choosePrior(z(diag), o, groups);
  auto pc = choosePrior(z(coupled), o, groups);
  ASSERT_TRUE(pd.ok() && pc.ok());
  std::printf("chosen coupling penalty: diagonal truth %.3g, coupled truth %.3g (%zu candidates)\n", pd->coupling,
              pc->coupling, pd->candidates.size());
  EXPECT_GT(pd->coupling, 10 * pc->coupling);
  EXPECT_TRUE(pd->active);
  LearnOptions none;
  none.regularisation = Regularisation::None;
  EXPECT_FALSE(choosePrior(z(diag), none, groups)->active);
}

TEST(Regularisation, RecoveryAtThePapersSizeIsNearTheOracle) {
  // Simulated AR(2) series with observation noise, n = 26, each learned from T = 100 rows with the front ends'
  // defaults (MAP-EM, K chosen among 2, 3 and 4: model::LearnRequest::defaultOptions) and judged by the one-step
  // MSE on 2000 new rows of the same process, against the Kalman filter with the true parameters (the oracle).
  // The ratio is a random quantity of the 100 rows: over ten series it spreads 1.08-1.20x, so the goal,
  // 1.15x, is asserted on the median, each series within 1.25x, and MAP-EM better than ML-EM (which stops on its
  // held-out rows: median 1.17x, worst 3.5x). Learned whole (holdout 0), EM runs to its convergence under the prior;
  // printed beside it, em-kalman with the last 20 rows held out to choose the iteration (flamectl learn's default,
  // which learns from 80 rows then). em-condensation, 20x em-kalman's time, on the first five series.
  std::vector<double> whole[2], heldOut, plain;
  const char* methods[2] = {"em-kalman", "em-condensation"};
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    const ArProcess truth = flameLikeTruth(seed);
    const Eigen::MatrixXd y = truth.sample(100, 100 + seed, true);
    const Eigen::MatrixXd test = truth.sample(2000, 900 + seed, true);
    const Eigen::MatrixXd train = y.topRows(80), held = y.bottomRows(20);
    const double oracle = oneStepMse(truth, test);
    LearnOptions ml;
    ml.validation = &held;
    ml.regularisation = Regularisation::None;
    plain.push_back(oneStepMse(learnOrDie("em-kalman", train, ml, flameColumns()).process, test) / oracle);
    LearnOptions o;
    o.orderChoices = {2, 3, 4};
    for (int m = 0; m < (seed <= 5 ? 2 : 1); ++m) {
      const LearnResult r = learnOrDie(methods[m], y, o, flameColumns());
      whole[m].push_back(oneStepMse(r.process, test) / oracle);
      std::printf("seed %2llu %-15s: one-step MSE %.3fx the oracle's at K = %d, coupling %.3g/%.3g, rho %.2f\n",
                  static_cast<unsigned long long>(seed), methods[m], whole[m].back(), r.process.order(),
                  r.prior.coupling, r.prior.withinGroup, r.prior.covarianceShrinkage);
      EXPECT_LE(whole[m].back(), 1.25) << methods[m] << " seed " << seed;
    }
    o.validation = &held;
    const LearnResult h = learnOrDie("em-kalman", train, o, flameColumns());
    heldOut.push_back(oneStepMse(h.process, test) / oracle);
    std::printf("seed %2llu em-kalman from 80 rows, 20 held out: %.3fx at K = %d; ML em-kalman %.3fx\n",
                static_cast<unsigned long long>(seed), heldOut.back(), h.process.order(), plain.back());
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t h = v.size() / 2;
    return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  };
  const double medianMl = median(plain);
  for (int m = 0; m < 2; ++m) {
    const double med = median(whole[m]);
    std::printf("%-15s over %zu series: median ratio to the oracle %.3f, worst %.3f (issue goal <= 1.15%s)\n",
                methods[m], whole[m].size(), med, *std::max_element(whole[m].begin(), whole[m].end()),
                med <= 1.15 ? ", met" : ", NOT met");
    EXPECT_LE(med, 1.15) << methods[m];
    EXPECT_LT(med, medianMl) << methods[m];
  }
  std::printf("em-kalman from 80 rows with 20 held out: median %.3f; ML em-kalman: median %.3f\n", median(heldOut),
              medianMl);
}

TEST(Regularisation, BackwardSimulationMomentsAreCloserToTheExactOnes) {
  const ArProcess truth = flameLikeTruth(4);
  const Eigen::MatrixXd y = truth.sample(100, 41, true);
  SufficientStats exact(2, 26);
  AugmentedKalman(truth).smooth(y, exact);
  double errFf = 0, errGen = 0;
  for (uint64_t s = 1; s <= 3; ++s) {
    SufficientStats ff(2, 26), gen(2, 26);
    EmCondensationLearner::expectation(truth, y, 200, s, ff, ParticleSmoother::BackwardSimulation);
    EmCondensationLearner::expectation(truth, y, 200, s, gen, ParticleSmoother::Genealogy);
    errFf += momentError(ff, exact) / 3;
    errGen += momentError(gen, exact) / 3;
  }
  std::printf("particle moments against the exact RTS ones (Nc = 200, T = 100, n = 26): FFBSi %.4f, genealogy %.4f\n",
              errFf, errGen);
  EXPECT_LT(errFf, errGen);
}

TEST(Regularisation, CondensationComesWithinAFewPerCentOfEmKalman) {
  const ArProcess truth = flameLikeTruth(5);
  const Eigen::MatrixXd y = truth.sample(100, 51, true);
  const Eigen::MatrixXd train = y.topRows(80), held = y.bottomRows(20);
  LearnOptions o;
  o.validation = &held;
  const LearnResult k = learnOrDie("em-kalman", train, o, flameColumns());
  const LearnResult c = learnOrDie("em-condensation", train, o, flameColumns());
  const double llK = *k.process.logLikelihood(held), llC = *c.process.logLikelihood(held);
  const double gap = std::abs(llC - llK) / std::abs(llK);
  std::printf(
      "held-out log-likelihood: em-kalman %.2f (iteration %d), em-condensation %.2f (iteration %d): %.2f %% apart\n",
      llK, k.bestIteration, llC, c.bestIteration, 100 * gap);
  EXPECT_LT(gap, 0.03);
  EXPECT_GT((k.process.stackedA() - c.process.stackedA()).norm(), 0.0);
  // Both keep an iteration that beats the initial guess on the held-out rows.
  for (const LearnResult* r : {&k, &c}) {
    ASSERT_GE(r->bestIteration, 1);
    ASSERT_EQ(static_cast<int>(r->trace.size()), r->iterations);
    EXPECT_GT(r->trace[static_cast<size_t>(r->bestIteration - 1)].heldOutLogLikelihood,
              r->trace[0].heldOutLogLikelihood);
  }
}

namespace {

// Least-squares AR(K) coefficients of one series, by QR (independent of the library's normal equations).
Eigen::VectorXd arByQr(const Eigen::VectorXd& s, int order) {
  const int N = static_cast<int>(s.size()) - order;
  Eigen::MatrixXd phi(N, order);
  for (int t = 0; t < N; ++t)
    for (int k = 0; k < order; ++k) phi(t, k) = s(t + order - k - 1);
  return phi.colPivHouseholderQr().solve(s.tail(N));
}

// Per-dimension AR(4) with two resonances each: a slow one (1.25 Hz, the gusts) and a fast one (12 Hz, the
// puffing) at 40 fps, as the gusty fixture's parameters have; the product of two AR(2) polynomials.
ArProcess twoResonances(int n) {
  ArProcess p(4, n);
  for (int i = 0; i < n; ++i) {
    const double r1 = 0.9, t1 = 2 * M_PI * 1.25 / 40.0, r2 = 0.9 - 0.02 * i, t2 = 2 * M_PI * 12.0 / 40.0;
    const double a1 = 2 * r1 * std::cos(t1), b1 = -r1 * r1, a2 = 2 * r2 * std::cos(t2), b2 = -r2 * r2;
    // (1 − a1 L − b1 L²)(1 − a2 L − b2 L²) = 1 − c1 L − c2 L² − c3 L³ − c4 L⁴
    p.A(1)(i, i) = a1 + a2;
    p.A(2)(i, i) = b1 + b2 - a1 * a2;
    p.A(3)(i, i) = -(a1 * b2 + a2 * b1);
    p.A(4)(i, i) = -b1 * b2;
  }
  p.setInnovationCovariance(Eigen::MatrixXd::Identity(n, n) * 0.1);
  p.observationNoise = Eigen::MatrixXd::Identity(n, n) * 0.01;
  return p;
}

}  // namespace

TEST(Regularisation, TheLightTargetGivesTheLightCombinationItsOwnProcessAndLeavesTheRestPerParameter) {
  const int n = 6, K = 4;
  Eigen::MatrixXd z = twoResonances(n).sample(300, 7, true);
  z = (z.rowwise() - z.colwise().mean()).array().rowwise() / (z.array().square().colwise().mean().sqrt());
  Eigen::VectorXd u(n);
  u << 0.5, -0.2, 0.7, 0.1, 0.3, -0.4;
  u.normalize();
  const Eigen::MatrixXd target = lightTarget(z, K, u, LearnOptions{}.ridge);
  ASSERT_EQ(target.rows(), n);
  ASSERT_EQ(target.cols(), n * K + 1);
  EXPECT_EQ(target.col(n * K).norm(), 0.0) << "d is not shrunk toward anything but 0";
  const Eigen::VectorXd phi = arByQr(z * u, K);
  Eigen::VectorXd v = Eigen::VectorXd::Unit(n, 1);
  v -= u * u.dot(v);  // a direction orthogonal to the light's
  for (int k = 0; k < K; ++k) {
    const Eigen::MatrixXd tk = target.block(0, k * n, n, n);
    EXPECT_LT((tk * u - phi(k) * u).norm(), 1e-4) << "lag " << k + 1 << ": the light combination's own AR(K)";
    Eigen::VectorXd dv(n);
    for (int i = 0; i < n; ++i) dv(i) = arByQr(z.col(i), K)(k) * v(i);
    EXPECT_LT((tk * v - dv).norm(), 1e-4) << "lag " << k + 1 << ": the per-parameter processes elsewhere";
  }
  // The prior takes the combination it is given (any scale), and the parameters' target without one or when asked.
  LearnOptions o;
  o.order = K;
  o.target = PriorTarget::Light;
  auto prior = choosePrior(z, o, parameterGroups({}, n), 3.0 * u);
  ASSERT_TRUE(prior.ok()) << prior.error();
  EXPECT_EQ(prior->targetName, "light");
  ASSERT_EQ(prior->combination.size(), n);
  EXPECT_NEAR(prior->combination.dot(u), 1.0, 1e-12);
  EXPECT_LT((prior->target - target).norm(), 1e-6 * target.norm());
  EXPECT_EQ(choosePrior(z, o, parameterGroups({}, n))->targetName, "parameters");
  o.target = PriorTarget::Parameters;
  EXPECT_EQ(choosePrior(z, o, parameterGroups({}, n), u)->targetName, "parameters");
  // A learner names a light gradient that does not fit the columns.
  o.target = PriorTarget::Light;
  o.lightGradient = Eigen::VectorXd::Ones(n - 1);
  auto wrong = (*makeLearner("em-kalman"))->learn(z, o);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().find("the light gradient has 5 values for 6 columns"), std::string::npos) << wrong.error();
}

TEST(Regularisation, TheOrderIsChosenByCrossValidationAndStoredWithTheProcess) {
  // Two resonances a parameter need K = 4; K = 2 holds one. The choice is made on the rows given.
  const int n = 4;
  const Eigen::MatrixXd y = twoResonances(n).sample(400, 3, true);
  LearnOptions o;
  o.orderChoices = {2, 3, 4};
  const LearnResult r = learnOrDie("least-squares", y, o);
  ASSERT_EQ(r.prior.orders, (std::vector<int>{2, 3, 4}));
  ASSERT_EQ(r.prior.orderErrors.size(), 3u);
  std::printf("cross-validation error by order: K = 2 %.4f, K = 3 %.4f, K = 4 %.4f; chosen %d\n",
              r.prior.orderErrors[0], r.prior.orderErrors[1], r.prior.orderErrors[2], r.process.order());
  EXPECT_EQ(r.process.order(), 4);
  EXPECT_LT(r.prior.orderErrors[2], r.prior.orderErrors[0]);
  // ARP.json keeps the choice and the target.
  auto back = ArProcess::fromJson(r.process.toJson(), "ARP.json");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->order(), 4);
  EXPECT_EQ(back->regularisation.orders, (std::vector<int>{2, 3, 4}));
  ASSERT_EQ(back->regularisation.orderErrors.size(), 3u);
  EXPECT_NEAR(back->regularisation.orderErrors[2], r.prior.orderErrors[2], 1e-9);
  EXPECT_EQ(back->regularisation.target, "parameters");
  // EM learns at the chosen order too; plain ML cannot choose (no cross-validation) and learns at `order`.
  EXPECT_EQ(learnOrDie("em-kalman", y.topRows(200), o).process.order(), 4);
  o.regularisation = Regularisation::None;
  const LearnResult plain = learnOrDie("em-kalman", y.topRows(200), o);
  EXPECT_EQ(plain.process.order(), o.order);
  EXPECT_TRUE(plain.prior.orders.empty());
}
