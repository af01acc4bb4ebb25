// RealismView: Qt Charts of synthesis::EvaluationSeries and RealismReport, one tab per plot of flamectl evaluate
// --plots.
#include "gui/RealismView.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <QComboBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QImage>
#include <QLabel>
#include <QPixmap>
#include <QScrollArea>
#include <QStackedWidget>
#include <QTabWidget>
#include <QVBoxLayout>
#include <QtCharts/QAreaSeries>
#include <QtCharts/QBarCategoryAxis>
#include <QtCharts/QBarSet>
#include <QtCharts/QChart>
#include <QtCharts/QChartView>
#include <QtCharts/QLegend>
#include <QtCharts/QLineSeries>
#include <QtCharts/QStackedBarSeries>
#include <QtCharts/QValueAxis>

#include "core/synthesis/Plots.h"
#include "gui/StudioSession.h"

namespace flame::gui {

namespace {

// The PNGs' colours: input blue, synthesized orange; a std ratio outside the band red.
const QColor kInput(31, 119, 180), kSynth(255, 127, 14), kOutside(214, 40, 40), kBand(200, 235, 200);

QLineSeries* line(const QString& name, const QColor& colour) {
  auto* s = new QLineSeries;
  s->setName(name);
  QPen pen(colour);
  pen.setWidthF(2.0);
  s->setPen(pen);
  return s;
}

QValueAxis* valueAxis(const QString& title) {
  auto* a = new QValueAxis;
  a->setTitleText(title);
  return a;
}

/// A chart with its legend under the plot (so that the strip above the plot holds the title only).
QChart* newChart() {
  auto* c = new QChart;
  c->legend()->setAlignment(Qt::AlignBottom);
  c->legend()->setVisible(true);
  // The plot gets the room: the area is a tab below the panels, not a page of its own.
  c->setMargins(QMargins(4, 2, 4, 2));
  c->setBackgroundRoundness(0);
  return c;
}

QList<QPointF> points(const synthesis::PlotCurve& c) {
  QList<QPointF> out;
  out.reserve(static_cast<qsizetype>(c.x.size()));
  for (std::size_t i = 0; i < std::min(c.x.size(), c.y.size()); ++i) out.append(QPointF(c.x[i], c.y[i]));
  return out;
}

/// Sets `axis` to the y range of the curves, padded by 5 % (a flat curve gets a small range around it).
void fitY(QValueAxis* axis, std::initializer_list<const synthesis::PlotCurve*> curves) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* c : curves)
    for (double v : c->y) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!std::isfinite(lo)) lo = 0, hi = 1;
  const double pad = hi > lo ? 0.05 * (hi - lo) : std::max(1e-9, 0.05 * std::abs(lo));
  axis->setRange(lo - pad, hi + pad);
  axis->applyNiceNumbers();
}

QValueAxis* axisOf(QChart* chart, Qt::Orientation orientation, Qt::Alignment alignment) {
  for (QAbstractAxis* a : chart->axes(orientation))
    if (a->alignment() == alignment) return qobject_cast<QValueAxis*>(a);
  return nullptr;
}

}  // namespace

RealismView::RealismView(StudioSession& session, QWidget* parent) : QWidget(parent), session_(session) {
  tabs_ = new QTabWidget;
  tabs_->setObjectName("realismTabs");
  const char* names[TabCount] = {"Spectra", "Std ratio", "Total light", "EM log-likelihood", "Contact sheet"};
  const char* objects[TabCount] = {"spectraChart", "stdRatioChart", "totalLightChart", "emChart", "contactSheet"};
  for (int t = 0; t < TabCount; ++t) {
    stacks_[t] = new QStackedWidget;
    notes_[t] = new QLabel;
    notes_[t]->setObjectName(QString(objects[t]) + "Note");
    notes_[t]->setWordWrap(true);
    notes_[t]->setAlignment(Qt::AlignCenter);
    notes_[t]->setMargin(12);
    stacks_[t]->addWidget(notes_[t]);
    if (t != ContactSheet) {
      views_[t] = new QChartView(newChart());
      views_[t]->setObjectName(objects[t]);
      views_[t]->setRenderHint(QPainter::Antialiasing);
      views_[t]->setMinimumHeight(300);
    }
    tabs_->addTab(stacks_[t], names[t]);
  }

  // Spectra: a parameter picker over one chart, log10 power against Hz, input and synthesized.
  {
    QChart* c = views_[Spectra]->chart();
    QLineSeries* in = line("input", kInput);
    QLineSeries* syn = line("synthesized", kSynth);
    c->addSeries(in);
    c->addSeries(syn);
    QValueAxis* x = valueAxis("frequency (Hz)");
    QValueAxis* y = valueAxis("log10 power (units²/Hz)");
    c->addAxis(x, Qt::AlignBottom);
    c->addAxis(y, Qt::AlignLeft);
    for (QLineSeries* s : {in, syn}) {
      s->attachAxis(x);
      s->attachAxis(y);
    }
    picker_ = new QComboBox;
    picker_->setObjectName("spectrumParameter");
    picker_->setToolTip("The parameter whose power spectra are shown");
    auto* box = new QWidget;
    auto* v = new QVBoxLayout(box);
    v->setContentsMargins(0, 0, 0, 0);
    auto* row = new QHBoxLayout;
    row->addWidget(new QLabel("Parameter"));
    row->addWidget(picker_);
    row->addStretch(1);
    v->addLayout(row);
    v->addWidget(views_[Spectra], 1);
    stacks_[Spectra]->addWidget(box);
    connect(picker_, &QComboBox::currentIndexChanged, this, &RealismView::showSpectrum);
  }

  // Std ratio: one bar per parameter, blue inside the goal band and red outside, over the band.
  {
    QChart* c = views_[StdRatio]->chart();
    auto* upper = new QLineSeries;
    auto* lower = new QLineSeries;
    auto* band = new QAreaSeries(upper, lower);
    band->setName(QString("goal band %1–%2").arg(synthesis::kStdBandLow).arg(synthesis::kStdBandHigh));
    band->setColor(kBand);
    band->setBorderColor(kBand.darker(120));
    c->addSeries(band);
    // QAreaSeries leaves its lines to the caller (and starts as their child): they go with it.
    if (band->parent() == upper) band->setParent(c);
    upper->setParent(band);
    lower->setParent(band);
    auto* bars = new QStackedBarSeries;
    auto* inside = new QBarSet("synthesized / input std, inside the band");
    inside->setColor(kInput);
    auto* outside = new QBarSet("outside the band");
    outside->setColor(kOutside);
    bars->append(inside);
    bars->append(outside);
    bars->setBarWidth(0.7);
    c->addSeries(bars);
    auto* x = new QBarCategoryAxis;
    x->setTitleText("parameter");
    x->setLabelsAngle(-90);
    QFont small = x->labelsFont();
    small.setPointSizeF(small.pointSizeF() * 0.8);
    x->setLabelsFont(small);
    QValueAxis* y = valueAxis("std ratio (no unit)");
    c->addAxis(x, Qt::AlignBottom);
    c->addAxis(y, Qt::AlignLeft);
    for (QAbstractSeries* s : {static_cast<QAbstractSeries*>(band), static_cast<QAbstractSeries*>(bars)}) {
      s->attachAxis(x);
      s->attachAxis(y);
    }
    stacks_[StdRatio]->addWidget(views_[StdRatio]);
  }

  // Total light: the sum of every frame against seconds, input and synthesized.
  {
    QChart* c = views_[TotalLight]->chart();
    QLineSeries* in = line("input", kInput);
    QLineSeries* syn = line("synthesized", kSynth);
    c->addSeries(in);
    c->addSeries(syn);
    QValueAxis* x = valueAxis("time (s)");
    QValueAxis* y = valueAxis("total light (sum, DN)");
    y->setLabelFormat("%.3g");
    c->addAxis(x, Qt::AlignBottom);
    c->addAxis(y, Qt::AlignLeft);
    for (QLineSeries* s : {in, syn}) {
      s->attachAxis(x);
      s->attachAxis(y);
    }
    stacks_[TotalLight]->addWidget(views_[TotalLight]);
  }

  // EM log-likelihood: training on the left axis, held-out (fewer rows, a smaller total) on the right.
  {
    QChart* c = views_[EmLogLikelihood]->chart();
    QLineSeries* training = line("training", kInput);
    QLineSeries* heldOut = line("held-out", kSynth);
    training->setPointsVisible(true);
    heldOut->setPointsVisible(true);
    c->addSeries(training);
    c->addSeries(heldOut);
    QValueAxis* x = valueAxis("EM iteration (number)");
    x->setLabelFormat("%d");
    // Ticks on whole iterations, from the first.
    x->setTickType(QValueAxis::TicksDynamic);
    x->setTickAnchor(1);
    QValueAxis* y = valueAxis("training log-likelihood (nats)");
    QValueAxis* y2 = valueAxis("held-out log-likelihood (nats)");
    c->addAxis(x, Qt::AlignBottom);
    c->addAxis(y, Qt::AlignLeft);
    c->addAxis(y2, Qt::AlignRight);
    training->attachAxis(x);
    training->attachAxis(y);
    heldOut->attachAxis(x);
    heldOut->attachAxis(y2);
    stacks_[EmLogLikelihood]->addWidget(views_[EmLogLikelihood]);
  }

  // Contact sheet: the 8 input and 8 synthesized frames evaluate keeps, with their frame numbers.
  {
    sheet_ = new QWidget;
    sheet_->setObjectName("contactSheet");
    sheetGrid_ = new QGridLayout(sheet_);
    sheetGrid_->setSpacing(4);
    auto* scroll = new QScrollArea;
    scroll->setWidget(sheet_);
    scroll->setWidgetResizable(true);
    stacks_[ContactSheet]->addWidget(scroll);
  }

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(tabs_);
  connect(&session_, &StudioSession::evaluationChanged, this, &RealismView::refresh);
  connect(&session_, &StudioSession::changed, this, &RealismView::refresh);
  refresh();
}

RealismView::~RealismView() = default;

QChart* RealismView::chart(Tab tab) const { return views_[tab] ? views_[tab]->chart() : nullptr; }

QChartView* RealismView::chartView(Tab tab) const { return views_[tab]; }

bool RealismView::showsPlot(Tab tab) const { return stacks_[tab]->currentIndex() == 1; }

QString RealismView::note(Tab tab) const { return showsPlot(tab) ? QString() : notes_[tab]->text(); }

void RealismView::showNote(Tab tab, const QString& text) {
  notes_[tab]->setText(text);
  stacks_[tab]->setCurrentIndex(0);
}

void RealismView::showPlot(Tab tab) { stacks_[tab]->setCurrentIndex(1); }

void RealismView::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  if (stale_) refresh();
}

void RealismView::refresh() {
  // Drawn when seen: a learn ends on the Fit page, and charts hidden there need not be laid out now.
  stale_ = !isVisible();
  if (stale_) return;
  std::shared_ptr<const Evaluation> e = session_.evaluation();
  if (e && e == shown_) return;
  shown_ = e;
  QString why;
  if (session_.model().isEmpty())
    why = "Nothing to plot yet: fit a model and learn its dynamics on the Fit & learn page.";
  else if (!e)
    why =
        "Nothing to plot yet: learn the model's dynamics on the Fit & learn page; the realism report is made "
        "after each learn.";
  else if (!e->error.empty())
    why = "No realism report for this model: " + QString::fromStdString(e->error);
  if (!why.isEmpty()) {
    for (int t = 0; t < TabCount; ++t) showNote(static_cast<Tab>(t), why);
    return;
  }
  // The spectra follow the picker: the same parameter stays chosen when a model of the same kind comes.
  const QString chosen = picker_->currentText();
  {
    const QSignalBlocker block(picker_);
    picker_->clear();
    for (const std::string& n : e->series.names) picker_->addItem(QString::fromStdString(n));
    const int keep = picker_->findText(chosen);
    picker_->setCurrentIndex(keep >= 0 ? keep : 0);
  }
  showSpectrum(picker_->currentIndex());
  drawStdRatio(*e);
  drawTotalLight(*e);
  drawEm(*e);
  drawContactSheet(*e);
}

void RealismView::showSpectrum(int parameter) {
  if (!shown_ || shown_->series.names.empty() || parameter < 0) return;
  const synthesis::EvaluationSeries& s = shown_->series;
  const auto curves = synthesis::spectrumCurves(s, parameter);
  QChart* c = views_[Spectra]->chart();
  const auto series = c->series();
  static_cast<QLineSeries*>(series[0])->replace(points(curves[0]));
  static_cast<QLineSeries*>(series[1])->replace(points(curves[1]));
  axisOf(c, Qt::Horizontal, Qt::AlignBottom)->setRange(0, s.fps / 2);
  fitY(axisOf(c, Qt::Vertical, Qt::AlignLeft), {&curves[0], &curves[1]});
  c->setTitle(QString("Power spectra of %1: input and synthesized").arg(picker_->itemText(parameter)));
  showPlot(Spectra);
}

void RealismView::drawStdRatio(const Evaluation& e) {
  const std::vector<double> ratios = synthesis::stdRatios(e.report);
  QChart* c = views_[StdRatio]->chart();
  QAreaSeries* band = nullptr;
  QStackedBarSeries* bars = nullptr;
  for (QAbstractSeries* s : c->series()) {
    if (auto* a = qobject_cast<QAreaSeries*>(s)) band = a;
    if (auto* b = qobject_cast<QStackedBarSeries*>(s)) bars = b;
  }
  QBarSet* inside = bars->barSets()[0];
  QBarSet* outside = bars->barSets()[1];
  QStringList categories;
  QList<qreal> in, out;
  double top = 1.5;
  for (std::size_t i = 0; i < ratios.size(); ++i) {
    const double v = ratios[i];
    const bool within = v >= synthesis::kStdBandLow && v <= synthesis::kStdBandHigh;
    in.append(within ? v : 0.0);
    out.append(within ? 0.0 : v);
    top = std::max(top, v * 1.05);
    categories << (i < e.report.params.size() ? QString::fromStdString(e.report.params[i].name) : QString::number(i));
  }
  // Whole lists at once: each single append has the chart rebuild its bars.
  inside->remove(0, inside->count());
  outside->remove(0, outside->count());
  inside->append(in);
  outside->append(out);
  QBarCategoryAxis* x = nullptr;
  for (QAbstractAxis* a : c->axes(Qt::Horizontal))
    if (auto* cat = qobject_cast<QBarCategoryAxis*>(a)) x = cat;
  x->clear();
  x->append(categories);
  const double right = static_cast<double>(ratios.size()) - 0.5;
  band->upperSeries()->replace({QPointF(-0.5, synthesis::kStdBandHigh), QPointF(right, synthesis::kStdBandHigh)});
  band->lowerSeries()->replace({QPointF(-0.5, synthesis::kStdBandLow), QPointF(right, synthesis::kStdBandLow)});
  // Ticks every quarter (the band's edges fall near them), every half above 2.
  QValueAxis* y = axisOf(c, Qt::Vertical, Qt::AlignLeft);
  const double step = top <= 2 ? 0.25 : 0.5;
  y->setRange(0, std::ceil(top / step) * step);
  y->setTickType(QValueAxis::TicksDynamic);
  y->setTickAnchor(0);
  y->setTickInterval(step);
  c->setTitle(QString("Std ratio per parameter: %1 % inside %2–%3 (goal 90 %)")
                  .arg(100 * e.report.stdWithinBand, 0, 'f', 0)
                  .arg(synthesis::kStdBandLow)
                  .arg(synthesis::kStdBandHigh));
  showPlot(StdRatio);
}

void RealismView::drawTotalLight(const Evaluation& e) {
  const auto curves = synthesis::totalLightCurves(e.series);
  QChart* c = views_[TotalLight]->chart();
  const auto series = c->series();
  static_cast<QLineSeries*>(series[0])->replace(points(curves[0]));
  static_cast<QLineSeries*>(series[1])->replace(points(curves[1]));
  const double end = curves[0].x.size() > 1 ? curves[0].x.back() : 1.0;
  QValueAxis* x = axisOf(c, Qt::Horizontal, Qt::AlignBottom);
  x->setRange(0, end);
  x->applyNiceNumbers();
  fitY(axisOf(c, Qt::Vertical, Qt::AlignLeft), {&curves[0], &curves[1]});
  c->setTitle(QString("Total light: flicker %1 Hz input, %2 Hz synthesized")
                  .arg(e.report.flickerHzInput, 0, 'f', 2)
                  .arg(e.report.flickerHzSynthesized, 0, 'f', 2));
  showPlot(TotalLight);
}

void RealismView::drawEm(const Evaluation& e) {
  const synthesis::EvaluationSeries& s = e.series;
  if (!synthesis::hasEmHistory(s)) {
    showNote(EmLogLikelihood,
             QString("No EM history to plot: this model's process was learned by %1, which reports one "
                     "log-likelihood, not one per EM iteration. Learn with em-kalman or em-condensation to see "
                     "the curve.")
                 .arg(s.method.empty() ? QString("a method that is not EM") : QString::fromStdString(s.method)));
    return;
  }
  const auto curves = synthesis::emCurves(s);
  QChart* c = views_[EmLogLikelihood]->chart();
  const auto series = c->series();
  static_cast<QLineSeries*>(series[0])->replace(points(curves[0]));
  static_cast<QLineSeries*>(series[1])->replace(points(curves[1]));
  const double last = curves[0].x.empty() ? 2.0 : std::max(2.0, curves[0].x.back());
  QValueAxis* x = axisOf(c, Qt::Horizontal, Qt::AlignBottom);
  x->setRange(1, last);
  x->setTickInterval(std::max(1.0, std::ceil((last - 1) / 8)));
  fitY(axisOf(c, Qt::Vertical, Qt::AlignLeft), {&curves[0]});
  QValueAxis* right = axisOf(c, Qt::Vertical, Qt::AlignRight);
  fitY(right, {&curves[1]});
  right->setVisible(!curves[1].y.empty());
  QString title = QString("EM log-likelihood (%1").arg(QString::fromStdString(s.method));
  if (s.keptIteration > 0) title += QString(", kept iteration %1").arg(s.keptIteration);
  if (curves[1].y.empty()) title += ", no held-out rows";
  c->setTitle(title + ")");
  showPlot(EmLogLikelihood);
}

void RealismView::drawContactSheet(const Evaluation& e) {
  while (QLayoutItem* item = sheetGrid_->takeAt(0)) {
    delete item->widget();
    delete item;
  }
  const synthesis::EvaluationSeries& s = e.series;
  const std::vector<cv::Mat>* rows[2] = {&s.inputFrames, &s.synthesizedFrames};
  const std::vector<uint64_t>* ids[2] = {&s.inputFrameIds, &s.synthesizedFrameIds};
  const char* names[2] = {"input", "synthesized"};
  const char* prefix[2] = {"sheetInput", "sheetSynthesized"};
  for (int r = 0; r < 2; ++r) {
    auto* name = new QLabel(names[r]);
    name->setObjectName(QString(prefix[r]) + "Row");
    sheetGrid_->addWidget(name, 2 * r + 1, 0);
    for (std::size_t i = 0; i < rows[r]->size(); ++i) {
      const cv::Mat& rgb = (*rows[r])[i];
      const QImage img =
          QImage(rgb.data, rgb.cols, rgb.rows, static_cast<qsizetype>(rgb.step), QImage::Format_RGB888).copy();
      auto* caption = new QLabel(i < ids[r]->size() ? QString("frame %1").arg((*ids[r])[i]) : QString());
      caption->setObjectName(QString("%1Caption%2").arg(prefix[r]).arg(i));
      auto* pic = new QLabel;
      pic->setObjectName(QString("%1%2").arg(prefix[r]).arg(i));
      pic->setPixmap(QPixmap::fromImage(img.scaled(90, 90, Qt::KeepAspectRatio, Qt::SmoothTransformation)));
      const int column = static_cast<int>(i) + 1;
      sheetGrid_->addWidget(caption, 2 * r, column);
      sheetGrid_->addWidget(pic, 2 * r + 1, column);
    }
  }
  sheetGrid_->setRowStretch(4, 1);
  sheetGrid_->setColumnStretch(static_cast<int>(std::max(s.inputFrames.size(), s.synthesizedFrames.size())) + 1, 1);
  if (s.inputFrames.empty() && s.synthesizedFrames.empty())
    showNote(ContactSheet, "No frames were kept for the contact sheet.");
  else
    showPlot(ContactSheet);
}

}  // namespace flame::gui
