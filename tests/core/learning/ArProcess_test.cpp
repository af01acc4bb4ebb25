// Tests of ArProcess: exact Kalman likelihood, predictions, companion analysis, stabilisation, ARP.json.
#include <cmath>
#include <complex>

#include <gtest/gtest.h>

#include "core/learning/ArProcess.h"
#include "support/TestSupport.h"

using flame::learning::ArProcess;

namespace {

// Scalar AR(2) with complex roots r·e^{±iθ}: a1 = 2r cos θ, a2 = −r².
ArProcess oscillator(double r, double theta) {
  ArProcess p(2, 1);
  p.A(1)(0, 0) = 2 * r * std::cos(theta);
  p.A(2)(0, 0) = -r * r;
  p.d(0) = 0.3;
  p.B(0, 0) = 0.5;
  p.observationNoise(0, 0) = 0.04;
  p.stdev(0) = 1.3;
  return p;
}

}  // namespace

TEST(ArProcess, LikelihoodMatchesTheJointGaussian) {
  // AR(1), n = 1, R > 0: y is jointly Gaussian given the prior x_1 ~ N(y_1, s²).
  ArProcess p(1, 1);
  p.A(1)(0, 0) = 0.7;
  p.d(0) = 0.2;
  p.B(0, 0) = 0.6;
  p.observationNoise(0, 0) = 0.09;
  p.stdev(0) = 1.5;
  Eigen::MatrixXd y(6, 1);
  y << 0.3, 0.9, 1.1, 0.2, -0.4, 0.5;
  const int T = 6;
  // x_t = a^{t−1} x_1 + Σ a^{t−1−j} (d + b w_j): build mean and covariance of x, then y = x + v.
  Eigen::VectorXd mean(T);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(T, T);  // x = mean + g · [x_1 − c; w_2..w_T]
  const double a = 0.7, c = y(0, 0);
  mean(0) = c;
  g(0, 0) = 1.0;
  for (int t = 1; t < T; ++t) {
    mean(t) = a * mean(t - 1) + 0.2;
    g.row(t) = a * g.row(t - 1);
    g(t, t) = 0.6;
  }
  Eigen::VectorXd var = Eigen::VectorXd::Ones(T);
  var(0) = 1.5 * 1.5;
  const Eigen::MatrixXd cov = g * var.asDiagonal() * g.transpose() + 0.09 * Eigen::MatrixXd::Identity(T, T);
  const Eigen::VectorXd r = y.col(0) - mean;
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  const double expected =
      -0.5 * (T * std::log(2 * M_PI) + 2 * Eigen::MatrixXd(llt.matrixL()).diagonal().array().log().sum() +
              r.dot(llt.solve(r)));
  auto ll = p.logLikelihood(y);
  ASSERT_TRUE(ll.ok()) << ll.error();
  std::cout << "Kalman log-likelihood " << *ll << ", joint Gaussian " << expected << "\n";
  EXPECT_NEAR(*ll, expected, 1e-9);
}

TEST(ArProcess, PredictionWithoutNoiseIsTheRegression) {
  ArProcess p = oscillator(0.9, 0.5);
  p.observationNoise.setZero();
  Eigen::MatrixXd y = p.sample(30, 7);
  auto pred = p.predict(y);
  ASSERT_TRUE(pred.ok()) << pred.error();
  EXPECT_TRUE(std::isnan((*pred)(0, 0)));
  EXPECT_TRUE(std::isnan((*pred)(1, 0)));
  for (int t = 2; t < 30; ++t)
    EXPECT_NEAR((*pred)(t, 0), p.A(1)(0, 0) * y(t - 1, 0) + p.A(2)(0, 0) * y(t - 2, 0) + p.d(0), 1e-9);
}

TEST(ArProcess, EigenvaluesGiveTheOscillationFrequency) {
  const double theta = 2 * M_PI * 3.0 / 40.0;  // 3 Hz at 40 fps
  ArProcess p = oscillator(0.95, theta);
  EXPECT_NEAR(p.spectralRadius(), 0.95, 1e-9);
  EXPECT_TRUE(p.isStable());
  EXPECT_NEAR(p.dominantFrequency(40.0), 3.0, 1e-9);
  for (double f : p.frequencies(40.0)) EXPECT_NEAR(f, 3.0, 1e-9);
  // Real roots: no oscillation.
  ArProcess q(1, 2);
  q.A(1) << 0.5, 0.0, 0.0, -0.3;
  EXPECT_EQ(q.dominantFrequency(40.0), 0.0);
  EXPECT_NEAR(q.spectralRadius(), 0.5, 1e-12);
}

TEST(ArProcess, StabiliseContractsTheSpectrumKeepingFrequencies) {
  const double theta = 0.4;
  ArProcess p = oscillator(1.05, theta);
  EXPECT_FALSE(p.isStable());
  const double f = p.dominantFrequency(25.0);
  p.stabilise(0.99);
  std::cout << "stabilised: radius " << p.stabilisation.radiusBefore << " -> " << p.spectralRadius() << " (factor "
            << p.stabilisation.factor << ")\n";
  EXPECT_TRUE(p.stabilisation.applied);
  EXPECT_NEAR(p.spectralRadius(), 0.99, 1e-9);
  EXPECT_NEAR(p.dominantFrequency(25.0), f, 1e-9);
  ArProcess stable = oscillator(0.5, theta);
  stable.stabilise(0.99);
  EXPECT_FALSE(stable.stabilisation.applied);
}

TEST(ArProcess, RescalingShiftsTheLikelihoodByTheJacobian) {
  ArProcess p = oscillator(0.9, 0.3);
  const Eigen::MatrixXd z = p.sample(50, 3, true);
  Eigen::VectorXd m(1), s(1);
  m << 4.0;
  s << 2.5;
  const ArProcess q = p.rescaled(m, s);
  const Eigen::MatrixXd y = (z.array() * 2.5 + 4.0).matrix();
  // The prior variances scale with the process: p had stdev 1.3, q has 2.5 — compare like with like.
  ArProcess p1 = p;
  p1.stdev(0) = 1.0;
  const ArProcess q1 = p1.rescaled(m, s);
  EXPECT_NEAR(*q1.logLikelihood(y), *p1.logLikelihood(z) - 50 * std::log(2.5), 1e-8);
  EXPECT_NEAR(q.stationaryMean()(0), 4.0 + 2.5 * p.stationaryMean()(0), 1e-9);
}

// Variance matching (what synthesis samples) is a change of units about the stationary mean: on a
// coupled process the stationary variances become the targets exactly, the eigenvalues and the
// stationary mean stay, and a path drawn with the same seed is the old path rescaled about the
// mean, so every dimension's spectrum and every correlation is what it was.
TEST(ArProcess, VarianceMatchingIsAChangeOfUnitsThatKeepsEverySpectrum) {
  ArProcess p(2, 3);
  p.A(1) << 0.9, 0.3, 0.0, -0.2, 0.6, 0.25, 0.1, 0.0, 1.2;
  p.A(2) << -0.4, 0.0, 0.1, 0.05, -0.3, 0.0, 0.0, 0.1, -0.6;
  p.d << 0.5, -1.0, 2.0;
  p.B << 0.7, 0, 0, 0.2, 0.4, 0, -0.1, 0.3, 0.9;
  p.observationNoise = 0.01 * Eigen::MatrixXd::Identity(3, 3);
  ASSERT_TRUE(p.isStable());
  const Eigen::VectorXd target = (Eigen::VectorXd(3) << 2.0, 0.05, 30.0).finished();
  const Eigen::MatrixXd before = p.stationaryCovariance();
  ASSERT_GT((before.diagonal() - target).cwiseAbs().minCoeff(), 0.01);  // a real change
  ArProcess q = p;
  ASSERT_TRUE(q.matchStationaryVariance(target));
  const Eigen::MatrixXd after = q.stationaryCovariance();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(after(i, i) / target(i), 1.0, 1e-9) << i;
  EXPECT_NEAR((q.stationaryMean() - p.stationaryMean()).cwiseAbs().maxCoeff(), 0.0, 1e-9);
  EXPECT_NEAR(q.spectralRadius(), p.spectralRadius(), 1e-12);
  EXPECT_NEAR(q.dominantFrequency(40.0), p.dominantFrequency(40.0), 1e-9);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(after(i, j) / std::sqrt(after(i, i) * after(j, j)),
                  before(i, j) / std::sqrt(before(i, i) * before(j, j)), 1e-9);
  EXPECT_TRUE(q.B.isLowerTriangular());
  const Eigen::MatrixXd x = p.sample(400, 7), y = q.sample(400, 7);
  const Eigen::VectorXd m = p.stationaryMean();
  for (int i = 0; i < 3; ++i) {
    const double scale = std::sqrt(target(i) / before(i, i));
    const Eigen::VectorXd expected = ((x.col(i).array() - m(i)) * scale + m(i)).matrix();
    EXPECT_NEAR((y.col(i) - expected).cwiseAbs().maxCoeff(), 0.0, 1e-6 * std::max(1.0, scale)) << i;
  }
  ArProcess unstable = oscillator(1.05, 0.4);
  const ArProcess kept = unstable;
  EXPECT_FALSE(unstable.matchStationaryVariance(Eigen::VectorXd::Ones(1)));
  EXPECT_EQ(unstable.B, kept.B);
}

// Synthesis samples the process in units where each stationary variance is the spread of every
// row the process describes (spread², held-out rows included) less the observation noise; without
// a spread (older ARP.json files) the training rows' stdev² stands in.
TEST(ArProcess, SynthesisReproducesTheSpreadOfEveryRowLessTheObservationNoise) {
  ArProcess p(2, 2);
  p.A(1) << 1.2, 0.1, 0.0, 0.5;
  p.A(2) << -0.5, 0.0, 0.0, -0.2;
  p.B << 0.3, 0, 0.05, 0.2;
  p.observationNoise = Eigen::Vector2d(0.04, 0.01).asDiagonal();
  p.mean = Eigen::Vector2d(0, 0);
  p.stdev = Eigen::Vector2d(1.0, 0.5);
  ASSERT_TRUE(p.isStable());
  const Eigen::VectorXd fromStdev = p.forSynthesis().stationaryCovariance().diagonal();
  EXPECT_NEAR(fromStdev(0), 1.0 - 0.04, 1e-9);
  EXPECT_NEAR(fromStdev(1), 0.25 - 0.01, 1e-9);
  p.spread = Eigen::Vector2d(2.0, 0.5);
  const Eigen::VectorXd fromSpread = p.forSynthesis().stationaryCovariance().diagonal();
  EXPECT_NEAR(fromSpread(0), 4.0 - 0.04, 1e-9);
  EXPECT_NEAR(fromSpread(1), 0.25 - 0.01, 1e-9);
  p.spread = Eigen::Vector2d(0.1, 0.5);  // noisier than it varies: 5 % of the variance is kept
  EXPECT_NEAR(p.forSynthesis().stationaryCovariance()(0, 0), 0.05 * 0.01, 1e-12);
}

TEST(ArProcess, SamplingIsDeterministicPerSeed) {
  ArProcess p = oscillator(0.9, 0.3);
  EXPECT_EQ(p.sample(20, 11, true), p.sample(20, 11, true));
  EXPECT_NE(p.sample(20, 11, true), p.sample(20, 12, true));
}

TEST(ArProcess, JsonRoundTrip) {
  ArProcess p(2, 3);
  p.A(1) << 0.5, 0.1, 0, 0, 0.4, 0, 0.2, 0, 0.3;
  p.A(2) = -0.1 * Eigen::MatrixXd::Identity(3, 3);
  p.d << 1, 2, 3;
  p.B = Eigen::MatrixXd::Identity(3, 3) * 0.25;
  p.observationNoise = Eigen::MatrixXd::Identity(3, 3) * 0.01;
  p.mean << 1, 1, 1;
  p.stdev << 2, 3, 4;
  p.spread = (Eigen::VectorXd(3) << 2.5, 3, 6).finished();
  p.method = "em-kalman";
  p.columns = {"a", "b", "c"};
  p.logLikelihoodHistory = {-10, -5.5};
  const std::string dir = flame::test::scratchDir();
  ASSERT_TRUE(p.save(dir + "/ARP.json").ok());
  auto q = ArProcess::load(dir + "/ARP.json");
  ASSERT_TRUE(q.ok()) << q.error();
  EXPECT_EQ(q->order(), 2);
  EXPECT_EQ(q->dim(), 3);
  EXPECT_EQ(q->A(1), p.A(1));
  EXPECT_EQ(q->A(2), p.A(2));
  EXPECT_EQ(q->d, p.d);
  EXPECT_EQ(q->B, p.B);
  EXPECT_EQ(q->observationNoise, p.observationNoise);
  EXPECT_EQ(q->stdev, p.stdev);
  EXPECT_EQ(q->spread, p.spread);
  EXPECT_EQ(q->columns, p.columns);
  EXPECT_EQ(q->logLikelihoodHistory, p.logLikelihoodHistory);
  EXPECT_EQ(q->method, "em-kalman");
}

TEST(ArProcess, LoaderRejectsBadFiles) {
  const std::string ok = ArProcess(1, 2).toJson();
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"", "not valid JSON"},
      {"[1,2]", "expected a JSON object"},
      {"{\"order\":1}", "missing key 'dim'"},
      {R"({"order":0,"dim":1,"A":[],"d":[0],"B":[[1]]})", "'order'"},
      {R"({"order":1,"dim":1,"A":[[[1,2]]],"d":[0],"B":[[1]]})", "A[0] row 0"},
      {R"({"order":1,"dim":1,"A":[[[0.5]]],"d":["x"],"B":[[1]]})", "d entry 0"},
      {R"({"order":2,"dim":1,"A":[[[0.5]]],"d":[0],"B":[[1]]})", "'A' must be a list of 2"},
      {R"({"order":1,"dim":1,"A":[[[0.5]]],"d":[0],"B":[[1]],"observation_noise":[[-1]]})", "positive semi-definite"},
      {R"({"order":1,"dim":1,"A":[[[0.5]]],"d":[0],"B":[[1]],"scaling":{"mean":[0],"std":[0]}})", "scaling.std"},
      {R"({"order":1,"dim":1,"A":[[[0.5]]],"d":[0],"B":[[1]],"scaling":{"mean":[0],"std":[1],"spread":[0]}})",
       "scaling.spread"},
      {R"({"order":1,"dim":1,"A":[[[0.5]]],"d":[0],"B":[[1]],"scaling":{"mean":[0],"std":[1],"spread":[1,2]}})",
       "scaling.spread"},
      {R"({"order":1,"dim":1,"A":[[[0.5]]],"d":[0],"B":[[1]],"stabilisation":{"applied":"yes"},"columns":[1]})",
       "columns"},
  };
  for (const Case& c : cases) {
    auto r = ArProcess::fromJson(c.text, "ARP.json");
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.error().find("ARP.json"), std::string::npos) << r.error();
    EXPECT_NE(r.error().find(c.expect), std::string::npos) << r.error();
  }
  EXPECT_TRUE(ArProcess::fromJson(ok, "ARP.json").ok());
  // Every prefix of a valid file fails cleanly (a cheap fuzz of the loader).
  for (size_t i = 0; i + 1 < ok.size(); i += 7) EXPECT_FALSE(ArProcess::fromJson(ok.substr(0, i), "x").ok());
  EXPECT_FALSE(ArProcess::load("/nonexistent/ARP.json").ok());
}
