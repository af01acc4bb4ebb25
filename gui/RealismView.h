// RealismView: the realism report's plots on the Preview page — spectra, std ratio, total light and EM
// log-likelihood in Qt Charts, and the contact sheet of input and synthesized frames.
#pragma once

#include <memory>

#include <QString>
#include <QWidget>

class QChart;
class QChartView;
class QComboBox;
class QGridLayout;
class QLabel;
class QStackedWidget;
class QTabWidget;

namespace flame::gui {

class StudioSession;
struct Evaluation;

/// GUI thread. Draws StudioSession::evaluation() — the report and series synthesis::evaluate
/// returned after the last learn, the same data `flamectl evaluate --plots` writes as PNGs
/// (synthesis::spectrumCurves, stdRatios, totalLightCurves, emCurves) — and redraws whenever the
/// session's evaluation or model changes (at once when shown, else when next shown). A tab with nothing to plot (no
/// model, no learned dynamics, a learner without an EM history) says so instead.
class RealismView : public QWidget {
  Q_OBJECT
 public:
  enum Tab { Spectra, StdRatio, TotalLight, EmLogLikelihood, ContactSheet, TabCount };

  explicit RealismView(StudioSession& session, QWidget* parent = nullptr);
  ~RealismView() override;

  QTabWidget* tabs() const { return tabs_; }
  /// The tab's chart (null for the contact sheet).
  QChart* chart(Tab tab) const;
  QChartView* chartView(Tab tab) const;
  /// Whether the tab shows its plot; otherwise it shows note(tab), which says why not.
  bool showsPlot(Tab tab) const;
  QString note(Tab tab) const;
  /// The spectra tab's parameter picker (one item per parameter of the model).
  QComboBox* parameterPicker() const { return picker_; }

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  void refresh();
  void showSpectrum(int parameter);
  void showNote(Tab tab, const QString& text);
  void showPlot(Tab tab);
  void drawStdRatio(const Evaluation& e);
  void drawTotalLight(const Evaluation& e);
  void drawEm(const Evaluation& e);
  void drawContactSheet(const Evaluation& e);

  StudioSession& session_;
  std::shared_ptr<const Evaluation> shown_;  ///< what the tabs draw (null: nothing)
  bool stale_ = true;                        ///< the session changed while the view was hidden
  QTabWidget* tabs_ = nullptr;
  QStackedWidget* stacks_[TabCount] = {};
  QLabel* notes_[TabCount] = {};
  QChartView* views_[TabCount] = {};
  QComboBox* picker_ = nullptr;
  QWidget* sheet_ = nullptr;
  QGridLayout* sheetGrid_ = nullptr;
};

}  // namespace flame::gui
