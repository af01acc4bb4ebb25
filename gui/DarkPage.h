// DarkPage: the dark-frame wizard — cover the lens, capture N frames, check them, save the master dark, use it.
#pragma once

#include <memory>

#include <QWidget>

#include "calibration/MasterDark.h"

class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QRadioButton;
class QSettings;
class QSpinBox;
class QTimer;

namespace flame::gui {

class BackgroundJob;
class CameraPage;
class FrameView;
class StudioSession;

/// GUI thread. Capturing from the camera runs on the camera's SourceController thread
/// (DarkBuilder::fromSource); building from a recording and saving run on a BackgroundJob.
class DarkPage : public QWidget {
  Q_OBJECT
 public:
  DarkPage(StudioSession& session, CameraPage& camera, QWidget* parent = nullptr);
  ~DarkPage() override;

  /// Builds a dark from the camera's open source (true) or from the recording set with setRecording.
  void capture(bool fromCamera);
  void setRecording(const QString& path);
  void setFrames(int frames);
  /// Saves the dark to the path in the page (and uses it for what follows when asked).
  void save(const QString& path, bool use);
  bool busy() const;
  bool hasDark() const { return dark_ != nullptr; }
  const calibration::MasterDark* dark() const { return dark_.get(); }
  QString summaryText() const;

  void saveSettings(QSettings& settings) const;
  void loadSettings(const QSettings& settings);

 signals:
  void errorOccurred(QString message);
  void message(QString text);
  void darkReady();
  void saved(QString path);

 private:
  void showDark(std::shared_ptr<const calibration::MasterDark> dark);

  StudioSession& session_;
  CameraPage& camera_;
  BackgroundJob* job_ = nullptr;
  QRadioButton* fromCamera_ = nullptr;
  QRadioButton* fromFile_ = nullptr;
  QLineEdit* recording_ = nullptr;
  QSpinBox* frames_ = nullptr;
  QPushButton* captureButton_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* summary_ = nullptr;
  FrameView* view_ = nullptr;
  QLineEdit* savePath_ = nullptr;
  QPushButton* saveButton_ = nullptr;
  QTimer* poll_ = nullptr;
  bool cameraBusy_ = false;
  std::shared_ptr<std::atomic<std::size_t>> done_;
  std::shared_ptr<const calibration::MasterDark> dark_;
};

}  // namespace flame::gui
