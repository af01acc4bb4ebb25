// AugmentedKalman: exact likelihood, one-step predictions and RTS-smoothed moments of an ArProcess.
#include "core/learning/AugmentedKalman.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace flame::learning {

namespace {

constexpr double kLog2Pi = 1.8378770664093454836;

double logDet(const Eigen::LLT<Eigen::MatrixXd>& llt) { return 2.0 * llt.matrixLLT().diagonal().array().log().sum(); }

// Cholesky that survives a (numerically) semi-definite matrix by adding a small jitter.
void robustLlt(Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::MatrixXd& a) {
  llt.compute(a);
  double jitter = 1e-12 * std::max(1e-300, a.diagonal().cwiseAbs().maxCoeff());
  while (llt.info() != Eigen::Success && jitter < 1e300) {
    Eigen::MatrixXd b = a;
    b.diagonal().array() += jitter;
    llt.compute(b);
    jitter *= 100.0;
  }
}

// In place, a ← (a + aᵀ)/2. (Written as `a = 0.5 * (a + a.transpose())` Eigen reads entries it
// has already overwritten, and the result is not symmetric.)
void symmetrise(Eigen::MatrixXd& a) {
  for (Eigen::Index c = 0; c < a.cols(); ++c)
    for (Eigen::Index r = c + 1; r < a.rows(); ++r) a(r, c) = a(c, r) = 0.5 * (a(r, c) + a(c, r));
}

bool nearlyEqual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const double scale = 1.0 + a.cwiseAbs().maxCoeff();
  return (a - b).cwiseAbs().maxCoeff() <= 1e-9 * scale;
}

}  // namespace

AugmentedKalman::AugmentedKalman(const ArProcess& p)
    : k_(p.order()),
      n_(p.dim()),
      m_(p.order() * p.dim()),
      a_(p.stackedA()),
      d_(p.d),
      q_(p.innovationCovariance()),
      r_(p.observationNoise),
      priorVar_(p.stdev.array().square()) {}

void AugmentedKalman::applyF(const Eigen::MatrixXd& in, Eigen::MatrixXd& out) const {
  out.resize(m_, in.cols());
  out.topRows(n_).noalias() = a_ * in;
  if (m_ > n_) out.bottomRows(m_ - n_) = in.topRows(m_ - n_);
}

void AugmentedKalman::initialPosterior(const Eigen::MatrixXd& yt, Eigen::VectorXd& mean, Eigen::MatrixXd& cov,
                                       double& ll) const {
  // yt is n × T (time in columns).
  mean.resize(m_);
  for (int j = 0; j < k_; ++j) mean.segment(j * n_, n_) = yt.col(k_ - 1 - j);
  Eigen::VectorXd p0(m_);
  for (int j = 0; j < k_; ++j) p0.segment(j * n_, n_) = priorVar_;
  Eigen::MatrixXd s = p0.asDiagonal();
  for (int j = 0; j < k_; ++j) s.block(j * n_, j * n_, n_, n_) += r_;
  Eigen::LLT<Eigen::MatrixXd> llt;
  robustLlt(llt, s);
  // The prior mean is the observations themselves, so the innovation is zero.
  ll = -0.5 * (m_ * kLog2Pi + logDet(llt));
  const Eigen::MatrixXd p0m = p0.asDiagonal();
  cov = p0m - p0m * llt.solve(p0m);
  symmetrise(cov);
}

double AugmentedKalman::forward(const Eigen::MatrixXd& yt, bool store, Eigen::MatrixXd* predictions) {
  const int T = static_cast<int>(yt.cols());
  const int states = T - k_ + 1;
  if (store) {
    mf_.resize(states);
    mp_.resize(states);
    pf_.resize(states);
    pp_.resize(states);
  }
  steadyFrom_ = -1;
  Eigen::VectorXd m;
  Eigen::MatrixXd p;
  double ll = 0.0;
  initialPosterior(yt, m, p, ll);
  if (store) {
    mf_[0] = m;
    pf_[0] = p;
    mp_[0] = m;
    pp_[0] = p;
  }
  Eigen::VectorXd mpred(m_), e(n_);
  Eigen::MatrixXd fp(m_, m_), fpT(m_, m_), ppred(m_, m_), prevPpred, gain(m_, n_);
  Eigen::LLT<Eigen::MatrixXd> llt;
  double logDetS = 0.0;
  bool steady = false;
  for (int s = 1; s < states; ++s) {
    const int t = k_ - 1 + s;
    mpred.head(n_).noalias() = a_ * m;
    mpred.head(n_) += d_;
    if (m_ > n_) mpred.tail(m_ - n_) = m.head(m_ - n_);
    if (!steady) {
      applyF(p, fp);
      fpT = fp.transpose();
      applyF(fpT, ppred);
      ppred.topLeftCorner(n_, n_) += q_;
      symmetrise(ppred);
      if (s >= 2 && nearlyEqual(ppred, prevPpred)) {
        steady = true;
        steadyFrom_ = s;
      }
      prevPpred = ppred;
      robustLlt(llt, ppred.topLeftCorner(n_, n_) + r_);
      logDetS = logDet(llt);
      gain = llt.solve(ppred.topRows(n_)).transpose();
      p = ppred;
      p.noalias() -= gain * ppred.topRows(n_);
      symmetrise(p);
    }
    e = yt.col(t) - mpred.head(n_);
    ll += -0.5 * (n_ * kLog2Pi + logDetS + e.dot(llt.solve(e)));
    if (predictions) predictions->row(t) = mpred.head(n_).transpose();
    m = mpred;
    m.noalias() += gain * e;
    if (store) {
      mf_[s] = m;
      mp_[s] = mpred;
      pf_[s] = p;
      pp_[s] = ppred;
    }
  }
  return ll;
}

double AugmentedKalman::filter(const Eigen::MatrixXd& series, Eigen::MatrixXd* predictions) {
  if (predictions) predictions->setConstant(series.rows(), series.cols(), std::numeric_limits<double>::quiet_NaN());
  const Eigen::MatrixXd yt = series.transpose();
  return forward(yt, false, predictions);
}

double AugmentedKalman::smooth(const Eigen::MatrixXd& series, SufficientStats& st) {
  const Eigen::MatrixXd yt = series.transpose();
  const double ll = forward(yt, true, nullptr);
  const int states = static_cast<int>(mf_.size());
  Eigen::VectorXd msNext = mf_[states - 1], msPrev(m_), xhat(n_), res(n_);
  Eigen::MatrixXd psNext = pf_[states - 1], psPrev(m_, m_), fpf(m_, m_), j(m_, m_), cross(m_, m_), tmp(m_, m_);
  Eigen::LLT<Eigen::MatrixXd> llt;
  bool gainSteady = false, smootherSteady = false;
  for (int s = states - 1; s >= 1; --s) {
    const int t = k_ - 1 + s;
    const bool inSteady = steadyFrom_ >= 0 && s >= steadyFrom_;
    if (!inSteady) gainSteady = smootherSteady = false;
    if (!gainSteady) {
      // J_{s−1} = P_{s−1|s−1} Fᵀ P_{s|s−1}⁻¹, computed as (P_{s|s−1}⁻¹ F P_{s−1|s−1})ᵀ.
      applyF(pf_[s - 1], fpf);
      robustLlt(llt, pp_[s]);
      j = llt.solve(fpf).transpose();
      gainSteady = inSteady;
    }
    msPrev = mf_[s - 1];
    msPrev.noalias() += j * (msNext - mp_[s]);
    if (!smootherSteady) {
      // P_{s−1|T} = P_{s−1|s−1} + J (P_{s|T} − P_{s|s−1}) Jᵀ, where P_{s|s−1} Jᵀ = F P_{s−1|s−1}:
      // (P_{s|T} − P_{s|s−1}) Jᵀ = cross − fpf, one product fewer than the textbook form.
      cross.noalias() = psNext * j.transpose();
      tmp = cross - fpf;
      psPrev = pf_[s - 1];
      psPrev.noalias() += j * tmp;
      symmetrise(psPrev);
      if (gainSteady && nearlyEqual(psPrev, psNext)) smootherSteady = true;
    }
    // Moments of the transition z_{s−1} → x_t.
    xhat = msNext.head(n_);
    st.xx.noalias() += xhat * xhat.transpose();
    st.xx += psNext.topLeftCorner(n_, n_);
    st.xphi.leftCols(m_).noalias() += xhat * msPrev.transpose();
    st.xphi.leftCols(m_) += cross.topRows(n_);
    st.xphi.col(m_) += xhat;
    st.phiphi.topLeftCorner(m_, m_).noalias() += msPrev * msPrev.transpose();
    st.phiphi.topLeftCorner(m_, m_) += psPrev;
    st.phiphi.col(m_).head(m_) += msPrev;
    st.phiphi.row(m_).head(m_) += msPrev.transpose();
    st.phiphi(m_, m_) += 1.0;
    st.transitions += 1.0;
    res = yt.col(t) - xhat;
    st.residual.noalias() += res * res.transpose();
    st.residual += psNext.topLeftCorner(n_, n_);
    st.observations += 1.0;
    msNext = msPrev;
    if (!smootherSteady) psNext = psPrev;
  }
  // The first K observations are blocks of the first state.
  for (int b = 0; b < k_; ++b) {
    res = yt.col(k_ - 1 - b) - msNext.segment(b * n_, n_);
    st.residual.noalias() += res * res.transpose();
    st.residual += psNext.block(b * n_, b * n_, n_, n_);
    st.observations += 1.0;
  }
  return ll;
}

}  // namespace flame::learning
