// The Preview page's realism plots: after the studio's own fit and learn, every tab draws the evaluation the Fit page
// made (as flamectl evaluate --plots), with its points, legends, axis titles and a title that renders.
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <QComboBox>
#include <QElapsedTimer>
#include <QImage>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QTabWidget>
#include <QtCharts/QAreaSeries>
#include <QtCharts/QBarCategoryAxis>
#include <QtCharts/QBarSet>
#include <QtCharts/QChart>
#include <QtCharts/QChartView>
#include <QtCharts/QLegend>
#include <QtCharts/QLegendMarker>
#include <QtCharts/QLineSeries>
#include <QtCharts/QStackedBarSeries>
#include <QtCharts/QValueAxis>

#include "StudioTestSupport.h"
#include "core/synthesis/Plots.h"
#include "gui/CurationPage.h"
#include "gui/FitPage.h"
#include "gui/MainWindow.h"
#include "gui/PreviewPage.h"
#include "gui/RealismView.h"
#include "gui/StudioSession.h"
#include "support/TestSupport.h"

namespace flame::gui {
namespace {

using test::typePath;
using test::widget;

/// How much of a rendered widget is more than its background: the distinct colours (sampled every
/// 3 px) and the fraction of pixels unlike the most common one.
struct Ink {
  std::size_t colours = 0;
  double covered = 0;
};
Ink inkOf(const QImage& image) {
  std::map<QRgb, int> count;
  int samples = 0;
  for (int y = 0; y < image.height(); y += 3)
    for (int x = 0; x < image.width(); x += 3, ++samples) ++count[image.pixel(x, y)];
  int background = 0;
  for (const auto& [colour, n] : count) background = std::max(background, n);
  return {count.size(), samples ? 1.0 - static_cast<double>(background) / samples : 0.0};
}

/// The widget as it renders once what it was last told has been laid out and painted: grabs until
/// two grabs, with the event loop run between them, are the same image.
QImage settledGrab(QWidget* w) {
  QImage last, now;
  EXPECT_TRUE(test::waitFor(
      [&] {
        now = w->grab().toImage();
        const bool same = !last.isNull() && now == last;
        last = now;
        return same;
      },
      10.0));
  return now;
}

/// The text drawn in the strip of a chart view above its plot area (the legends are below the plot):
/// dark pixels and their horizontal extent. With an empty title the strip holds nothing.
struct TitleInk {
  int pixels = 0;
  int left = 0, right = -1;
  int width() const { return right - left + 1; }
};
TitleInk titleInk(QChartView* view) {
  const QImage image = settledGrab(view);
  const QPointF plotTop = view->mapFromScene(view->chart()->mapToScene(view->chart()->plotArea().topLeft()));
  // Above the top tick label, which is centred on the plot's top edge.
  const int bottom = std::min(image.height(), static_cast<int>(plotTop.y()) - 12);
  TitleInk ink;
  ink.left = image.width();
  for (int y = 0; y < bottom; ++y)
    for (int x = 0; x < image.width(); ++x)
      if (qGray(image.pixel(x, y)) < 110) {
        ++ink.pixels;
        ink.left = std::min(ink.left, x);
        ink.right = std::max(ink.right, x);
      }
  return ink;
}

/// The chart's title as rendered: ink above the plot as wide as the title's text (not cut or elided),
/// and none there once the same chart is rendered with an empty title.
void expectTitleRendered(QChartView* view, const char* tab) {
  QChart* chart = view->chart();
  const QString title = chart->title();
  ASSERT_FALSE(title.isEmpty()) << tab;
  const int textWidth = QFontMetrics(chart->titleFont()).horizontalAdvance(title);
  const TitleInk titled = titleInk(view);
  EXPECT_GT(titled.pixels, 40) << tab;
  EXPECT_GE(titled.width(), 0.8 * textWidth)
      << tab << ": title '" << title.toStdString() << "' rendered " << titled.pixels << " dark pixels over "
      << titled.width() << " px; its text is " << textWidth << " px wide";
  EXPECT_LE(titled.width(), 1.2 * textWidth + 4) << tab;
  chart->setTitle(QString());
  const TitleInk untitled = titleInk(view);
  EXPECT_EQ(untitled.pixels, 0) << tab << ": dark pixels above the plot without a title";
  chart->setTitle(title);
}

/// Legend names of a chart, in order.
QStringList legendNames(QChart* chart) {
  QStringList names;
  for (QLegendMarker* m : chart->legend()->markers()) names << m->label();
  return names;
}

QLineSeries* lineSeries(QChart* chart, const QString& name) {
  for (QAbstractSeries* s : chart->series())
    if (s->name() == name) return qobject_cast<QLineSeries*>(s);
  return nullptr;
}

/// Every axis of the chart has a title naming its unit (in parentheses).
void expectAxisTitles(QChart* chart, const char* tab) {
  const auto axes = chart->axes();
  EXPECT_GE(axes.size(), 2) << tab;
  for (QAbstractAxis* a : axes) {
    if (!a->isVisible()) continue;
    EXPECT_FALSE(a->titleText().isEmpty()) << tab;
    if (qobject_cast<QValueAxis*>(a))
      EXPECT_TRUE(a->titleText().contains('(')) << tab << ": " << a->titleText().toStdString();
  }
}

/// Shows the tab: its page renders as more than a background.
void expectTabNotBlank(RealismView& view, RealismView::Tab tab, const char* name) {
  view.tabs()->setCurrentIndex(tab);
  const QImage image = settledGrab(view.tabs()->currentWidget());
  // With FLAME_SCREENSHOTS=DIR (as Screenshots.EveryPage), each tab is kept as DIR/realism_N.png.
  if (const QString dir = qEnvironmentVariable("FLAME_SCREENSHOTS"); !dir.isEmpty())
    EXPECT_TRUE(image.save(QString("%1/realism_%2.png").arg(dir).arg(static_cast<int>(tab))));
  const Ink ink = inkOf(image);
  EXPECT_GE(ink.colours, 20u) << name;
  EXPECT_GE(ink.covered, 0.03) << name;
  std::cout << name << " tab: " << ink.colours << " colours, " << static_cast<int>(100 * ink.covered)
            << " % of it drawn\n";
}

/// The brightest grey level of an image.
int peakOf(const QImage& image) {
  int peak = 0;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) peak = std::max(peak, qGray(image.pixel(x, y)));
  return peak;
}

// The studio's real fit and learn on the committed steady fixture, through the pages' buttons; the
// Preview page then plots the evaluation the Fit page made, and says so while there is none.
TEST(RealismView, EveryTabPlotsTheEvaluationOfTheLearnedModel) {
  const std::string scratch = test::scratchDir();
  const std::string recording = scratch + "/steady.flrec";
  std::filesystem::copy(StudioSession::dataDir().toStdString() + "/steady.flrec", recording,
                        std::filesystem::copy_options::recursive);
  MainWindow w;
  w.resize(1360, 860);
  w.show();
  w.showPage(MainWindow::Preview);
  RealismView& view = w.preview().realism();
  for (int t = 0; t < RealismView::TabCount; ++t) {
    EXPECT_FALSE(view.showsPlot(static_cast<RealismView::Tab>(t))) << t;
    EXPECT_TRUE(view.note(static_cast<RealismView::Tab>(t)).startsWith("Nothing to plot yet: fit a model")) << t;
  }

  // The recording typed on the Curation page, fitted whole on the Fit page.
  ASSERT_EQ(test::fitTypedRecording(w, recording), "");
  FitPage& fit = w.fit();
  const int params = fit.model()->paramCount();
  w.showPage(MainWindow::Preview);
  EXPECT_FALSE(view.showsPlot(RealismView::Spectra));
  EXPECT_TRUE(view.note(RealismView::Spectra).contains("learn the model's dynamics"))
      << view.note(RealismView::Spectra).toStdString();

  // Learning by EM: the Fit page evaluates once and hands the evaluation over through the session.
  fit.setMethod("em-kalman");
  fit.setIterations(12);
  QSignalSpy learned(&fit, &FitPage::learned);
  QSignalSpy evaluated(&w.session(), &StudioSession::evaluationChanged);
  w.showPage(MainWindow::Fit);
  test::StallMeter stall;  // the hand-over included: the charts are drawn when the Preview page shows
  widget<QPushButton>(fit, "learn")->click();
  ASSERT_TRUE(test::waitFor([&] { return learned.count() > 0; }, 600.0)) << w.lastError().toStdString();
  std::cout << "longest event-loop stall while learning: " << stall.describe() << "\n";
  EXPECT_LT(stall.worstMs(), test::kStallBoundMs);
  ASSERT_GE(fit.realismGoalsMissed(), 0) << w.lastError().toStdString();
  {
    // In a 1360x860 window the Fit page's goal lines are laid out whole (its controls scroll),
    // not squeezed below the height their wrapped text needs and cut off.
    auto* goals = fit.findChild<QLabel*>("realism");
    ASSERT_NE(goals, nullptr);
    EXPECT_TRUE(goals->text().contains("Realism goals")) << goals->text().toStdString();
    // Once the layout has taken the label's new text (posted layout requests, on a busy machine
    // more than one turn of the event loop).
    EXPECT_TRUE(test::waitFor([&] { return goals->height() >= goals->heightForWidth(goals->width()); }, 10.0))
        << "the goal lines are cut off: " << goals->height() << " px for " << goals->heightForWidth(goals->width());
  }
  EXPECT_EQ(evaluated.count(), 1);
  const auto evaluation = w.session().evaluation();
  ASSERT_NE(evaluation, nullptr);
  EXPECT_EQ(evaluation->model, w.session().model());
  const synthesis::EvaluationSeries& series = evaluation->series;
  {
    // Showing the page fills the charts (on the GUI thread); the figure is printed, not bounded.
    QElapsedTimer drawing;
    drawing.start();
    w.showPage(MainWindow::Preview);
    std::cout << "filling the realism tabs on showing the Preview page: " << drawing.nsecsElapsed() / 1e6 << " ms\n";
  }
  for (int t = 0; t < RealismView::TabCount; ++t)
    EXPECT_TRUE(view.showsPlot(static_cast<RealismView::Tab>(t)))
        << t << ": " << view.note(static_cast<RealismView::Tab>(t)).toStdString();

  // Spectra: a parameter picker of every parameter; each curve one point per Welch bin above DC.
  QComboBox* picker = view.parameterPicker();
  ASSERT_EQ(picker->count(), params);
  QChart* spectra = view.chart(RealismView::Spectra);
  EXPECT_EQ(legendNames(spectra), (QStringList{"input", "synthesized"}));
  expectAxisTitles(spectra, "spectra");
  for (int p : {0, params / 2, params - 1}) {
    picker->setCurrentIndex(p);
    EXPECT_TRUE(spectra->title().contains(picker->itemText(p))) << spectra->title().toStdString();
    EXPECT_EQ(lineSeries(spectra, "input")->count(), series.welchSegment / 2) << p;
    EXPECT_EQ(lineSeries(spectra, "synthesized")->count(), series.welchSegment / 2) << p;
    // The points are spectra.png's: log10 of the Welch power of that parameter's column.
    const auto curves = synthesis::spectrumCurves(series, p);
    EXPECT_DOUBLE_EQ(lineSeries(spectra, "input")->at(2).y(), curves[0].y[2]);
    EXPECT_DOUBLE_EQ(lineSeries(spectra, "synthesized")->at(2).x(), 3 * series.fps / series.welchSegment);
  }
  expectTabNotBlank(view, RealismView::Spectra, "spectra");
  expectTitleRendered(view.chartView(RealismView::Spectra), "spectra");

  // Std ratio: one bar per parameter, in the inside or the outside set by the goal band, over the band.
  QChart* ratio = view.chart(RealismView::StdRatio);
  QStackedBarSeries* bars = nullptr;
  QAreaSeries* band = nullptr;
  for (QAbstractSeries* s : ratio->series()) {
    if (auto* b = qobject_cast<QStackedBarSeries*>(s)) bars = b;
    if (auto* a = qobject_cast<QAreaSeries*>(s)) band = a;
  }
  ASSERT_NE(bars, nullptr);
  ASSERT_NE(band, nullptr);
  ASSERT_EQ(bars->barSets().size(), 2);
  QBarSet* inside = bars->barSets()[0];
  QBarSet* outside = bars->barSets()[1];
  ASSERT_EQ(inside->count(), params);
  ASSERT_EQ(outside->count(), params);
  int in = 0;
  for (int i = 0; i < params; ++i) {
    const double v = inside->at(i) + outside->at(i);
    const double expected = evaluation->report.params[static_cast<std::size_t>(i)].synthesized.stdev /
                            evaluation->report.params[static_cast<std::size_t>(i)].fitted.stdev;
    EXPECT_NEAR(v, expected, 1e-9 * expected) << i;
    EXPECT_TRUE(inside->at(i) == 0 || outside->at(i) == 0) << i;
    in += inside->at(i) > 0 ? 1 : 0;
  }
  EXPECT_NEAR(static_cast<double>(in) / params, evaluation->report.stdWithinBand, 1e-9);
  EXPECT_DOUBLE_EQ(band->upperSeries()->at(0).y(), synthesis::kStdBandHigh);
  EXPECT_DOUBLE_EQ(band->lowerSeries()->at(0).y(), synthesis::kStdBandLow);
  for (QAbstractAxis* a : ratio->axes(Qt::Horizontal))
    if (auto* cat = qobject_cast<QBarCategoryAxis*>(a)) EXPECT_EQ(cat->count(), params);
  EXPECT_TRUE(legendNames(ratio).join(" ").contains("goal band")) << legendNames(ratio).join(" | ").toStdString();
  expectAxisTitles(ratio, "std ratio");
  expectTabNotBlank(view, RealismView::StdRatio, "std ratio");
  expectTitleRendered(view.chartView(RealismView::StdRatio), "std ratio");

  // Total light: one point per input frame, and as many synthesized frames over the same seconds.
  QChart* light = view.chart(RealismView::TotalLight);
  EXPECT_EQ(legendNames(light), (QStringList{"input", "synthesized"}));
  EXPECT_EQ(lineSeries(light, "input")->count(), 200);  // the fixture's frames, every one evaluated
  EXPECT_EQ(lineSeries(light, "input")->count(), static_cast<int>(series.inputLight.size()));
  EXPECT_EQ(lineSeries(light, "synthesized")->count(), lineSeries(light, "input")->count());
  EXPECT_DOUBLE_EQ(lineSeries(light, "input")->at(199).x(), 199 / series.fps);
  EXPECT_DOUBLE_EQ(lineSeries(light, "input")->at(10).y(), series.inputLight[10]);
  expectAxisTitles(light, "total light");
  expectTabNotBlank(view, RealismView::TotalLight, "total light");
  expectTitleRendered(view.chartView(RealismView::TotalLight), "total light");

  // EM log-likelihood: one point per EM iteration the Fit page plotted, training and held-out.
  QChart* em = view.chart(RealismView::EmLogLikelihood);
  EXPECT_EQ(legendNames(em), (QStringList{"training", "held-out"}));
  const auto curve = fit.likelihoodCurve();
  ASSERT_FALSE(curve.empty());
  EXPECT_EQ(lineSeries(em, "training")->count(), static_cast<int>(curve.size()));
  EXPECT_EQ(lineSeries(em, "held-out")->count(), fit.chartPoints("held-out"));
  EXPECT_GT(lineSeries(em, "held-out")->count(), 0);
  for (int i = 0; i < static_cast<int>(curve.size()); ++i) {
    EXPECT_DOUBLE_EQ(lineSeries(em, "training")->at(i).x(), curve[static_cast<std::size_t>(i)].iteration);
    EXPECT_NEAR(lineSeries(em, "training")->at(i).y(), curve[static_cast<std::size_t>(i)].training,
                1e-9 * std::abs(curve[static_cast<std::size_t>(i)].training));
  }
  EXPECT_TRUE(em->title().contains(QString("kept iteration %1").arg(fit.keptIteration()))) << em->title().toStdString();
  expectAxisTitles(em, "EM");
  expectTabNotBlank(view, RealismView::EmLogLikelihood, "EM log-likelihood");
  expectTitleRendered(view.chartView(RealismView::EmLogLikelihood), "EM log-likelihood");

  // Contact sheet: 8 input and 8 synthesized frames, each with its frame number.
  for (const char* row : {"sheetInput", "sheetSynthesized"})
    for (int i = 0; i < 8; ++i) {
      auto* pic = view.findChild<QLabel*>(QString("%1%2").arg(row).arg(i));
      ASSERT_NE(pic, nullptr) << row << i;
      EXPECT_FALSE(pic->pixmap().isNull()) << row << i;
      EXPECT_GT(peakOf(pic->pixmap().toImage()), 100) << row << i << ": a frame without a flame";
      auto* caption = view.findChild<QLabel*>(QString("%1Caption%2").arg(row).arg(i));
      ASSERT_NE(caption, nullptr) << row << i;
      EXPECT_TRUE(caption->text().startsWith("frame ")) << caption->text().toStdString();
    }
  EXPECT_EQ(view.findChild<QLabel*>("sheetInputCaption7")->text(), "frame 199");
  EXPECT_EQ(view.findChild<QLabel*>("sheetInput8"), nullptr);
  expectTabNotBlank(view, RealismView::ContactSheet, "contact sheet");
  // Both rows in view (no scrolling down to find the synthesized frames).
  for (const char* first : {"sheetInput0", "sheetSynthesized0"}) {
    auto* pic = view.findChild<QLabel*>(first);
    EXPECT_EQ(pic->visibleRegion().boundingRect().height(), pic->height()) << first;
  }

  // Least squares has no EM history: the tab says so; the other plots follow the new evaluation.
  w.showPage(MainWindow::Fit);
  fit.setMethod("least-squares");
  widget<QPushButton>(fit, "learn")->click();
  ASSERT_TRUE(test::waitFor([&] { return learned.count() > 1; }, 600.0)) << w.lastError().toStdString();
  EXPECT_EQ(evaluated.count(), 2);
  ASSERT_NE(w.session().evaluation(), evaluation);
  w.showPage(MainWindow::Preview);
  EXPECT_FALSE(view.showsPlot(RealismView::EmLogLikelihood));
  EXPECT_TRUE(view.note(RealismView::EmLogLikelihood).contains("No EM history"))
      << view.note(RealismView::EmLogLikelihood).toStdString();
  EXPECT_TRUE(view.note(RealismView::EmLogLikelihood).contains("least-squares"));
  EXPECT_TRUE(view.showsPlot(RealismView::StdRatio));
  EXPECT_EQ(inside->count(), params);
  EXPECT_NE(inside->at(0) + outside->at(0),
            evaluation->report.params[0].synthesized.stdev / evaluation->report.params[0].fitted.stdev)
      << "the std ratio still shows the EM model's";

  // Another recording drops the model and its evaluation: nothing to plot again.
  w.showPage(MainWindow::Curation);
  typePath(widget<QLineEdit>(w.curation(), "recording"), scratch + "/other.flrec");
  EXPECT_EQ(w.session().evaluation(), nullptr);
  EXPECT_EQ(evaluated.count(), 3);
  w.showPage(MainWindow::Preview);
  for (int t = 0; t < RealismView::TabCount; ++t)
    EXPECT_TRUE(view.note(static_cast<RealismView::Tab>(t)).startsWith("Nothing to plot yet: fit a model")) << t;
}

// The session keeps one evaluation, of its model: one of another model is refused, a fit (the model
// rewritten) or another recording drops it, and the Preview page's tabs follow each change.
TEST(RealismView, TheSessionsEvaluationBelongsToItsModel) {
  StudioSession session;
  RealismView view(session);
  view.show();
  QSignalSpy changed(&session, &StudioSession::evaluationChanged);
  session.setRecording("/data/a.flrec");
  session.setModel("/data/a.flmodel");
  EXPECT_TRUE(view.note(RealismView::TotalLight).contains("learn the model's dynamics"));
  auto other = std::make_shared<Evaluation>();
  other->model = "/data/b.flmodel";
  session.setEvaluation(other);
  EXPECT_EQ(session.evaluation(), nullptr);
  EXPECT_EQ(changed.count(), 0);
  // A failed report is shown as such, in every tab.
  auto failed = std::make_shared<Evaluation>();
  failed->model = "/data/a.flmodel";
  failed->error = "/data/a.flmodel: too few fitted frames (12) to compare spectra; need 16";
  session.setEvaluation(failed);
  EXPECT_EQ(session.evaluation(), failed);
  EXPECT_EQ(changed.count(), 1);
  for (int t = 0; t < RealismView::TabCount; ++t) {
    EXPECT_FALSE(view.showsPlot(static_cast<RealismView::Tab>(t)));
    EXPECT_TRUE(view.note(static_cast<RealismView::Tab>(t)).contains("too few fitted frames (12)"))
        << view.note(static_cast<RealismView::Tab>(t)).toStdString();
  }
  session.setModel("/data/a.flmodel");  // fitted again
  EXPECT_EQ(session.evaluation(), nullptr);
  EXPECT_EQ(changed.count(), 2);
  EXPECT_TRUE(view.note(RealismView::Spectra).contains("learn the model's dynamics"));
  session.setEvaluation(failed);
  session.setRecording("/data/b.flrec");
  EXPECT_EQ(session.evaluation(), nullptr);
  EXPECT_EQ(changed.count(), 4);
  EXPECT_TRUE(view.note(RealismView::ContactSheet).startsWith("Nothing to plot yet: fit a model"));
}

}  // namespace
}  // namespace flame::gui
