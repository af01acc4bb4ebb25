// ArProcess: companion-matrix analysis, sampling, Kalman scoring, rescaling and ARP.json (de)serialisation.
#include "core/learning/ArProcess.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "capture/FileIo.h"
#include "capture/OutputPolicy.h"
#include "core/learning/AugmentedKalman.h"
#include "core/learning/GaussianRng.h"

namespace flame::learning {

using json = nlohmann::json;

ArProcess::ArProcess(int order, int dim)
    : d(Eigen::VectorXd::Zero(dim)),
      B(Eigen::MatrixXd::Identity(dim, dim)),
      observationNoise(Eigen::MatrixXd::Zero(dim, dim)),
      mean(Eigen::VectorXd::Zero(dim)),
      stdev(Eigen::VectorXd::Ones(dim)),
      order_(order),
      dim_(dim),
      a_(static_cast<size_t>(order), Eigen::MatrixXd::Zero(dim, dim)) {}

Eigen::MatrixXd ArProcess::stackedA() const {
  Eigen::MatrixXd s(dim_, dim_ * order_);
  for (int k = 0; k < order_; ++k) s.middleCols(k * dim_, dim_) = a_[static_cast<size_t>(k)];
  return s;
}

void ArProcess::setStackedA(const Eigen::MatrixXd& s) {
  assert(s.rows() == dim_ && s.cols() == dim_ * order_);
  for (int k = 0; k < order_; ++k) a_[static_cast<size_t>(k)] = s.middleCols(k * dim_, dim_);
}

void ArProcess::setInnovationCovariance(const Eigen::MatrixXd& q) {
  const Eigen::MatrixXd sym = 0.5 * (q + q.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(sym);
  if (llt.info() == Eigen::Success) {
    B = llt.matrixL();
    return;
  }
  // Semi-definite: B = V sqrt(Λ) then made lower-triangular by a QR of Bᵀ (BBᵀ unchanged).
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(sym);
  const Eigen::MatrixXd root = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(root.transpose());
  Eigen::MatrixXd r = qr.matrixQR().triangularView<Eigen::Upper>();
  B = r.transpose();
  for (int i = 0; i < dim_; ++i)
    if (B(i, i) < 0) B.col(i) *= -1.0;
}

Eigen::MatrixXd ArProcess::companion() const {
  const int m = dim_ * order_;
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(m, m);
  f.topRows(dim_) = stackedA();
  if (m > dim_) f.bottomLeftCorner(m - dim_, m - dim_).setIdentity();
  return f;
}

std::vector<std::complex<double>> ArProcess::eigenvalues() const {
  if (dim_ == 0 || order_ == 0) return {};
  Eigen::EigenSolver<Eigen::MatrixXd> es(companion(), false);
  std::vector<std::complex<double>> out;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) out.push_back(es.eigenvalues()(i));
  return out;
}

double ArProcess::spectralRadius() const {
  double r = 0.0;
  for (const auto& l : eigenvalues()) r = std::max(r, std::abs(l));
  return r;
}

std::vector<double> ArProcess::frequencies(double fps) const {
  std::vector<double> f;
  for (const auto& l : eigenvalues()) f.push_back(std::abs(std::arg(l)) * fps / (2.0 * M_PI));
  return f;
}

double ArProcess::dominantFrequency(double fps) const {
  double best = -1.0, freq = 0.0;
  for (const auto& l : eigenvalues()) {
    if (std::abs(l.imag()) <= 1e-12 * std::max(1.0, std::abs(l))) continue;
    if (std::abs(l) > best) {
      best = std::abs(l);
      freq = std::abs(std::arg(l)) * fps / (2.0 * M_PI);
    }
  }
  return freq;
}

Eigen::VectorXd ArProcess::stationaryMean() const {
  Eigen::MatrixXd s = Eigen::MatrixXd::Identity(dim_, dim_);
  for (const auto& a : a_) s -= a;
  return s.colPivHouseholderQr().solve(d);
}

void ArProcess::stabilise(double maxRadius) {
  const double rho = spectralRadius();
  stabilisation.radiusBefore = rho;
  if (rho <= maxRadius || rho == 0.0) {
    stabilisation.radiusAfter = rho;
    return;
  }
  // det(λ^K I − Σ A_k λ^{K−k}) = 0 with A_k → s^k A_k has roots sλ: a pure contraction of the spectrum.
  const double s = maxRadius / rho;
  double sk = 1.0;
  for (auto& a : a_) {
    sk *= s;
    a *= sk;
  }
  stabilisation.applied = true;
  stabilisation.factor = s;
  stabilisation.radiusAfter = spectralRadius();
}

Eigen::MatrixXd ArProcess::stationaryCovariance() const {
  if (!isStable()) return {};
  const int m = dim_ * order_;
  // Doubling: Σ = Σ_j F^j G F^jᵀ, summed as S ← S + F S Fᵀ, F ← F², which doubles the terms per step.
  Eigen::MatrixXd f = companion();
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(m, m);
  s.topLeftCorner(dim_, dim_) = innovationCovariance();
  for (int i = 0; i < 60; ++i) {
    const Eigen::MatrixXd add = f * s * f.transpose();
    s += add;
    f = f * f;
    if (add.cwiseAbs().maxCoeff() <= 1e-13 * s.cwiseAbs().maxCoeff() || f.cwiseAbs().maxCoeff() < 1e-300) break;
  }
  Eigen::MatrixXd x = s.topLeftCorner(dim_, dim_);
  return 0.5 * (x + x.transpose());
}

bool ArProcess::matchStationaryVariance(const Eigen::VectorXd& variances) {
  if (variances.size() != dim_ || !isStable()) return false;
  const Eigen::MatrixXd sigma = stationaryCovariance();
  if (sigma.size() == 0) return false;
  // A change of units about the stationary mean m: x' = m + D (x − m) with D diagonal is the
  // process A_k' = D A_k D⁻¹, B' = D B, d' = (I − Σ A_k') m. Its stationary covariance is D Σ D,
  // so D_ii = sqrt(target_i / Σ_ii) matches every variance exactly, and it keeps the eigenvalues,
  // every dimension's normalised spectrum and every correlation (scaling rows of B alone reshaped
  // the spectra of coupled dimensions).
  Eigen::VectorXd D = Eigen::VectorXd::Ones(dim_);
  for (int i = 0; i < dim_; ++i)
    if (sigma(i, i) > 0 && variances(i) > 0 && std::isfinite(variances(i)))
      D(i) = std::sqrt(variances(i) / sigma(i, i));
  if (!D.allFinite()) return false;
  const Eigen::VectorXd m = stationaryMean();
  if (!m.allFinite()) return false;
  const Eigen::VectorXd inv = D.cwiseInverse();
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(dim_, dim_);
  for (auto& a : a_) {
    a = D.asDiagonal() * a * inv.asDiagonal();
    sum += a;
  }
  B = D.asDiagonal() * B;  // lower-triangular stays lower-triangular
  if (observationNoise.rows() == dim_) observationNoise = D.asDiagonal() * observationNoise * D.asDiagonal();
  d = (Eigen::MatrixXd::Identity(dim_, dim_) - sum) * m;
  return B.allFinite();
}

ArProcess ArProcess::forSynthesis() const {
  ArProcess out = *this;
  const Eigen::VectorXd& sd = spread.size() == dim_ ? spread : stdev;
  if (!isStable() || sd.size() != dim_) return out;
  const Eigen::ArrayXd var = sd.array().square();
  const Eigen::VectorXd target = (var - observationNoise.diagonal().array()).max(0.05 * var).matrix();
  out.matchStationaryVariance(target);
  return out;
}

Eigen::MatrixXd ArProcess::sample(int steps, uint64_t seed, bool observed, int burnIn) const {
  GaussianRng rng(seed);
  const int total = steps + burnIn;
  Eigen::MatrixXd x(dim_, total + order_);
  const Eigen::VectorXd start = isStable() ? stationaryMean() : mean;
  for (int k = 0; k < order_; ++k) x.col(k) = start;
  Eigen::VectorXd w(dim_);
  for (int t = order_; t < total + order_; ++t) {
    Eigen::VectorXd v = d;
    for (int k = 1; k <= order_; ++k) v.noalias() += a_[static_cast<size_t>(k - 1)] * x.col(t - k);
    for (int i = 0; i < dim_; ++i) w(i) = rng.normal();
    v.noalias() += B * w;
    x.col(t) = v;
  }
  Eigen::MatrixXd out = x.rightCols(steps).transpose();
  if (observed && observationNoise.cwiseAbs().maxCoeff() > 0) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (observationNoise + observationNoise.transpose()));
    const Eigen::MatrixXd root = es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
    for (int t = 0; t < steps; ++t) {
      for (int i = 0; i < dim_; ++i) w(i) = rng.normal();
      out.row(t) += (root * w).transpose();
    }
  }
  return out;
}

Result<Eigen::MatrixXd> ArProcess::predict(const Eigen::MatrixXd& series) const {
  if (series.cols() != dim_)
    return fail("predict: the series has " + std::to_string(series.cols()) + " columns, the process " +
                std::to_string(dim_));
  if (series.rows() < order_ + 1)
    return fail("predict: the series has " + std::to_string(series.rows()) +
                " rows, need at least order + 1 = " + std::to_string(order_ + 1));
  if (!series.allFinite()) return fail("predict: the series has non-finite values");
  Eigen::MatrixXd out;
  AugmentedKalman(*this).filter(series, &out);
  return out;
}

Result<double> ArProcess::logLikelihood(const Eigen::MatrixXd& series) const {
  if (series.cols() != dim_)
    return fail("log-likelihood: the series has " + std::to_string(series.cols()) + " columns, the process " +
                std::to_string(dim_));
  if (series.rows() < order_)
    return fail("log-likelihood: the series has " + std::to_string(series.rows()) + " rows, need at least the order " +
                std::to_string(order_));
  if (!series.allFinite()) return fail("log-likelihood: the series has non-finite values");
  const double ll = AugmentedKalman(*this).filter(series);
  if (!std::isfinite(ll)) return fail("log-likelihood: not finite (degenerate process)");
  return ll;
}

ArProcess ArProcess::rescaled(const Eigen::VectorXd& m, const Eigen::VectorXd& s) const {
  // x = S z + m:  x_t = Σ S A_k S⁻¹ x_{t−k} + S d + (I − Σ S A_k S⁻¹) m + S B w.
  ArProcess out = *this;
  const Eigen::VectorXd inv = s.cwiseInverse();
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(dim_, dim_);
  for (int k = 0; k < order_; ++k) {
    out.a_[static_cast<size_t>(k)] = s.asDiagonal() * a_[static_cast<size_t>(k)] * inv.asDiagonal();
    sum += out.a_[static_cast<size_t>(k)];
  }
  out.d = s.cwiseProduct(d) + m - sum * m;
  out.B = s.asDiagonal() * B;
  out.observationNoise = s.asDiagonal() * observationNoise * s.asDiagonal();
  out.mean = m;
  out.stdev = s;
  return out;
}

Status ArProcess::validate(const std::string& origin) const {
  if (order_ < 1) return fail(origin + ": order must be ≥ 1");
  if (dim_ < 1) return fail(origin + ": dim must be ≥ 1");
  auto shape = [&](const Eigen::MatrixXd& mtx, Eigen::Index r, Eigen::Index c, const std::string& what) -> Status {
    if (mtx.rows() != r || mtx.cols() != c)
      return fail(origin + ": " + what + " is " + std::to_string(mtx.rows()) + "x" + std::to_string(mtx.cols()) +
                  ", expected " + std::to_string(r) + "x" + std::to_string(c));
    if (!mtx.allFinite()) return fail(origin + ": " + what + " has non-finite values");
    return {};
  };
  for (int k = 1; k <= order_; ++k) FLAME_TRY(shape(A(k), dim_, dim_, "A[" + std::to_string(k - 1) + "]"));
  FLAME_TRY(shape(d, dim_, 1, "d"));
  FLAME_TRY(shape(B, dim_, dim_, "B"));
  FLAME_TRY(shape(observationNoise, dim_, dim_, "observation_noise"));
  FLAME_TRY(shape(mean, dim_, 1, "scaling.mean"));
  FLAME_TRY(shape(stdev, dim_, 1, "scaling.std"));
  if ((stdev.array() <= 0.0).any()) return fail(origin + ": scaling.std must be > 0");
  if (spread.size() != 0) {
    FLAME_TRY(shape(spread, dim_, 1, "scaling.spread"));
    if (!((spread.array() > 0.0).all() && spread.allFinite()))
      return fail(origin + ": scaling.spread must be finite and > 0");
  }
  const double scale = 1.0 + observationNoise.cwiseAbs().maxCoeff();
  if ((observationNoise - observationNoise.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    return fail(origin + ": observation_noise is not symmetric");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(observationNoise, Eigen::EigenvaluesOnly);
  if (es.eigenvalues().minCoeff() < -1e-9 * scale)
    return fail(origin + ": observation_noise is not positive semi-definite");
  if (static_cast<int>(columns.size()) != 0 && static_cast<int>(columns.size()) != dim_)
    return fail(origin + ": columns has " + std::to_string(columns.size()) + " names, expected " +
                std::to_string(dim_));
  return {};
}

namespace {

json matrixJson(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

json vectorJson(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

Result<Eigen::MatrixXd> parseMatrix(const json& j, int n, const std::string& what) {
  if (!j.is_array() || static_cast<int>(j.size()) != n)
    return fail(what + " must be a list of " + std::to_string(n) + " rows");
  Eigen::MatrixXd m(n, n);
  for (int r = 0; r < n; ++r) {
    const json& row = j[static_cast<size_t>(r)];
    if (!row.is_array() || static_cast<int>(row.size()) != n)
      return fail(what + " row " + std::to_string(r) + " must have " + std::to_string(n) + " numbers");
    for (int c = 0; c < n; ++c) {
      const json& v = row[static_cast<size_t>(c)];
      if (!v.is_number())
        return fail(what + " row " + std::to_string(r) + " entry " + std::to_string(c) + " is not a number");
      m(r, c) = v.get<double>();
    }
  }
  return m;
}

Result<Eigen::VectorXd> parseVector(const json& j, int n, const std::string& what) {
  if (!j.is_array() || static_cast<int>(j.size()) != n)
    return fail(what + " must be a list of " + std::to_string(n) + " numbers");
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) {
    if (!j[static_cast<size_t>(i)].is_number()) return fail(what + " entry " + std::to_string(i) + " is not a number");
    v(i) = j[static_cast<size_t>(i)].get<double>();
  }
  return v;
}

}  // namespace

std::string ArProcess::toJson(int indent) const {
  json j;
  j["order"] = order_;
  j["dim"] = dim_;
  json a = json::array();
  for (const auto& ak : a_) a.push_back(matrixJson(ak));
  j["A"] = std::move(a);
  j["d"] = vectorJson(d);
  j["B"] = matrixJson(B);
  j["observation_noise"] = matrixJson(observationNoise);
  j["log_likelihood"] = logLikelihoodHistory;
  j["held_out_log_likelihood"] = heldOutLogLikelihoodHistory;
  j["kept_iteration"] = keptIteration;
  j["regularisation"] = {{"mode", regularisation.mode},
                         {"coupling", regularisation.coupling},
                         {"within_group", regularisation.withinGroup},
                         {"covariance_shrinkage", regularisation.covarianceShrinkage},
                         {"target", regularisation.target}};
  if (!regularisation.orders.empty()) {
    json choice = json::array();
    for (size_t i = 0; i < regularisation.orders.size() && i < regularisation.orderErrors.size(); ++i)
      choice.push_back({{"order", regularisation.orders[i]},
                        {"cv_error", std::isfinite(regularisation.orderErrors[i]) ? json(regularisation.orderErrors[i])
                                                                                  : json(nullptr)}});
    j["regularisation"]["order_choice"] = choice;
  }
  j["method"] = method;
  j["scaling"] = {{"mean", vectorJson(mean)}, {"std", vectorJson(stdev)}};
  if (spread.size() == dim_) j["scaling"]["spread"] = vectorJson(spread);
  j["columns"] = columns;
  j["spectral_radius"] = spectralRadius();
  j["stabilisation"] = {{"applied", stabilisation.applied},
                        {"radius_before", stabilisation.radiusBefore},
                        {"radius_after", stabilisation.radiusAfter},
                        {"factor", stabilisation.factor}};
  return j.dump(indent);
}

Result<ArProcess> ArProcess::fromJson(const std::string& text, const std::string& origin) {
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) return fail(origin + ": not valid JSON");
  if (!j.is_object()) return fail(origin + ": expected a JSON object");
  for (const char* key : {"order", "dim", "A", "d", "B"})
    if (!j.contains(key)) return fail(origin + ": missing key '" + key + "'");
  if (!j["order"].is_number_integer() || j["order"].get<int64_t>() < 1 || j["order"].get<int64_t>() > 64)
    return fail(origin + ": 'order' must be an integer in 1..64");
  if (!j["dim"].is_number_integer() || j["dim"].get<int64_t>() < 1 || j["dim"].get<int64_t>() > 4096)
    return fail(origin + ": 'dim' must be an integer in 1..4096");
  const int k = static_cast<int>(j["order"].get<int64_t>());
  const int n = static_cast<int>(j["dim"].get<int64_t>());
  ArProcess p(k, n);
  auto wrap = [&](const Error& e) { return fail(origin + ": " + e.message); };
  if (!j["A"].is_array() || static_cast<int>(j["A"].size()) != k)
    return fail(origin + ": 'A' must be a list of " + std::to_string(k) + " matrices (one per order)");
  for (int i = 0; i < k; ++i) {
    auto m = parseMatrix(j["A"][static_cast<size_t>(i)], n, "A[" + std::to_string(i) + "]");
    if (!m) return wrap(std::move(m).takeError());
    p.A(i + 1) = *m;
  }
  auto dv = parseVector(j["d"], n, "d");
  if (!dv) return wrap(std::move(dv).takeError());
  p.d = *dv;
  auto bm = parseMatrix(j["B"], n, "B");
  if (!bm) return wrap(std::move(bm).takeError());
  p.B = *bm;
  if (j.contains("observation_noise")) {
    auto r = parseMatrix(j["observation_noise"], n, "observation_noise");
    if (!r) return wrap(std::move(r).takeError());
    p.observationNoise = *r;
  }
  if (j.contains("scaling")) {
    const json& s = j["scaling"];
    if (!s.is_object() || !s.contains("mean") || !s.contains("std"))
      return fail(origin + ": 'scaling' must be an object with 'mean' and 'std'");
    auto mv = parseVector(s["mean"], n, "scaling.mean");
    if (!mv) return wrap(std::move(mv).takeError());
    auto sv = parseVector(s["std"], n, "scaling.std");
    if (!sv) return wrap(std::move(sv).takeError());
    p.mean = *mv;
    p.stdev = *sv;
    if (s.contains("spread")) {
      auto spread = parseVector(s["spread"], n, "scaling.spread");
      if (!spread) return wrap(std::move(spread).takeError());
      p.spread = *spread;
    }
  }
  if (j.contains("method")) {
    if (!j["method"].is_string()) return fail(origin + ": 'method' must be a string");
    p.method = j["method"].get<std::string>();
  }
  if (j.contains("log_likelihood")) {
    if (!j["log_likelihood"].is_array()) return fail(origin + ": 'log_likelihood' must be a list of numbers");
    for (const auto& v : j["log_likelihood"]) {
      if (!v.is_number()) return fail(origin + ": 'log_likelihood' must be a list of numbers");
      p.logLikelihoodHistory.push_back(v.get<double>());
    }
  }
  if (j.contains("held_out_log_likelihood")) {
    const json& h = j["held_out_log_likelihood"];
    if (!h.is_array()) return fail(origin + ": 'held_out_log_likelihood' must be a list of numbers");
    for (const auto& v : h) {
      // JSON has no NaN: an iteration without a finite score is written as null.
      if (v.is_null())
        p.heldOutLogLikelihoodHistory.push_back(std::numeric_limits<double>::quiet_NaN());
      else if (v.is_number())
        p.heldOutLogLikelihoodHistory.push_back(v.get<double>());
      else
        return fail(origin + ": 'held_out_log_likelihood' must be a list of numbers");
    }
  }
  if (j.contains("kept_iteration")) {
    if (!j["kept_iteration"].is_number_integer() || j["kept_iteration"].get<int64_t>() < 0 ||
        j["kept_iteration"].get<int64_t>() > 100000000)
      return fail(origin + ": 'kept_iteration' must be an integer ≥ 0");
    p.keptIteration = static_cast<int>(j["kept_iteration"].get<int64_t>());
  }
  if (j.contains("regularisation") && j["regularisation"].is_object()) {
    const json& r = j["regularisation"];
    auto number = [&](const char* key) { return r.contains(key) && r[key].is_number() ? r[key].get<double>() : 0.0; };
    if (r.contains("mode") && r["mode"].is_string()) p.regularisation.mode = r["mode"].get<std::string>();
    p.regularisation.coupling = number("coupling");
    p.regularisation.withinGroup = number("within_group");
    p.regularisation.covarianceShrinkage = number("covariance_shrinkage");
    if (r.contains("target") && r["target"].is_string()) p.regularisation.target = r["target"].get<std::string>();
    if (r.contains("order_choice") && r["order_choice"].is_array())
      for (const json& c : r["order_choice"])
        if (c.is_object() && c.contains("order") && c["order"].is_number_integer()) {
          p.regularisation.orders.push_back(c["order"].get<int>());
          p.regularisation.orderErrors.push_back(c.contains("cv_error") && c["cv_error"].is_number()
                                                     ? c["cv_error"].get<double>()
                                                     : std::numeric_limits<double>::infinity());
        }
  }
  if (j.contains("columns")) {
    if (!j["columns"].is_array()) return fail(origin + ": 'columns' must be a list of strings");
    for (const auto& v : j["columns"]) {
      if (!v.is_string()) return fail(origin + ": 'columns' must be a list of strings");
      p.columns.push_back(v.get<std::string>());
    }
  }
  if (j.contains("stabilisation") && j["stabilisation"].is_object()) {
    const json& s = j["stabilisation"];
    auto number = [&](const char* key, double fallback) {
      return s.contains(key) && s[key].is_number() ? s[key].get<double>() : fallback;
    };
    p.stabilisation.applied = s.contains("applied") && s["applied"].is_boolean() && s["applied"].get<bool>();
    p.stabilisation.radiusBefore = number("radius_before", 0.0);
    p.stabilisation.radiusAfter = number("radius_after", 0.0);
    p.stabilisation.factor = number("factor", 1.0);
  }
  FLAME_TRY(p.validate(origin));
  return p;
}

Status ArProcess::save(const std::string& path) const {
  FLAME_TRY(validate(path));
  FLAME_TRY(capture::checkReplaceable(path, capture::OutputKind::JsonFile));  // replaces only a JSON file
  return capture::writeFileAtomic(path, toJson() + "\n");
}

Result<ArProcess> ArProcess::load(const std::string& path) {
  auto text = capture::readBoundedFile(path, kMaxFileBytes);
  if (!text) return std::move(text).takeError();
  return fromJson(*text, path);
}

}  // namespace flame::learning
