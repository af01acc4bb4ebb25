// flamectl learn: learn an auto-regressive process from a CSV series or a flame model, or predict with one.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/Command.h"
#include "cli/Output.h"
#include "core/learning/ArProcess.h"
#include "core/learning/Learner.h"
#include "core/learning/TimeSeries.h"
#include "core/model/FlameModel.h"
#include "core/model/LearnSession.h"
#include "core/model/ModelFile.h"

namespace flame::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using learning::ArProcess;
using learning::TimeSeries;

struct LearnArgs {
  std::string series, model, out, predict;
  std::string method = "em-kalman";
  // The studio's defaults too (model::LearnRequest::defaultOptions): K chosen among 2, 3 and 4, the light target.
  std::string regularisation = "auto", smoother = "ffbsi", target = "light", order = "auto";
  learning::LearnOptions options = model::LearnRequest::defaultOptions();
  double holdout = 0.2;
  double fps = 40.0;
  bool fpsGiven = false;
  bool json = false;
  bool overwrite = false;
};

int runPredict(const LearnArgs& a, const GlobalOptions& g) {
  if (a.out.empty()) return reportError("--out: required with --predict (the predictions CSV)", kUsageError);
  if (int rc = checkOutput("--out", a.out, capture::OutputKind::CsvFile, a.overwrite, {a.predict, a.series})) return rc;
  auto p = ArProcess::load(a.predict);
  if (!p) return reportError(p.error());
  auto ts = TimeSeries::readCsv(a.series);
  if (!ts) return reportError(ts.error());
  if (ts->values.cols() != p->dim())
    return reportError(a.series + ": " + std::to_string(ts->values.cols()) + " columns, but " + a.predict +
                       " has dim " + std::to_string(p->dim()));
  if (!p->columns.empty() && p->columns != ts->columns)
    return reportError(a.series + ": the column names differ from those " + a.predict + " was learned on");
  auto pred = p->predict(ts->values);
  if (!pred) return reportError(a.series + ": " + pred.error());
  TimeSeries out{ts->columns, *pred};
  if (Status st = out.writeCsv(a.out); !st) return reportError(st.error());
  if (!g.quiet && !a.json)
    std::printf("wrote %d one-step predictions (first %d rows empty) to %s\n",
                static_cast<int>(pred->rows()) - p->order(), p->order(), a.out.c_str());
  if (a.json) std::cout << json{{"predictions", a.out}, {"rows", pred->rows()}, {"order", p->order()}}.dump() << "\n";
  return kOk;
}

int runLearn(LearnArgs a, const GlobalOptions& g) {
  if (!a.predict.empty()) {
    if (a.series.empty()) return reportError("--predict: needs --series (the series to predict)", kUsageError);
    return runPredict(a, g);
  }
  if (a.series.empty() == a.model.empty())
    return reportError("learn: give exactly one of --series X.csv or --model M.flmodel", kUsageError);
  if (!a.series.empty() && a.out.empty())
    return reportError("--out: required with --series (the ARP.json to write)", kUsageError);
  if (!(a.fps > 0.0) || !std::isfinite(a.fps)) return reportError("--fps: must be > 0", kUsageError);
  auto regularisation = learning::parseRegularisation(a.regularisation);
  if (!regularisation) return reportError(regularisation.error(), kUsageError);
  a.options.regularisation = *regularisation;
  auto smoother = learning::parseSmoother(a.smoother);
  if (!smoother) return reportError(smoother.error(), kUsageError);
  a.options.smoother = *smoother;
  auto target = learning::parsePriorTarget(a.target);
  if (!target) return reportError(target.error(), kUsageError);
  a.options.target = *target;
  if (a.order == "auto") {
    // K chosen among 2, 3 and 4 by the prior's cross-validation; plain ML has none, and keeps K = 2.
    a.options.order = 2;
    a.options.orderChoices.clear();
    if (a.options.regularisation != learning::Regularisation::None) a.options.orderChoices = {2, 3, 4};
  } else {
    a.options.orderChoices.clear();
    size_t used = 0;
    int k = 0;
    try {
      k = std::stoi(a.order, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != a.order.size())
      return reportError("--order: must be auto or a whole number in 1..16, got '" + a.order + "'", kUsageError);
    a.options.order = k;
  }
  if (Status st = a.options.check(); !st) return reportError(st.error(), kUsageError);
  model::LearnRequest request;
  request.method = a.method;
  request.options = a.options;
  request.holdout = a.holdout;
  if (Status st = request.check(); !st) return reportError(asFlag(st.error(), {{"holdout", "holdout"}}), kUsageError);
  if (!a.out.empty())
    if (int rc = checkOutput("--out", a.out, capture::OutputKind::JsonFile, a.overwrite, {a.series, a.model}))
      return rc;

  // A model is read and written by ModelFile only: its process is a typed member of the model.
  std::optional<model::FlameModel> flameModel;
  std::string source = a.series;
  TimeSeries ts;
  if (!a.model.empty()) {
    auto m = model::ModelFile::load(a.model);
    if (!m) return reportError(m.error());
    flameModel = std::move(*m);
    source = (fs::path(a.model) / "params.csv").string();
    if (!a.fpsGiven && flameModel->source().fps > 0) a.fps = flameModel->source().fps;
  } else {
    auto series = TimeSeries::readCsv(source);
    if (!series) return reportError(series.error());
    ts = std::move(*series);
  }
  const model::LearnSession session(request);
  auto progress = [&a, &g](const model::LearnPoint& p) {
    if (!a.json && !g.quiet) {
      if (p.heldOut && std::isfinite(*p.heldOut))
        std::printf("iteration %3d  log-likelihood %.6f  held-out %.6f\n", p.iteration, p.training, *p.heldOut);
      else
        std::printf("iteration %3d  log-likelihood %.6f\n", p.iteration, p.training);
    }
    std::fflush(stdout);
  };
  auto outcome = flameModel ? session.learn(*flameModel, source, progress)
                            : session.learn(ts.values, ts.columns, source, progress);
  if (!outcome) {
    const std::string e = asFlag(outcome.error(), {{"holdout", "holdout"}});
    return reportError(e, e.rfind("--holdout:", 0) == 0 ? kUsageError : 1);
  }
  const learning::LearnResult* result = &outcome->result;
  const ArProcess& p = result->process;
  const int train = outcome->trainingRows, test = outcome->heldOutRows;
  const model::HeldOutScore held = outcome->heldOut.value_or(model::HeldOutScore{});
  if (!a.out.empty())
    if (Status st = p.save(a.out); !st) return reportError(st.error());
  if (flameModel)
    if (Status st = model::ModelFile::save(*flameModel, a.model, /*overwrite=*/true); !st)
      return reportError(st.error());

  const double rho = p.spectralRadius();
  const double freq = p.dominantFrequency(a.fps);
  if (a.json) {
    json j;
    j["method"] = p.method;
    j["order"] = p.order();
    j["dim"] = p.dim();
    j["training_rows"] = train;
    j["held_out_rows"] = test;
    j["iterations"] = result->iterations;
    j["best_iteration"] = result->bestIteration;
    j["converged"] = result->converged;
    j["log_likelihood"] = p.logLikelihoodHistory;
    j["held_out_log_likelihood_per_iteration"] = p.heldOutLogLikelihoodHistory;
    j["regularisation"] = json::parse(p.toJson())["regularisation"];
    j["training_log_likelihood"] = result->finalLogLikelihood;
    if (test > 0)
      j["held_out"] = {{"one_step_rmse", held.rmse},
                       {"one_step_rmse_normalised", held.normalisedRmse},
                       {"log_likelihood", held.logLikelihood},
                       {"log_likelihood_per_step", held.logLikelihood / held.rows}};
    j["spectral_radius"] = rho;
    j["stabilised"] = p.stabilisation.applied;
    if (p.stabilisation.applied) j["spectral_radius_before"] = p.stabilisation.radiusBefore;
    j["dominant_frequency_hz"] = freq;
    j["fps"] = a.fps;
    if (!a.out.empty()) j["out"] = a.out;
    if (!a.model.empty()) j["model"] = a.model;
    std::cout << j.dump(2) << "\n";
  } else if (!g.quiet) {
    std::printf("%s: order %d over %d columns, %d training rows, %d held-out rows\n", p.method.c_str(), p.order(),
                p.dim(), train, test);
    std::printf(
        "iterations %d (%s)%s\n", result->iterations, result->converged ? "converged" : "stopped at --max-iter",
        test > 0 && a.method != "least-squares"
            ? (", kept iteration " + std::to_string(result->bestIteration) + ", the best on the held-out rows").c_str()
            : "");
    std::printf("training log-likelihood %.6f (exact)\n", result->finalLogLikelihood);
    if (result->prior.active) {
      std::printf(
          "regularisation %s: coupling penalty %.3g across groups, %.3g within, innovation correlations shrunk by "
          "%.2f, toward %s\n",
          learning::regularisationName(a.options.regularisation).c_str(), result->prior.coupling,
          result->prior.withinGroup, result->prior.covarianceShrinkage,
          result->prior.targetName == "light" ? "the per-parameter processes with the light's own"
                                              : "the per-parameter processes");
      if (!result->prior.orders.empty()) {
        std::string choice;
        for (size_t i = 0; i < result->prior.orders.size(); ++i) {
          char buf[64];
          std::snprintf(buf, sizeof buf, "%sK = %d: %.4f", i ? ", " : "", result->prior.orders[i],
                        result->prior.orderErrors[i]);
          choice += buf;
        }
        std::printf("order %d chosen by cross-validation (%s)\n", p.order(), choice.c_str());
      }
    }
    if (test > 0)
      std::printf("held-out one-step RMSE %.6g (normalised %.4f), log-likelihood %.6f (%.4f per step)\n", held.rmse,
                  held.normalisedRmse, held.logLikelihood, held.logLikelihood / held.rows);
    if (p.stabilisation.applied)
      std::printf("spectral radius %.4f (stabilised from %.4f by scaling A_k by %.4f^k)\n", rho,
                  p.stabilisation.radiusBefore, p.stabilisation.factor);
    else
      std::printf("spectral radius %.4f\n", rho);
    std::printf("dominant frequency %.3f Hz at %g fps\n", freq, a.fps);
    if (!a.out.empty()) std::printf("wrote %s\n", a.out.c_str());
    if (!a.model.empty()) std::printf("stored the process in %s\n", a.model.c_str());
  }
  return kOk;
}

const bool registered = registerCommand(
    {"learn", "Learn the flame's dynamics (auto-regressive process) from a series or a model", 70,
     [](CLI::App& app, const GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<LearnArgs>();
       app.add_option("--series", a->series, "CSV time series: a header row, one row per time step");
       app.add_option("--model", a->model,
                      "Flame model NAME.flmodel: learns its parameters' dynamics and stores the process in the model");
       app.add_option("--out", a->out, "ARP.json to write (with --predict: the predictions CSV)");
       app.add_option("--predict", a->predict,
                      "ARP.json: write one-step predictions of --series to --out instead of learning");
       app.add_option("--method", a->method, "em-kalman, em-condensation or least-squares")->capture_default_str();
       app.add_option("--order", a->order,
                      "Order K of the process: a number, or auto (2, 3 or 4, chosen by the prior's cross-validation; "
                      "2 with --regularisation none)")
           ->capture_default_str();
       app.add_option("--target", a->target,
                      "What the prior shrinks the process toward: light (the per-parameter processes with the "
                      "combination carrying the model's rendered total light given its own; with --model) or "
                      "parameters (the per-parameter processes alone; what light gives with --series)")
           ->capture_default_str();
       app.add_option("--particles", a->options.particles, "Particles Nc (em-condensation)")->capture_default_str();
       app.add_option(
              "--regularisation", a->regularisation,
              "auto: MAP-EM, coupling and covariance shrinkage chosen by blocked cross-validation; none: plain ML")
           ->capture_default_str();
       app.add_option("--smoother", a->smoother, "em-condensation's smoother: ffbsi (backward simulation) or genealogy")
           ->capture_default_str();
       app.add_option("--max-iter", a->options.maxIterations, "Maximum EM iterations")->capture_default_str();
       app.add_option("--patience", a->options.patience,
                      "EM stops after this many iterations without a better score (0: the learner's own, 3 for "
                      "em-kalman, 8 for em-condensation)")
           ->capture_default_str();
       app.add_option("--seed", a->options.seed, "Seed of the particle filter")->capture_default_str();
       app.add_option("--max-observation-noise", a->options.maxObservationNoise,
                      "EM: ceiling of the observation noise, a fraction of each parameter's variance (1: none)")
           ->capture_default_str();
       app.add_option(
              "--holdout", a->holdout,
              "Fraction of rows at the end kept out of learning, scored, and used by EM to choose its iteration")
           ->capture_default_str();
       app.add_option("--fps", a->fps, "Frame rate for the oscillation frequencies (default 40, or model.json's fps)")
           ->each([a](const std::string&) { a->fpsGiven = true; });
       app.add_flag("--overwrite", a->overwrite,
                    "Replace an existing --out file of the kind written (ARP.json, or the predictions CSV); anything "
                    "else is refused");
       app.add_flag("--json", a->json, "Print the summary as JSON");
       return [a, &g] { return runLearn(*a, g); };
     }});

}  // namespace
}  // namespace flame::cli
