// Tests of the learners: parameter recovery, EM monotonicity, Condensation vs exact EM, held-out scores, bad input.
#include <atomic>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/learning/ArProcess.h"
#include "core/learning/AugmentedKalman.h"
#include "core/learning/EmCondensationLearner.h"
#include "core/learning/GaussianRng.h"
#include "core/learning/Learner.h"
#include "core/learning/SufficientStats.h"

using namespace flame::learning;

namespace {

ArProcess trueAr1() {
  ArProcess p(1, 2);
  p.A(1) << 0.8, 0.15, -0.2, 0.6;
  p.d << 0.5, -0.3;
  Eigen::MatrixXd q(2, 2);
  q << 0.30, 0.05, 0.05, 0.20;
  p.setInnovationCovariance(q);
  p.observationNoise = Eigen::Vector2d(0.05, 0.08).asDiagonal();
  return p;
}

ArProcess trueAr2() {
  ArProcess p(2, 2);
  p.A(1) << 1.3, 0.1, 0.0, 0.9;
  p.A(2) << -0.6, 0.0, 0.1, -0.3;
  p.d << 0.2, 0.1;
  Eigen::MatrixXd q(2, 2);
  q << 0.10, 0.02, 0.02, 0.15;
  p.setInnovationCovariance(q);
  p.observationNoise = Eigen::Vector2d(0.03, 0.03).asDiagonal();
  return p;
}

struct Errors {
  double a = 0, d = 0, q = 0;
};

Errors errors(const ArProcess& truth, const ArProcess& est) {
  Errors e;
  e.a = (est.stackedA() - truth.stackedA()).norm();
  e.d = (est.d - truth.d).norm();
  e.q = (est.innovationCovariance() - truth.innovationCovariance()).norm() / truth.innovationCovariance().norm();
  return e;
}

LearnResult learnOrDie(const std::string& method, const Eigen::MatrixXd& y, const LearnOptions& o) {
  auto learner = makeLearner(method);
  EXPECT_TRUE(learner.ok());
  auto r = (*learner)->learn(y, o);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? *r : LearnResult{};
}

void recovery(const ArProcess& truth, const char* label, double tolA, double tolD, double tolQ) {
  ASSERT_LT(truth.spectralRadius(), 1.0);
  LearnOptions o;
  o.order = truth.order();
  o.maxIterations = 200;
  o.tolerance = 1e-7;
  Errors prev{1e9, 1e9, 1e9};
  const int lengths[] = {300, 1200, 4800};
  Errors last;
  for (int T : lengths) {
    const Eigen::MatrixXd y = truth.sample(T, 1000 + T, true);
    LearnResult r = learnOrDie("em-kalman", y, o);
    last = errors(truth, r.process);
    std::printf(
        "%s em-kalman T=%5d: |A-A*|_F %.4f  |d-d*| %.4f  |BB'-Q*|/|Q*| %.4f  R %.4f %.4f (true %.4f %.4f), %d "
        "iterations\n",
        label, T, last.a, last.d, last.q, r.process.observationNoise(0, 0), r.process.observationNoise(1, 1),
        truth.observationNoise(0, 0), truth.observationNoise(1, 1), r.iterations);
    prev = T == lengths[0] ? last : prev;
  }
  EXPECT_LT(last.a, prev.a);
  EXPECT_LT(last.q, prev.q);
  EXPECT_LT(last.d, prev.d);
  EXPECT_LT(last.a, tolA);
  EXPECT_LT(last.d, tolD);
  EXPECT_LT(last.q, tolQ);
}

}  // namespace

TEST(Learners, RecoverAr1WithObservationNoise) { recovery(trueAr1(), "AR(1)", 0.08, 0.12, 0.15); }

TEST(Learners, RecoverAr2WithObservationNoise) { recovery(trueAr2(), "AR(2)", 0.10, 0.12, 0.20); }

TEST(Learners, EmKalmanLikelihoodNeverDecreases) {
  const Eigen::MatrixXd y = trueAr2().sample(400, 5, true);
  LearnOptions o;
  o.order = 2;
  o.maxIterations = 60;
  o.tolerance = 0;
  o.patience = 1000;
  // Plain ML: EM's monotonicity is a property of the likelihood, not of the penalised M-step.
  o.regularisation = Regularisation::None;
  LearnResult r = learnOrDie("em-kalman", y, o);
  const auto& h = r.process.logLikelihoodHistory;
  ASSERT_GE(h.size(), 10u);
  double worst = 0;
  for (size_t i = 1; i < h.size(); ++i) worst = std::min(worst, h[i] - h[i - 1]);
  std::printf("em-kalman: %zu iterations, log-likelihood %.4f -> %.4f, largest decrease %.3g (tolerance 1e-6·|LL|)\n",
              h.size(), h.front(), h.back(), -worst);
  for (size_t i = 1; i < h.size(); ++i) EXPECT_GE(h[i] - h[i - 1], -1e-6 * std::abs(h[i])) << "iteration " << i + 1;
  EXPECT_GT(h.back(), h.front());
  // The recorded likelihood is the exact one of ArProcess::logLikelihood (same prior, same units).
  EXPECT_NEAR(r.finalLogLikelihood, *r.process.logLikelihood(y), 1e-9 * std::abs(r.finalLogLikelihood));
}

TEST(Learners, ParticleEstimateConvergesToTheExactLikelihood) {
  ArProcess p = trueAr2();
  const Eigen::MatrixXd y = p.sample(150, 9, true);
  const double exact = AugmentedKalman(p).filter(y);
  double prevErr = 1e300;
  for (int np : {10, 100, 1000}) {
    double err = 0;
    for (uint64_t s = 1; s <= 4; ++s) {
      SufficientStats st(2, 2);
      err += std::abs(EmCondensationLearner::expectation(p, y, np, s, st) - exact) / 4;
    }
    std::printf("particle filter Nc=%4d: mean |LL - exact| %.4f (exact %.4f)\n", np, err, exact);
    EXPECT_LT(err, prevErr);
    prevErr = err;
  }
  EXPECT_LT(prevErr, 0.5);
}

TEST(Learners, CondensationApproachesEmKalmanAsParticlesGrow) {
  const ArProcess truth = trueAr1();
  const Eigen::MatrixXd y = truth.sample(300, 21, true);
  LearnOptions o;
  o.order = 1;
  o.maxIterations = 40;
  const LearnResult exact = learnOrDie("em-kalman", y, o);
  std::vector<double> gaps;
  for (int np : {5, 50, 400}) {
    o.particles = np;
    const LearnResult r = learnOrDie("em-condensation", y, o);
    const double gap = exact.finalLogLikelihood - r.finalLogLikelihood;
    std::printf("em-condensation Nc=%3d: exact LL %.3f (em-kalman %.3f, gap %.3f), %d iterations\n", np,
                r.finalLogLikelihood, exact.finalLogLikelihood, gap, r.iterations);
    gaps.push_back(gap);
  }
  EXPECT_LT(gaps[1], gaps[0]);
  EXPECT_LT(gaps[2], gaps[0]);
  EXPECT_LT(std::abs(gaps[2]), 0.02 * std::abs(exact.finalLogLikelihood) + 5.0);
}

TEST(Learners, CondensationIsDeterministicPerSeed) {
  const Eigen::MatrixXd y = trueAr1().sample(120, 4, true);
  LearnOptions o;
  o.order = 1;
  o.particles = 50;
  o.maxIterations = 5;
  o.seed = 17;
  const LearnResult a = learnOrDie("em-condensation", y, o);
  const LearnResult b = learnOrDie("em-condensation", y, o);
  EXPECT_EQ(a.process.stackedA(), b.process.stackedA());
  EXPECT_EQ(a.process.logLikelihoodHistory, b.process.logLikelihoodHistory);
  o.seed = 18;
  const LearnResult c = learnOrDie("em-condensation", y, o);
  EXPECT_NE(a.process.logLikelihoodHistory, c.process.logLikelihoodHistory);
}

TEST(Learners, EmKalmanBeatsLeastSquaresOnNoisyHeldOutData) {
  // AR(1) seen through heavy noise is an ARMA(1,1) in the observations: least squares on the
  // observations cannot represent it, EM on the hidden state can.
  ArProcess truth = trueAr1();
  truth.observationNoise = Eigen::Vector2d(0.5, 0.5).asDiagonal();
  const Eigen::MatrixXd y = truth.sample(1000, 77, true);
  const Eigen::MatrixXd train = y.topRows(800), test = y.bottomRows(200);
  LearnOptions o;
  o.order = 1;
  o.maxIterations = 200;
  const LearnResult em = learnOrDie("em-kalman", train, o);
  const LearnResult ls = learnOrDie("least-squares", train, o);
  const double llEm = *em.process.logLikelihood(test), llLs = *ls.process.logLikelihood(test);
  std::printf("held-out log-likelihood (200 rows): em-kalman %.3f, least-squares %.3f, truth %.3f\n", llEm, llLs,
              *truth.logLikelihood(test));
  EXPECT_GT(llEm, llLs);
}

TEST(Learners, LeastSquaresIsExactOnNoiseFreeData) {
  ArProcess truth = trueAr1();
  truth.observationNoise.setZero();
  const Eigen::MatrixXd y = truth.sample(20000, 3, false);
  LearnOptions o;
  o.order = 1;
  const LearnResult r = learnOrDie("least-squares", y, o);
  const Errors e = errors(truth, r.process);
  std::printf("least-squares on noise-free AR(1), T=20000: |A-A*| %.4f |d-d*| %.4f |Q-Q*|/|Q*| %.4f\n", e.a, e.d, e.q);
  EXPECT_LT(e.a, 0.03);
  EXPECT_LT(e.q, 0.05);
  EXPECT_EQ(r.process.observationNoise.norm(), 0.0);
}

TEST(Learners, UnstableFitIsStabilisedAndReported) {
  // A random walk: the least-squares fit has a root at ~1.
  Eigen::MatrixXd y(300, 1);
  y(0, 0) = 0;
  for (int t = 1; t < 300; ++t) y(t, 0) = y(t - 1, 0) + 1.0 + 0.01 * std::sin(t * 1.7);
  LearnOptions o;
  o.order = 1;
  const LearnResult r = learnOrDie("least-squares", y, o);
  std::printf("random-walk fit: radius before %.5f, after %.5f\n", r.process.stabilisation.radiusBefore,
              r.process.spectralRadius());
  EXPECT_TRUE(r.process.stabilisation.applied);
  EXPECT_LE(r.process.spectralRadius(), 0.99 + 1e-9);
  EXPECT_TRUE(r.process.stackedA().allFinite());
}

TEST(Learners, ProgressAndCancel) {
  const Eigen::MatrixXd y = trueAr1().sample(200, 1, true);
  LearnOptions o;
  o.order = 1;
  int calls = 0;
  std::atomic<bool> cancel{false};
  o.cancel = &cancel;
  o.progress = [&](const Iteration& it) {
    ++calls;
    EXPECT_EQ(it.index, calls);
    EXPECT_TRUE(std::isfinite(it.logLikelihood));
    if (calls == 3) cancel = true;
  };
  for (const std::string m : {"em-kalman", "em-condensation"}) {
    calls = 0;
    cancel = false;
    auto r = (*makeLearner(m))->learn(y, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find("cancelled"), std::string::npos);
    EXPECT_EQ(calls, 3);
  }
}

TEST(Learners, BadInputGivesClearErrors) {
  EXPECT_NE(makeLearner("kalman").error().find("--method"), std::string::npos);
  LearnOptions o;
  Eigen::MatrixXd y = trueAr1().sample(100, 2, true);
  struct OptionCase {
    std::function<void(LearnOptions&)> edit;
    std::string expect;
  };
  const OptionCase bad[] = {
      {[](LearnOptions& x) { x.order = 0; }, "--order"},
      {[](LearnOptions& x) { x.particles = 1; }, "--particles"},
      {[](LearnOptions& x) { x.maxIterations = 0; }, "--max-iter"},
      {[](LearnOptions& x) { x.ridge = -1; }, "ridge"},
      {[](LearnOptions& x) { x.minVariance = 0; }, "minVariance"},
      {[](LearnOptions& x) { x.maxSpectralRadius = 1.0; }, "maxSpectralRadius"},
  };
  EXPECT_NE(parseRegularisation("map").error().find("--regularisation"), std::string::npos);
  EXPECT_NE(parseSmoother("fixed-lag").error().find("--smoother"), std::string::npos);
  EXPECT_EQ(*parseRegularisation("none"), Regularisation::None);
  EXPECT_EQ(*parseSmoother("genealogy"), ParticleSmoother::Genealogy);
  for (const auto& c : bad) {
    LearnOptions x;
    c.edit(x);
    EXPECT_NE(x.check().error().find(c.expect), std::string::npos) << x.check().error();
    for (const std::string& m : learnerNames()) {
      auto r = (*makeLearner(m))->learn(y, x);
      ASSERT_FALSE(r.ok());
      EXPECT_NE(r.error().find(c.expect), std::string::npos) << r.error();
    }
  }
  for (const std::string& m : learnerNames()) {
    auto made = makeLearner(m);
    const auto& learner = *made;
    Eigen::MatrixXd c = y;
    c.col(1).setConstant(3.0);
    auto r = learner->learn(c, o, {"width", "height"});
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find("'height' is constant"), std::string::npos) << r.error();
    r = learner->learn(y.topRows(6), o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find("needs at least"), std::string::npos) << r.error();
    Eigen::MatrixXd nan = y;
    nan(5, 0) = std::nan("");
    r = learner->learn(nan, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find("non-finite"), std::string::npos) << r.error();
  }
}

TEST(Learners, CollinearColumnsStayFinite) {
  // Two identical columns plus a scaled copy: the moments are singular; the ridge keeps the fit finite.
  Eigen::MatrixXd base = trueAr1().sample(200, 8, true);
  Eigen::MatrixXd y(200, 3);
  y.col(0) = base.col(0);
  y.col(1) = base.col(0);
  y.col(2) = (2.0 * base.col(0)).array() + 1.0;
  for (const std::string& m : learnerNames()) {
    LearnOptions o;
    o.order = 2;
    o.maxIterations = 20;
    auto r = (*makeLearner(m))->learn(y, o);
    ASSERT_TRUE(r.ok()) << m << ": " << r.error();
    EXPECT_TRUE(r->process.stackedA().allFinite()) << m;
    EXPECT_TRUE(r->process.B.allFinite()) << m;
    EXPECT_TRUE(std::isfinite(r->finalLogLikelihood)) << m;
  }
}

TEST(Learners, SmoothedMomentsAreExactlySymmetric) {
  // Second moments are symmetric by definition; the filter and smoother symmetrise their
  // covariances at every step, so rounding never accumulates into an asymmetric M-step.
  const ArProcess p = trueAr2();
  const Eigen::MatrixXd y = p.sample(150, 5, true);
  AugmentedKalman kalman(p);
  SufficientStats st(p.order(), p.dim());
  kalman.smooth(y, st);
  auto asymmetry = [](const Eigen::MatrixXd& m) {
    return (m - m.transpose()).cwiseAbs().maxCoeff() / (1.0 + m.cwiseAbs().maxCoeff());
  };
  EXPECT_LT(asymmetry(st.xx), 1e-13);
  EXPECT_LT(asymmetry(st.phiphi), 1e-13);
  EXPECT_LT(asymmetry(st.residual), 1e-13);
}

TEST(Learners, ValidationStopsEmBeforeItOverfits) {
  // Twelve coupled dimensions from 90 training rows: about 300 unknowns per EM iteration. Without
  // held-out rows EM runs on and predicts new rows worse; with them it keeps an early iteration.
  const int n = 12;
  ArProcess truth(2, n);
  GaussianRng rng(5);
  for (int i = 0; i < n; ++i) {
    truth.A(1)(i, i) = 1.1;
    truth.A(2)(i, i) = -0.5;
    for (int j = 0; j < n; ++j)
      if (j != i) truth.A(1)(i, j) = 0.03 * rng.normal();
  }
  truth.stabilise(0.95);
  truth.setInnovationCovariance(Eigen::MatrixXd::Identity(n, n) * 0.1);
  truth.observationNoise = Eigen::MatrixXd::Identity(n, n) * 0.01;
  const Eigen::MatrixXd y = truth.sample(150, 11, true);
  const Eigen::MatrixXd train = y.topRows(90), held = y.bottomRows(60);
  for (const std::string method : {"em-kalman", "em-condensation"}) {
    LearnOptions o;
    o.maxIterations = 60;
    o.regularisation = Regularisation::None;  // plain ML overfits; MAP-EM is tested in Regularisation_test
    LearnResult plain = learnOrDie(method, train, o);
    o.validation = &held;
    LearnResult validated = learnOrDie(method, train, o);
    const double llPlain = *plain.process.logLikelihood(held);
    const double llValidated = *validated.process.logLikelihood(held);
    std::printf(
        "%s: held-out log-likelihood %.2f after %d iterations without validation, %.2f keeping iteration %d of %d with "
        "it\n",
        method.c_str(), llPlain, plain.iterations, llValidated, validated.bestIteration, validated.iterations);
    EXPECT_GT(llValidated, llPlain) << method;
    EXPECT_LT(validated.iterations, plain.iterations) << method;
  }
}

// Each EM learner stops after its own patience without a better held-out score (LearnOptions::patience 0):
// em-kalman after 3, em-condensation after 8, since its particle E-step's first steps may score below
// its start before they rise past it; a patience given is kept by both.
TEST(Learners, EachLearnerStopsAfterItsOwnPatienceOrTheOneGiven) {
  const Eigen::MatrixXd y = trueAr2().sample(160, 9, true);
  const Eigen::MatrixXd train = y.topRows(120), held = y.bottomRows(40);
  EXPECT_EQ(LearnOptions{}.patience, 0);
  for (const auto& [method, own] :
       {std::pair<std::string, int>{"em-kalman", kEmPatience}, {"em-condensation", kParticlePatience}}) {
    for (int given : {0, 2, 5}) {
      LearnOptions o;
      o.maxIterations = 200;
      o.tolerance = 0;           // em-kalman: no stop by the likelihood's increase
      o.heldOutTolerance = 1e9;  // no iteration after the first counts as better: the stop is the patience
      o.patience = given;
      o.validation = &held;
      const LearnResult r = learnOrDie(method, train, o);
      const int expected = given > 0 ? given : own;
      EXPECT_EQ(r.iterations, 1 + expected) << method << ", patience " << given;
      EXPECT_TRUE(r.converged) << method;
    }
  }
  LearnOptions bad;
  bad.patience = -1;
  EXPECT_NE(bad.check().error().find("--patience"), std::string::npos);
}
