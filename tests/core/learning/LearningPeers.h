// LearningPeers: the baselines a learned process must beat on held-out rows — persistence and cross-validated ridge
// AR(2).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "core/learning/ArProcess.h"

namespace flame::test {

/// Held-out one-step scores of a series split into its first `train` rows and the rest.
struct PeerScores {
  double persistence = 0.0;   ///< MSE of x̂_t = x_{t−1}
  double ridge = 0.0;         ///< MSE of ridge least squares on [x_{t−1}, x_{t−2}, 1]
  double ridgePenalty = 0.0;  ///< its penalty (× rows), chosen by blocked cross-validation
  double best() const { return std::min(persistence, ridge); }
};

/// Training mean and standard deviation of each column.
inline void trainingScale(const Eigen::MatrixXd& y, int train, Eigen::VectorXd& mean, Eigen::VectorXd& sd) {
  mean = y.topRows(train).colwise().mean().transpose();
  sd = ((y.topRows(train).rowwise() - mean.transpose()).array().square().colwise().sum() / (train - 1))
           .sqrt()
           .transpose();
}

/// Mean over the cells of rows train…T−1 of ((y − ŷ)/sd)², sd the training std ("training-std units").
inline double heldOutMse(const Eigen::MatrixXd& y, const Eigen::MatrixXd& predicted, int train) {
  Eigen::VectorXd mean, sd;
  trainingScale(y, train, mean, sd);
  const Eigen::Index test = y.rows() - train;
  return ((y.bottomRows(test) - predicted.bottomRows(test)).array().rowwise() / sd.transpose().array()).square().mean();
}

/// One-step predictions of every row of `y` by the process (Kalman filter over the whole series,
/// so the held-out rows are predicted from the rows before them).
inline Eigen::MatrixXd processPredictions(const learning::ArProcess& p, const Eigen::MatrixXd& y) {
  return *p.predict(y);
}

/// The two peers, computed on the training rows only: persistence, and ridge regression of x_t on
/// [x_{t−1}, x_{t−2}, 1] (working units, the intercept unpenalised) whose penalty λ·N is chosen on a
/// log grid 10^-4…10^4 by 5-fold blocked cross-validation over time (blocks of consecutive rows,
/// 2 rows either side left out of the fit).
inline PeerScores peerScores(const Eigen::MatrixXd& y, int train) {
  const int n = static_cast<int>(y.cols()), T = static_cast<int>(y.rows());
  Eigen::VectorXd mean, sd;
  trainingScale(y, train, mean, sd);
  const Eigen::MatrixXd z = (y.rowwise() - mean.transpose()).array().rowwise() / sd.transpose().array();
  auto phi = [&](int t) {
    Eigen::VectorXd v(2 * n + 1);
    v << z.row(t - 1).transpose(), z.row(t - 2).transpose(), 1.0;
    return v;
  };
  auto fit = [&](const std::vector<int>& rows, double lambda) {
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(2 * n + 1, 2 * n + 1), b = Eigen::MatrixXd::Zero(2 * n + 1, n);
    for (int t : rows) {
      const Eigen::VectorXd v = phi(t);
      g += v * v.transpose();
      b += v * z.row(t);
    }
    g.diagonal().head(2 * n).array() += lambda * static_cast<double>(rows.size());
    return Eigen::MatrixXd(g.ldlt().solve(b));  // (2n+1) × n
  };
  PeerScores s;
  double bestCv = 1e300;
  const int N = train - 2, folds = 5;
  for (int e = -8; e <= 8; ++e) {
    const double lambda = std::pow(10.0, 0.5 * e);
    double sse = 0.0;
    for (int f = 0; f < folds; ++f) {
      const int b = 2 + f * N / folds, en = 2 + (f + 1) * N / folds;
      std::vector<int> rows;
      for (int t = 2; t < train; ++t)
        if (t < b - 2 || t >= en + 2) rows.push_back(t);
      const Eigen::MatrixXd c = fit(rows, lambda);
      for (int t = b; t < en; ++t) sse += (z.row(t) - phi(t).transpose() * c).squaredNorm();
    }
    if (sse < bestCv) {
      bestCv = sse;
      s.ridgePenalty = lambda;
    }
  }
  std::vector<int> rows;
  for (int t = 2; t < train; ++t) rows.push_back(t);
  const Eigen::MatrixXd c = fit(rows, s.ridgePenalty);
  Eigen::MatrixXd ridge = y, persistence = y;
  for (int t = train; t < T; ++t) {
    ridge.row(t) = (phi(t).transpose() * c).array() * sd.transpose().array() + mean.transpose().array();
    persistence.row(t) = y.row(t - 1);
  }
  s.persistence = heldOutMse(y, persistence, train);
  s.ridge = heldOutMse(y, ridge, train);
  return s;
}

}  // namespace flame::test
