// Tests of LearnSession, the learn step both front ends run: the held-out rows, and the spread that
// synthesis reproduces.
#include <cmath>

#include <gtest/gtest.h>

#include "core/learning/ArProcess.h"
#include "core/model/LearnSession.h"

using flame::learning::ArProcess;
using flame::model::LearnRequest;
using flame::model::LearnSession;

namespace {

Eigen::VectorXd columnStd(const Eigen::MatrixXd& x) {
  const Eigen::RowVectorXd m = x.colwise().mean();
  return ((x.rowwise() - m).array().square().colwise().sum() / double(x.rows() - 1)).sqrt().transpose();
}

}  // namespace

// A flame whose last 20 of 100 frames vary three times as much as the first 80 (a draught): EM
// learns from the first 80 and the last 20 only choose its iteration and score it, but the process
// records the spread of all 100, and synthesis samples that spread less the observation noise.
TEST(LearnSession, TheProcessKeepsTheSpreadOfEveryRowItWasGiven) {
  ArProcess truth(2, 2);
  truth.A(1) << 1.3, 0.0, 0.1, 0.6;
  truth.A(2) << -0.6, 0.0, 0.0, -0.1;
  truth.B << 0.4, 0.0, 0.1, 0.3;
  ASSERT_TRUE(truth.isStable());
  Eigen::MatrixXd series = truth.sample(100, 5);
  const Eigen::RowVectorXd centre = series.colwise().mean();
  series.bottomRows(20) = ((series.bottomRows(20).rowwise() - centre) * 3.0).rowwise() + centre;

  LearnRequest request;
  request.method = "em-kalman";
  request.holdout = 0.2;
  auto out = LearnSession(request).learn(series, {"a", "b"}, "draught");
  ASSERT_TRUE(out.ok()) << out.error();
  EXPECT_EQ(out->trainingRows, 80);
  EXPECT_EQ(out->heldOutRows, 20);
  const ArProcess& p = out->result.process;
  const Eigen::VectorXd all = columnStd(series), train = columnStd(series.topRows(80));
  ASSERT_EQ(p.spread.size(), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(p.spread(i) / all(i), 1.0, 1e-9) << i;
    EXPECT_NEAR(p.stdev(i) / train(i), 1.0, 1e-9) << i;
    EXPECT_GT(p.spread(i), 1.3 * p.stdev(i)) << i;  // the draught is a real change
  }
  ASSERT_TRUE(p.isStable());
  const Eigen::VectorXd synthesized = p.forSynthesis().stationaryCovariance().diagonal();
  for (int i = 0; i < 2; ++i) {
    const double target = std::max(all(i) * all(i) - p.observationNoise(i, i), 0.05 * all(i) * all(i));
    EXPECT_NEAR(synthesized(i) / target, 1.0, 1e-6) << i;
  }
  // Scoring the held-out rows uses the learned process itself, not the spread.
  ASSERT_TRUE(out->heldOut.has_value());
  EXPECT_EQ(out->heldOut->rows, 20);
}
