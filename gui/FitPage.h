// FitPage: fit the flame model to the chosen run and learn its dynamics, with progress, cancel and plots.
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include <QWidget>

#include "core/model/FlameModel.h"
#include "core/model/LearnSession.h"
#include "core/model/ModelInput.h"
#include "core/model/StepProgress.h"
#include "core/synthesis/RealismReport.h"

class QChart;
class QChartView;
class QComboBox;
class QHBoxLayout;
class QLabel;
class QLineSeries;
class QScatterSeries;
class QValueAxis;
class QProgressBar;
class QPushButton;
class QSettings;
class QSpinBox;
class QTimer;

namespace flame::gui {

class BackgroundJob;
class StudioSession;

/// GUI thread. The page builds the same model::FitSession and model::LearnSession requests that
/// flamectl fit and learn build, and runs them on a BackgroundJob; their progress callbacks (on
/// the worker) only store numbers under a mutex, which a GUI timer plots.
class FitPage : public QWidget {
  Q_OBJECT
 public:
  explicit FitPage(StudioSession& session, QWidget* parent = nullptr);
  ~FitPage() override;

  /// Fits the selection's run (or the whole recording without a selection) and saves NAME.flmodel.
  void fit();
  /// Learns the process with the chosen method and stores it in the model folder.
  void learn();
  void cancel();
  bool busy() const;
  const model::FlameModel* model() const { return model_.get(); }
  /// Training log-likelihood per iteration of the last learn.
  std::vector<double> logLikelihoods() const;
  /// The whole curve (training, held-out where reported) and the iteration EM kept (0: none yet).
  std::vector<model::LearnPoint> likelihoodCurve() const;
  int keptIteration() const;
  /// Points drawn in the likelihood chart's "training", "held-out" or "kept" series (-1: no such series).
  int chartPoints(const QString& series) const;
  /// The recording, selection and dark the page works on, as shown.
  QString inputsText() const;
  /// NAME.flmodel beside NAME.flrec.
  static QString modelPathFor(QString recording);
  QString qualityText() const;
  /// After a learn: the realism report's goals (flamectl evaluate's, on the fitted frames), one
  /// line each, met or MISSED; "" before. realismGoalsMissed() is -1 until a report is shown.
  QString realismText() const;
  int realismGoalsMissed() const { return realismMissed_; }
  void setMethod(const QString& name);
  void setIterations(int n);

  void saveSettings(QSettings& settings) const;
  void loadSettings(const QSettings& settings);

 signals:
  void errorOccurred(QString message);
  void message(QString text);
  void fitted(QString path);
  void learned();

 private:
  void refreshPlots();
  void showModel();
  void showInputs();
  /// The end of a fit or learn job, on the GUI thread: buttons back, plots final.
  void finishJob();
  /// The realism report's goals in the panel, and a warning message for each one missed.
  void showRealism(const std::vector<synthesis::RealismGoal>& goals, const std::string& error);

  struct Progress {
    std::mutex mutex;
    model::StepProgress step;              ///< of the running fit
    std::vector<model::LearnPoint> curve;  ///< of the running learn
    int kept = 0;                          ///< the iteration EM kept, once known
  };

  StudioSession& session_;
  BackgroundJob* job_ = nullptr;
  QSpinBox* np_ = nullptr;
  QSpinBox* nw_ = nullptr;
  QSpinBox* ne_ = nullptr;
  QSpinBox* refine_ = nullptr;
  QComboBox* method_ = nullptr;
  QSpinBox* order_ = nullptr;
  QSpinBox* particles_ = nullptr;
  QSpinBox* iterations_ = nullptr;
  QPushButton* fitButton_ = nullptr;
  QPushButton* learnButton_ = nullptr;
  QPushButton* cancelButton_ = nullptr;
  QProgressBar* progressBar_ = nullptr;
  QLabel* inputs_ = nullptr;
  QLabel* quality_ = nullptr;
  QLabel* realism_ = nullptr;
  QChart* llChart_ = nullptr;
  QLineSeries* llSeries_ = nullptr;
  QLineSeries* heldOutSeries_ = nullptr;
  QScatterSeries* keptSeries_ = nullptr;
  QValueAxis* llAxisX_ = nullptr;
  QValueAxis* llAxisY_ = nullptr;
  QValueAxis* heldOutAxisY_ = nullptr;
  int keptShown_ = -1;
  QChart* traceChart_ = nullptr;
  QHBoxLayout* eigenRow_ = nullptr;
  QTimer* poll_ = nullptr;
  std::shared_ptr<Progress> progress_;
  std::shared_ptr<model::FlameModel> model_;
  QString modelPath_;
  QString qualityText_;
  model::InputSpec fittedInput_;  ///< what the shown model was fitted on (the realism report reads it)
  int realismMissed_ = -1;
};

}  // namespace flame::gui
