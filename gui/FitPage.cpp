// FitPage: the studio's front end to model::FlameModel::fit, model::measureQuality and the learning::Learner family.
#include "gui/FitPage.h"

#include <cmath>

#include <QComboBox>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QScrollArea>
#include <QSettings>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>
#include <QtCharts/QChart>
#include <QtCharts/QChartView>
#include <QtCharts/QLineSeries>
#include <QtCharts/QScatterSeries>
#include <QtCharts/QValueAxis>

#include "core/learning/Learner.h"
#include "core/model/FitSession.h"
#include "core/model/ModelFile.h"
#include "core/synthesis/SynthesisSession.h"
#include "gui/BackgroundJob.h"
#include "gui/DisplayMapper.h"
#include "gui/StudioSession.h"

namespace flame::gui {

namespace {

QSpinBox* spin(int lo, int hi, int value) {
  auto* s = new QSpinBox;
  s->setRange(lo, hi);
  s->setValue(value);
  return s;
}

}  // namespace

FitPage::FitPage(StudioSession& session, QWidget* parent) : QWidget(parent), session_(session) {
  job_ = new BackgroundJob(this);
  progress_ = std::make_shared<Progress>();

  auto* box = new QGroupBox("Model and learning");
  // Wrapped labels go in the box's column, not in the form: a QFormLayout row spanning both
  // columns gave them less height than their wrapped text needs, cutting the lines off.
  auto* column = new QVBoxLayout(box);
  auto* form = new QFormLayout;
  inputs_ = new QLabel;
  inputs_->setWordWrap(true);
  column->addWidget(inputs_);
  column->addLayout(form);
  np_ = spin(2, 64, 10);
  nw_ = spin(2, 64, 10);
  ne_ = spin(1, 64, 5);
  refine_ = spin(0, 100, model::ModelOptions{}.refine);
  refine_->setObjectName("refine");
  refine_->setToolTip(
      "Levenberg-Marquardt iterations refining each frame's shape against the frame; 0: shape from the moments only, "
      "as the paper");
  form->addRow("Np (path samples)", np_);
  form->addRow("Nw (width samples)", nw_);
  form->addRow("Ne (eigenflames)", ne_);
  form->addRow("Refinement iterations", refine_);
  method_ = new QComboBox;
  for (const auto& n : learning::learnerNames()) method_->addItem(QString::fromStdString(n));
  form->addRow("Method", method_);
  // 0 reads "auto": K chosen among 2, 3 and 4 by the prior's cross-validation, as flamectl learn's --order auto
  // (the default of both: model::LearnRequest::defaultOptions).
  order_ = spin(0, 8, 0);
  order_->setObjectName("order");
  order_->setSpecialValueText("auto");
  order_->setToolTip("Order K of the process; auto: 2, 3 or 4, chosen by the prior's cross-validation");
  particles_ = spin(10, 100000, 200);
  iterations_ = spin(1, 10000, 100);
  form->addRow("Order K", order_);
  form->addRow("Particles", particles_);
  form->addRow("Max iterations", iterations_);
  fitButton_ = new QPushButton("Fit model");
  fitButton_->setObjectName("fit");
  learnButton_ = new QPushButton("Learn dynamics");
  learnButton_->setObjectName("learn");
  learnButton_->setEnabled(false);
  cancelButton_ = new QPushButton("Cancel");
  cancelButton_->setEnabled(false);
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(fitButton_);
  buttons->addWidget(learnButton_);
  buttons->addWidget(cancelButton_);
  form->addRow(buttons);
  progressBar_ = new QProgressBar;
  form->addRow(progressBar_);
  quality_ = new QLabel("Reconstruction quality appears after a fit.");
  quality_->setWordWrap(false);  // a monospace table: wrapping breaks its columns
  quality_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  quality_->setFont(QFont("monospace", 8));
  column->addWidget(quality_);
  realism_ = new QLabel("The realism report appears after learning.");
  realism_->setObjectName("realism");
  realism_->setTextFormat(Qt::RichText);
  realism_->setWordWrap(true);
  realism_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  realism_->setToolTip("flamectl evaluate's goals: synthesized flames against the fitted ones (docs/learning.md)");
  column->addWidget(realism_);

  llChart_ = new QChart;
  llChart_->setTitle("Log-likelihood per iteration");
  llSeries_ = new QLineSeries;
  llSeries_->setName("training");
  heldOutSeries_ = new QLineSeries;
  heldOutSeries_->setName("held-out");
  keptSeries_ = new QScatterSeries;
  keptSeries_->setName("kept iteration");
  keptSeries_->setMarkerSize(10);
  llChart_->addSeries(llSeries_);
  llChart_->addSeries(heldOutSeries_);
  llChart_->addSeries(keptSeries_);
  llAxisX_ = new QValueAxis;
  llAxisX_->setTitleText("iteration");
  llAxisX_->setLabelFormat("%d");
  llAxisY_ = new QValueAxis;
  llAxisY_->setTitleText("training");
  heldOutAxisY_ = new QValueAxis;
  heldOutAxisY_->setTitleText("held-out");
  heldOutAxisY_->setVisible(false);
  llChart_->addAxis(llAxisX_, Qt::AlignBottom);
  llChart_->addAxis(llAxisY_, Qt::AlignLeft);
  llChart_->addAxis(heldOutAxisY_, Qt::AlignRight);
  for (QAbstractSeries* series :
       {static_cast<QAbstractSeries*>(llSeries_), static_cast<QAbstractSeries*>(keptSeries_)}) {
    series->attachAxis(llAxisX_);
    series->attachAxis(llAxisY_);
  }
  heldOutSeries_->attachAxis(llAxisX_);
  heldOutSeries_->attachAxis(heldOutAxisY_);
  llChart_->legend()->setAlignment(Qt::AlignBottom);
  auto* llView = new QChartView(llChart_);
  llView->setRenderHint(QPainter::Antialiasing);
  traceChart_ = new QChart;
  traceChart_->setTitle("Parameter traces");
  auto* traceView = new QChartView(traceChart_);
  traceView->setRenderHint(QPainter::Antialiasing);
  auto* eigenBox = new QGroupBox("Mean and eigenflames");
  eigenRow_ = new QHBoxLayout(eigenBox);
  eigenRow_->addWidget(new QLabel("Fit a model to see them."));
  eigenRow_->addStretch(1);

  auto* right = new QVBoxLayout;
  auto* charts = new QHBoxLayout;
  charts->addWidget(llView);
  charts->addWidget(traceView);
  right->addLayout(charts, 1);
  right->addWidget(eigenBox);
  auto* leftWidget = new QWidget;
  auto* left = new QVBoxLayout(leftWidget);
  left->addWidget(box);
  left->addStretch(1);
  leftWidget->setMaximumWidth(400);
  // Taller than a small window once the quality table and the realism goals are in: it scrolls
  // rather than squeezing its wrapped lines until they are cut off.
  auto* leftScroll = new QScrollArea;
  leftScroll->setObjectName("fitControls");
  leftScroll->setWidget(leftWidget);
  leftScroll->setWidgetResizable(true);
  leftScroll->setFrameShape(QFrame::NoFrame);
  leftScroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  leftScroll->setMaximumWidth(420);
  leftScroll->setMinimumWidth(340);
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(leftScroll);
  layout->addLayout(right, 1);

  poll_ = new QTimer(this);
  poll_->setInterval(100);
  connect(poll_, &QTimer::timeout, this, &FitPage::refreshPlots);
  connect(fitButton_, &QPushButton::clicked, this, &FitPage::fit);
  connect(learnButton_, &QPushButton::clicked, this, &FitPage::learn);
  connect(cancelButton_, &QPushButton::clicked, this, &FitPage::cancel);
  connect(&session_, &StudioSession::changed, this, &FitPage::showInputs);
  // A model belongs to its recording: another recording leaves nothing to learn from here.
  connect(&session_, &StudioSession::recordingChanged, this, [this] {
    if (job_->busy()) return;  // the running job's continuation checks the recording itself
    model_.reset();
    modelPath_.clear();
    learnButton_->setEnabled(false);
    showInputs();
  });
  showInputs();
}

FitPage::~FitPage() = default;

void FitPage::showInputs() {
  const QString model = model_ ? QString::fromStdString(model_->source().recording) : QString();
  inputs_->setText(QString("Recording: %1\nSelection: %2\nDark: %3%4")
                       .arg(session_.recording().isEmpty() ? "—" : session_.recording(),
                            session_.selection().isEmpty() ? "— (whole recording)" : session_.selection(),
                            session_.dark().isEmpty() ? "— (none)" : session_.dark(),
                            model.isEmpty() ? QString() : "\nModel: " + modelPath_ + " (fitted on " + model + ")"));
}

QString FitPage::inputsText() const { return inputs_->text(); }

bool FitPage::busy() const { return job_->busy(); }

void FitPage::cancel() { job_->cancel(); }

void FitPage::setMethod(const QString& name) { method_->setCurrentText(name); }

void FitPage::setIterations(int n) { iterations_->setValue(n); }

std::vector<double> FitPage::logLikelihoods() const {
  std::lock_guard lock(progress_->mutex);
  std::vector<double> out;
  for (const auto& p : progress_->curve) out.push_back(p.training);
  return out;
}

std::vector<model::LearnPoint> FitPage::likelihoodCurve() const {
  std::lock_guard lock(progress_->mutex);
  return progress_->curve;
}

int FitPage::keptIteration() const {
  std::lock_guard lock(progress_->mutex);
  return progress_->kept;
}

int FitPage::chartPoints(const QString& series) const {
  if (series == "training") return llSeries_->count();
  if (series == "held-out") return heldOutSeries_->count();
  if (series == "kept") return keptSeries_->count();
  return -1;
}

QString FitPage::qualityText() const { return qualityText_; }

void FitPage::fit() {
  if (job_->busy()) return;
  const std::string recording = session_.recording().toStdString();
  if (recording.empty()) {
    emit errorOccurred("fit: open, record or replay a recording first (Camera or Curation page)");
    return;
  }
  // The same request flamectl fit builds: the dark goes through its DarkCorrector (hot pixels
  // repaired, camera and geometry checked), the selection's run and ROI apply.
  model::FitRequest request;
  request.input = {recording, session_.selection().toStdString(), session_.dark().toStdString(), {}};
  request.options.np = np_->value();
  request.options.nw = nw_->value();
  request.options.ne = ne_->value();
  request.options.refine = refine_->value();
  request.measureQuality = true;
  request.out = modelPathFor(session_.recording()).toStdString();
  request.overwrite = true;
  if (Status st = request.check(); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return;
  }
  auto session = std::make_shared<const model::FitSession>(request);
  {
    std::lock_guard lock(progress_->mutex);
    progress_->step = {};
    progress_->step.stages = session->stages();
    progress_->curve.clear();
    progress_->kept = 0;
  }
  fitButton_->setEnabled(false);
  learnButton_->setEnabled(false);
  cancelButton_->setEnabled(true);
  poll_->start();
  auto progress = progress_;
  const std::atomic<bool>* cancelFlag = &job_->cancelFlag();
  job_->start([this, session, progress, cancelFlag]() -> std::function<void()> {
    auto result = session->run(
        [progress](const model::StepProgress& p) {
          std::lock_guard lock(progress->mutex);
          progress->step = p;
        },
        cancelFlag);
    if (!result) {
      const std::string e = result.error();
      return [this, e] {
        finishJob();
        emit errorOccurred(QString::fromStdString(e));
      };
    }
    auto m = std::make_shared<model::FlameModel>(std::move(result->model));
    const std::string table = result->quality ? result->quality->table() : std::string();
    const std::string outDir = session->request().out;
    const model::InputSpec input = session->request().input;
    const std::string skipped = result->skippedNote;
    return [this, m, table, outDir, input, skipped] {
      if (QString::fromStdString(m->source().recording) != session_.recording()) {
        finishJob();
        emit message("fitted and saved " + QString::fromStdString(outDir) + " (of a recording no longer chosen)");
        return;
      }
      finishJob();
      model_ = m;
      modelPath_ = QString::fromStdString(outDir);
      fittedInput_ = input;
      realismMissed_ = -1;
      realism_->setText("The realism report appears after learning.");
      qualityText_ = QString::fromStdString(table);
      quality_->setText(qualityText_);
      learnButton_->setEnabled(true);
      showModel();
      showInputs();
      session_.setModel(modelPath_);
      // Frames left out because they were not whole are said, as flamectl fit warns of them.
      emit message("fitted and saved " + modelPath_ +
                   (skipped.empty() ? QString() : " (" + QString::fromStdString(skipped) + ")"));
      emit fitted(modelPath_);
    };
  });
}

void FitPage::showRealism(const std::vector<synthesis::RealismGoal>& goals, const std::string& error) {
  if (!error.empty()) {
    realismMissed_ = -1;
    realism_->setText("<b>Realism report:</b> not made (" + QString::fromStdString(error).toHtmlEscaped() + ")");
    emit errorOccurred("realism report: " + QString::fromStdString(error));
    return;
  }
  realismMissed_ = 0;
  QString html = "<b>Realism goals</b> (synthesized against fitted flames):";
  for (const auto& g : goals) {
    const QString line = QString::fromStdString(g.description).toHtmlEscaped();
    if (g.met) {
      html += "<br><span style='color:#2a7a2a'>&#10003; " + line + "</span>";
    } else {
      ++realismMissed_;
      html += "<br><span style='color:#c0392b'><b>&#10007; missed:</b> " + line + "</span>";
      emit message("warning: realism goal missed: " + QString::fromStdString(g.description));
    }
  }
  if (realismMissed_ > 0)
    html += QString(
                "<br><b style='color:#c0392b'>%1 of %2 goals missed</b>: the synthesized flame does not move like "
                "the input yet (more frames, another method, or docs/learning.md)")
                .arg(realismMissed_)
                .arg(goals.size());
  realism_->setText(html);
}

QString FitPage::realismText() const { return realismMissed_ < 0 ? QString() : realism_->text(); }

QString FitPage::modelPathFor(QString recording) {
  while (recording.endsWith('/')) recording.chop(1);
  if (recording.endsWith(".flrec")) recording.chop(6);
  return recording + ".flmodel";
}

void FitPage::finishJob() {
  poll_->stop();
  refreshPlots();
  fitButton_->setEnabled(true);
  learnButton_->setEnabled(model_ != nullptr);
  cancelButton_->setEnabled(false);
}

void FitPage::learn() {
  if (job_->busy() || !model_) return;
  // As flamectl learn does by default: the last 20 % of the frames are held out, EM keeps the
  // iteration that predicts them best (docs/learning.md), and they are scored.
  model::LearnRequest request;  // its default options: the light target, and the order chosen unless one is given
  request.method = method_->currentText().toStdString();
  if (order_->value() > 0) {
    request.options.order = order_->value();
    request.options.orderChoices.clear();
  }
  request.options.particles = particles_->value();
  request.options.maxIterations = iterations_->value();
  request.holdout = 0.2;
  if (Status st = request.check(); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return;
  }
  {
    std::lock_guard lock(progress_->mutex);
    progress_->step = {};
    progress_->curve.clear();
    progress_->kept = 0;
  }
  fitButton_->setEnabled(false);
  learnButton_->setEnabled(false);
  cancelButton_->setEnabled(true);
  poll_->start();
  auto progress = progress_;
  std::shared_ptr<const model::FlameModel> fitted = model_;
  const std::string outDir = modelPath_.toStdString();
  const std::atomic<bool>* cancelFlag = &job_->cancelFlag();
  const model::InputSpec input = fittedInput_;
  job_->start([this, request, fitted, progress, outDir, cancelFlag, input]() -> std::function<void()> {
    // The worker learns into its own copy: the page keeps showing the fitted model meanwhile.
    auto m = std::make_shared<model::FlameModel>(*fitted);
    const model::LearnSession session(request);
    auto outcome = session.learn(
        *m, outDir,
        [progress](const model::LearnPoint& p) {
          std::lock_guard lock(progress->mutex);
          progress->curve.push_back(p);
        },
        cancelFlag);
    Status saved = outcome ? model::ModelFile::save(*m, outDir, true) : Status(Error{outcome.error()});
    if (!saved) {
      const std::string e = saved.error();
      return [this, e] {
        finishJob();
        emit errorOccurred(QString::fromStdString(e));
      };
    }
    {
      std::lock_guard lock(progress->mutex);
      progress->kept = outcome->result.bestIteration;
    }
    const learning::Prior& prior = outcome->result.prior;
    std::string text = "learned an order-" + std::to_string(outcome->result.process.order()) + " process" +
                       (prior.orders.empty() ? std::string() : std::string(" (K chosen by cross-validation)")) +
                       (prior.targetName == "light" ? " toward the light target" : "") + " in " +
                       std::to_string(outcome->result.iterations) + " iterations";
    if (outcome->heldOutRows > 0 && outcome->result.bestIteration > 0)
      text += " (kept iteration " + std::to_string(outcome->result.bestIteration) +
              ", the best on the last 20 % of frames)";
    text += ", training log-likelihood (series units) " + std::to_string(outcome->result.finalLogLikelihood);
    if (outcome->heldOut) text += ", held-out " + std::to_string(outcome->heldOut->logLikelihood);
    // The realism report flamectl evaluate prints for the same model and frames: whether flames
    // synthesized from the learned process move like the fitted ones.
    // The series its plots draw come with it, for the Preview page (StudioSession::evaluation).
    synthesis::EvaluateJob job;
    job.input = input;
    auto evaluation = std::make_shared<Evaluation>();
    evaluation->model = QString::fromStdString(outDir);
    auto report = synthesis::evaluate(*m, outDir, job, {}, &evaluation->series);
    std::vector<synthesis::RealismGoal> goals;
    if (report) {
      evaluation->report = std::move(*report);
      goals = evaluation->report.goals();
    } else {
      evaluation->error = report.error();
      evaluation->series = {};
    }
    return [this, m, text, goals, evaluation] {
      const bool current = QString::fromStdString(m->source().recording) == session_.recording();
      if (current) model_ = m;
      finishJob();
      emit message(QString::fromStdString(text));
      showRealism(goals, evaluation->error);
      if (current) session_.setEvaluation(evaluation);
      emit learned();
    };
  });
}

void FitPage::refreshPlots() {
  std::lock_guard lock(progress_->mutex);
  const model::StepProgress& step = progress_->step;
  if (step.total > 0 && progress_->curve.empty()) {
    progressBar_->setRange(0, static_cast<int>(step.stages * step.total));
    progressBar_->setValue(static_cast<int>((step.stage - 1) * step.total + step.done));
    progressBar_->setFormat(
        QString("stage %1 of %2: %3 of %4").arg(step.stage).arg(step.stages).arg(step.done).arg(step.total));
  }
  const auto& curve = progress_->curve;
  if (static_cast<std::size_t>(llSeries_->count()) == curve.size() && keptShown_ == progress_->kept) return;
  // Training and (when the learner reports it) held-out log-likelihood per iteration, and the
  // iteration EM kept. The held-out figure is over fewer rows: each curve is drawn on its own
  // axis so that both shapes show.
  QList<QPointF> training, heldOut;
  for (const model::LearnPoint& p : curve) {
    training.append(QPointF(p.iteration, p.training));
    if (p.heldOut) heldOut.append(QPointF(p.iteration, *p.heldOut));
  }
  llSeries_->replace(training);
  heldOutSeries_->replace(heldOut);
  keptSeries_->clear();
  keptShown_ = progress_->kept;
  for (const model::LearnPoint& p : curve)
    if (p.iteration == progress_->kept) keptSeries_->append(p.iteration, p.training);
  auto range = [](const QList<QPointF>& points, QAbstractAxis* axis) {
    if (points.isEmpty() || axis == nullptr) return;
    double lo = points.front().y(), hi = lo;
    for (const QPointF& q : points) {
      lo = std::min(lo, q.y());
      hi = std::max(hi, q.y());
    }
    const double pad = std::max(1e-6, 0.05 * (hi - lo));
    axis->setRange(lo - pad, hi + pad);
  };
  if (!curve.empty()) {
    llAxisX_->setRange(1, std::max<double>(2, static_cast<double>(curve.back().iteration)));
    range(training, llAxisY_);
    range(heldOut, heldOutAxisY_);
  }
  heldOutAxisY_->setVisible(!heldOut.isEmpty());
  progressBar_->setRange(0, iterations_->value());
  progressBar_->setValue(static_cast<int>(curve.size()));
  progressBar_->setFormat(QString("iteration %1").arg(curve.size()));
}

void FitPage::showModel() {
  if (!model_) return;
  // Parameter traces: the height, the first path and width samples, the first eigen-coefficients.
  traceChart_->removeAllSeries();
  for (QAbstractAxis* a : traceChart_->axes()) traceChart_->removeAxis(a);
  const Eigen::MatrixXd& X = model_->params();
  const auto names = model_->paramNames();
  std::vector<int> columns = {0, 1, 1 + model_->options().np};
  for (int e = 0; e < std::min(3, model_->options().ne); ++e)
    columns.push_back(1 + model_->options().np + model_->options().nw + e);
  for (int c : columns) {
    if (c >= X.cols()) continue;
    auto* s = new QLineSeries;
    s->setName(QString::fromStdString(names[static_cast<std::size_t>(c)]));
    // Each trace is standardised so that they share one axis.
    const double mean = X.col(c).mean();
    const double sd = std::sqrt((X.col(c).array() - mean).square().mean());
    for (int t = 0; t < X.rows(); ++t) s->append(t, sd > 0 ? (X(t, c) - mean) / sd : 0.0);
    traceChart_->addSeries(s);
  }
  traceChart_->createDefaultAxes();
  // Thumbnails: the mean, then each eigenflame (blue below zero, red above).
  while (QLayoutItem* item = eigenRow_->takeAt(0)) {
    delete item->widget();
    delete item;
  }
  auto addThumb = [this](const QImage& img, const QString& caption) {
    auto* col = new QWidget;
    auto* v = new QVBoxLayout(col);
    auto* pic = new QLabel;
    pic->setPixmap(QPixmap::fromImage(img.scaled(72, 144, Qt::KeepAspectRatio, Qt::SmoothTransformation)));
    v->addWidget(pic);
    v->addWidget(new QLabel(caption));
    eigenRow_->addWidget(col);
  };
  addThumb(floatToImage(model_->mean()), "mean");
  const auto& eig = model_->eigenflames();
  const auto& explained = model_->explainedVariance();
  for (std::size_t i = 0; i < eig.size(); ++i)
    addThumb(floatToImage(eig[i], 0, 0, true),
             QString("e%1 %2%").arg(i).arg(i < explained.size() ? 100.0 * explained[i] : 0.0, 0, 'f', 1));
  eigenRow_->addStretch(1);
}

void FitPage::saveSettings(QSettings& settings) const {
  settings.setValue("fit/np", np_->value());
  settings.setValue("fit/nw", nw_->value());
  settings.setValue("fit/ne", ne_->value());
  settings.setValue("fit/refine", refine_->value());
  settings.setValue("fit/method", method_->currentText());
  settings.setValue("fit/order-k", order_->value());  // 0: auto ("fit/order" held the old default, 2)
  settings.setValue("fit/particles", particles_->value());
  settings.setValue("fit/iterations", iterations_->value());
}

void FitPage::loadSettings(const QSettings& settings) {
  np_->setValue(settings.value("fit/np", np_->value()).toInt());
  nw_->setValue(settings.value("fit/nw", nw_->value()).toInt());
  ne_->setValue(settings.value("fit/ne", ne_->value()).toInt());
  refine_->setValue(settings.value("fit/refine", refine_->value()).toInt());
  method_->setCurrentText(settings.value("fit/method", method_->currentText()).toString());
  order_->setValue(settings.value("fit/order-k", order_->value()).toInt());
  particles_->setValue(settings.value("fit/particles", particles_->value()).toInt());
  iterations_->setValue(settings.value("fit/iterations", iterations_->value()).toInt());
}

}  // namespace flame::gui
