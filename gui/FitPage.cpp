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
#include <QSettings>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>
#include <QtCharts/QChart>
#include <QtCharts/QChartView>
#include <QtCharts/QLineSeries>
#include <QtCharts/QValueAxis>
#include <nlohmann/json.hpp>

#include "calibration/DarkFile.h"
#include "capture/RecordingReader.h"
#include "core/curation/Selection.h"
#include "core/learning/Learner.h"
#include "core/model/ModelFile.h"
#include "core/model/Quality.h"
#include "core/model/SequenceFrameStream.h"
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
  auto* form = new QFormLayout(box);
  inputs_ = new QLabel;
  inputs_->setWordWrap(true);
  form->addRow(inputs_);
  np_ = spin(2, 64, 10);
  nw_ = spin(2, 64, 10);
  ne_ = spin(1, 64, 5);
  refine_ = spin(0, 100, model::ModelOptions{}.refine);
  refine_->setObjectName("refine");
  refine_->setToolTip("Levenberg-Marquardt iterations refining each frame's shape against the frame; 0: shape from the moments only, as the paper");
  form->addRow("Np (path samples)", np_);
  form->addRow("Nw (width samples)", nw_);
  form->addRow("Ne (eigenflames)", ne_);
  form->addRow("Refinement iterations", refine_);
  method_ = new QComboBox;
  for (const auto& n : learning::learnerNames()) method_->addItem(QString::fromStdString(n));
  form->addRow("Method", method_);
  order_ = spin(1, 8, 2);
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
  form->addRow(quality_);

  llChart_ = new QChart;
  llChart_->setTitle("Log-likelihood per iteration (standardised series)");
  llChart_->legend()->hide();
  llSeries_ = new QLineSeries;
  llChart_->addSeries(llSeries_);
  llChart_->createDefaultAxes();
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
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(leftWidget);
  layout->addLayout(right, 1);

  poll_ = new QTimer(this);
  poll_->setInterval(100);
  connect(poll_, &QTimer::timeout, this, &FitPage::refreshPlots);
  connect(fitButton_, &QPushButton::clicked, this, &FitPage::fit);
  connect(learnButton_, &QPushButton::clicked, this, &FitPage::learn);
  connect(cancelButton_, &QPushButton::clicked, this, &FitPage::cancel);
  auto showInputs = [this] {
    inputs_->setText(QString("Recording: %1\nSelection: %2\nDark: %3")
                         .arg(session_.recording().isEmpty() ? "—" : session_.recording(),
                              session_.selection().isEmpty() ? "— (whole recording)" : session_.selection(),
                              session_.dark().isEmpty() ? "— (none)" : session_.dark()));
  };
  connect(&session_, &StudioSession::changed, this, showInputs);
  showInputs();
}

FitPage::~FitPage() = default;

bool FitPage::busy() const { return job_->busy(); }

void FitPage::cancel() { job_->cancel(); }

void FitPage::setMethod(const QString& name) { method_->setCurrentText(name); }

void FitPage::setIterations(int n) { iterations_->setValue(n); }

std::vector<double> FitPage::logLikelihoods() const {
  std::lock_guard lock(progress_->mutex);
  return progress_->ll;
}

QString FitPage::qualityText() const { return qualityText_; }

void FitPage::fit() {
  if (job_->busy()) return;
  const std::string recording = session_.recording().toStdString();
  const std::string selectionPath = session_.selection().toStdString();
  const std::string darkPath = session_.dark().toStdString();
  if (recording.empty()) {
    emit errorOccurred("fit: record or choose a recording first (Camera or Curation page)");
    return;
  }
  model::ModelOptions options;
  options.np = np_->value();
  options.nw = nw_->value();
  options.ne = ne_->value();
  options.refine = refine_->value();
  if (Status st = options.check(); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return;
  }
  QString out = session_.recording();
  while (out.endsWith('/')) out.chop(1);
  if (out.endsWith(".flrec")) out.chop(6);
  out += ".flmodel";
  modelPath_ = out;
  {
    std::lock_guard lock(progress_->mutex);
    progress_->pass = 0;
    progress_->passes = model::FlameModel::fitPasses(options);
    progress_->done = progress_->total = 0;
    progress_->ll.clear();
  }
  fitButton_->setEnabled(false);
  learnButton_->setEnabled(false);
  poll_->start();
  auto progress = progress_;
  const std::string outDir = out.toStdString();
  job_->start([this, recording, selectionPath, darkPath, options, progress, outDir]() -> std::function<void()> {
    auto failWith = [this](std::string e) -> std::function<void()> {
      return [this, e] {
        poll_->stop();
        fitButton_->setEnabled(true);
        emit errorOccurred(QString::fromStdString(e));
      };
    };
    auto reader = capture::RecordingReader::open(recording);
    if (!reader) return failWith(reader.error());
    std::size_t first = 0, last = (*reader)->size() ? (*reader)->size() - 1 : 0;
    capture::Roi roi;
    if (!selectionPath.empty()) {
      auto sel = curation::Selection::load(selectionPath);
      if (!sel) return failWith(sel.error());
      if (Status st = sel->checkMatches(**reader); !st) return failWith(st.error());
      first = sel->selected.first;
      last = sel->selected.last;
      if (!sel->roi.empty()) {
        auto r = capture::parseRoi(sel->roi, selectionPath + ": roi");
        if (!r) return failWith(r.error());
        roi = *r;
      }
    }
    cv::Mat darkLevel;
    if (!darkPath.empty()) {
      auto dark = calibration::loadDark(darkPath);
      if (!dark) return failWith(dark.error());
      darkLevel = dark->level;
    }
    model::FrameConditioner conditioner(roi, darkLevel);
    std::unique_ptr<capture::FrameSequence> seq = std::move(*reader);
    auto stream = model::SequenceFrameStream::create(std::move(seq), first, last);
    if (!stream) return failWith(stream.error());
    auto result = model::FlameModel::fit(**stream, options, conditioner, [progress](int pass, std::size_t d, std::size_t t) {
      std::lock_guard lock(progress->mutex);
      progress->pass = pass;
      progress->done = d;
      progress->total = t;
    });
    if (!result) return failWith(result.error());
    auto m = std::make_shared<model::FlameModel>(std::move(*result));
    m->source().recording = recording;
    m->source().selection = selectionPath;
    m->source().firstIndex = first;
    m->source().lastIndex = last;
    m->source().dark = darkPath;
    m->source().roi = roi;
    // Reconstruction quality over the fitted frames: render each frame's fitted x, compare.
    model::QualitySummary summary;
    capture::Frame raw;
    cv::Mat conditioned;
    cv::Mat rendered(m->height(), m->width(), CV_32FC1);  // render() fills a preallocated image
    for (std::size_t i = 0; i < (*stream)->size(); ++i) {
      if (!(*stream)->read(i, raw).ok()) continue;
      if (!conditioner.apply(raw, conditioned).ok()) continue;
      m->render(m->params().row(static_cast<Eigen::Index>(i)).transpose(), rendered);
      summary.add(model::measureQuality(conditioned, rendered, m->bitDepth()), i);
    }
    summary.finish();
    Status saved = model::ModelFile::save(*m, outDir, true);
    const std::string table = summary.table();
    return [this, m, saved, table, outDir] {
      poll_->stop();
      fitButton_->setEnabled(true);
      model_ = m;
      qualityText_ = QString::fromStdString(table);
      quality_->setText(qualityText_);
      learnButton_->setEnabled(true);
      showModel();
      if (!saved) {
        emit errorOccurred(QString::fromStdString(saved.error()));
        return;
      }
      session_.setModel(QString::fromStdString(outDir));
      emit message("fitted and saved " + QString::fromStdString(outDir));
      emit fitted(QString::fromStdString(outDir));
    };
  });
}

void FitPage::learn() {
  if (job_->busy() || !model_) return;
  auto learner = learning::makeLearner(method_->currentText().toStdString());
  if (!learner) {
    emit errorOccurred(QString::fromStdString(learner.error()));
    return;
  }
  learning::LearnOptions options;
  options.order = order_->value();
  options.particles = particles_->value();
  options.maxIterations = iterations_->value();
  if (Status st = options.check(); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return;
  }
  {
    std::lock_guard lock(progress_->mutex);
    progress_->ll.clear();
  }
  fitButton_->setEnabled(false);
  learnButton_->setEnabled(false);
  cancelButton_->setEnabled(true);
  poll_->start();
  auto progress = progress_;
  auto m = model_;
  std::shared_ptr<learning::Learner> shared(std::move(*learner));
  const std::string outDir = modelPath_.toStdString();
  const std::atomic<bool>* cancelFlag = &job_->cancelFlag();
  job_->start([this, m, shared, options, progress, outDir, cancelFlag]() mutable -> std::function<void()> {
    options.cancel = cancelFlag;
    options.progress = [progress](const learning::Iteration& it) {
      std::lock_guard lock(progress->mutex);
      progress->ll.push_back(it.logLikelihood);
    };
    // As flamectl learn does by default: the last 20 % of the frames are held out, and EM keeps
    // the iteration that predicts them best (docs/learning.md).
    const Eigen::MatrixXd& all = m->params();
    const auto total = all.rows();
    const auto held = static_cast<Eigen::Index>(std::lround(0.2 * static_cast<double>(total)));
    Eigen::MatrixXd train = all, validation;
    if (held >= options.order + 1) {
      train = all.topRows(total - held);
      validation = all.bottomRows(held);
      options.validation = &validation;
    }
    auto result = shared->learn(train, options, m->paramNames());
    Status saved;
    if (result) {
      m->dynamics() = nlohmann::json::parse(result->process.toJson());
      saved = model::ModelFile::save(*m, outDir, true);
    }
    const bool ok = result.ok();
    const std::string text =
        ok ? "learned in " + std::to_string(result->iterations) + " iterations" +
                 (options.validation != nullptr && result->bestIteration > 0
                      ? " (kept iteration " + std::to_string(result->bestIteration) + ", the best on the last 20 % of frames)"
                      : std::string()) +
                 ", training log-likelihood (series units) " + std::to_string(result->finalLogLikelihood)
           : result.error();
    return [this, ok, saved, text] {
      poll_->stop();
      refreshPlots();
      fitButton_->setEnabled(true);
      learnButton_->setEnabled(true);
      cancelButton_->setEnabled(false);
      if (!ok) {
        emit errorOccurred(QString::fromStdString(text));
        return;
      }
      if (!saved) emit errorOccurred(QString::fromStdString(saved.error()));
      emit message(QString::fromStdString(text));
      emit learned();
    };
  });
}

void FitPage::refreshPlots() {
  std::lock_guard lock(progress_->mutex);
  if (progress_->total > 0) {
    progressBar_->setRange(0, static_cast<int>(progress_->passes * progress_->total));
    progressBar_->setValue(static_cast<int>((progress_->pass - 1) * progress_->total + progress_->done));
    progressBar_->setFormat(QString("pass %1 of %2: %3 of %4")
                                .arg(progress_->pass)
                                .arg(progress_->passes)
                                .arg(progress_->done)
                                .arg(progress_->total));
  }
  const auto& ll = progress_->ll;
  if (static_cast<std::size_t>(llSeries_->count()) == ll.size()) return;
  QList<QPointF> points;
  double lo = 0, hi = 0;
  for (std::size_t i = 0; i < ll.size(); ++i) {
    points.append(QPointF(static_cast<double>(i + 1), ll[i]));
    lo = i == 0 ? ll[i] : std::min(lo, ll[i]);
    hi = i == 0 ? ll[i] : std::max(hi, ll[i]);
  }
  llSeries_->replace(points);
  if (!ll.empty()) {
    llChart_->axes(Qt::Horizontal).first()->setRange(1, std::max<double>(2, static_cast<double>(ll.size())));
    const double pad = std::max(1e-6, 0.05 * (hi - lo));
    llChart_->axes(Qt::Vertical).first()->setRange(lo - pad, hi + pad);
  }
  progressBar_->setRange(0, iterations_->value());
  progressBar_->setValue(static_cast<int>(ll.size()));
  progressBar_->setFormat(QString("iteration %1").arg(ll.size()));
}

void FitPage::showModel() {
  if (!model_) return;
  // Parameter traces: the height, the first path and width samples, the first eigen-coefficients.
  traceChart_->removeAllSeries();
  for (QAbstractAxis* a : traceChart_->axes()) traceChart_->removeAxis(a);
  const Eigen::MatrixXd& X = model_->params();
  const auto names = model_->paramNames();
  std::vector<int> columns = {0, 1, 1 + model_->options().np};
  for (int e = 0; e < std::min(3, model_->options().ne); ++e) columns.push_back(1 + model_->options().np + model_->options().nw + e);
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
    addThumb(floatToImage(eig[i], 0, 0, true), QString("e%1 %2%").arg(i).arg(i < explained.size() ? 100.0 * explained[i] : 0.0, 0, 'f', 1));
  eigenRow_->addStretch(1);
}

void FitPage::saveSettings(QSettings& settings) const {
  settings.setValue("fit/np", np_->value());
  settings.setValue("fit/nw", nw_->value());
  settings.setValue("fit/ne", ne_->value());
  settings.setValue("fit/refine", refine_->value());
  settings.setValue("fit/method", method_->currentText());
  settings.setValue("fit/order", order_->value());
  settings.setValue("fit/particles", particles_->value());
  settings.setValue("fit/iterations", iterations_->value());
}

void FitPage::loadSettings(const QSettings& settings) {
  np_->setValue(settings.value("fit/np", np_->value()).toInt());
  nw_->setValue(settings.value("fit/nw", nw_->value()).toInt());
  ne_->setValue(settings.value("fit/ne", ne_->value()).toInt());
  refine_->setValue(settings.value("fit/refine", refine_->value()).toInt());
  method_->setCurrentText(settings.value("fit/method", method_->currentText()).toString());
  order_->setValue(settings.value("fit/order", order_->value()).toInt());
  particles_->setValue(settings.value("fit/particles", particles_->value()).toInt());
  iterations_->setValue(settings.value("fit/iterations", iterations_->value()).toInt());
}

}  // namespace flame::gui
