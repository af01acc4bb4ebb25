// FitPage: fit the flame model to the chosen run and learn its dynamics, with progress, cancel and plots.
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include <QWidget>

#include "core/model/FlameModel.h"

class QChart;
class QChartView;
class QComboBox;
class QHBoxLayout;
class QLabel;
class QLineSeries;
class QProgressBar;
class QPushButton;
class QSettings;
class QSpinBox;
class QTimer;

namespace flame::gui {

class BackgroundJob;
class StudioSession;

/// GUI thread. FlameModel::fit and the learners run on a BackgroundJob; their progress callbacks
/// (on the worker) only store numbers under a mutex, which a GUI timer plots.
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
  std::vector<double> logLikelihoods() const;
  QString qualityText() const;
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

  struct Progress {
    std::mutex mutex;
    int pass = 0;
    int passes = 2;  ///< FlameModel::fitPasses of the running fit
    std::size_t done = 0, total = 0;
    std::vector<double> ll;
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
  QChart* llChart_ = nullptr;
  QLineSeries* llSeries_ = nullptr;
  QChart* traceChart_ = nullptr;
  QHBoxLayout* eigenRow_ = nullptr;
  QTimer* poll_ = nullptr;
  std::shared_ptr<Progress> progress_;
  std::shared_ptr<model::FlameModel> model_;
  QString modelPath_;
  QString qualityText_;
};

}  // namespace flame::gui
