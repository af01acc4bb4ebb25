// CameraPage: device picker, camera controls, live view with display range and histogram, feature browser, counters,
// recording.
#pragma once

#include <memory>

#include <QElapsedTimer>
#include <QStringList>
#include <QWidget>

#include "capture/Acquisition.h"
#include "gui/PreviewWorker.h"
#include "gui/SourceController.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSettings;
class QSpinBox;

namespace flame::gui {

class FeatureBrowser;
class FrameView;
class HistogramView;
class StudioSession;

/// GUI thread. The source lives on a SourceController's thread and the 12→8-bit mapping on a
/// PreviewWorker's; this page only sends requests, paints what the worker mapped and reads the
/// controller's snapshot.
class CameraPage : public QWidget {
  Q_OBJECT
 public:
  explicit CameraPage(StudioSession& session, QWidget* parent = nullptr);
  ~CameraPage() override;

  /// fake:demo when the device list offers it, else a replay of the bundled recording.
  void openDefaultSource();
  /// Opens a source by URI (replay:PATH, fake:NAME, aravis:ID, …) and starts the live view.
  void openSource(const QString& uri);
  void setLive(bool on);
  void toggleLive();
  /// Records `frames` (0: until stopRecording) as FOLDER/NAME.flrec.
  void startRecording();
  void stopRecording();
  void toggleRecording();
  /// Saves the newest raw frame as a 16-bit PNG in the recordings folder; returns its path or "".
  QString snapshot();

  void setRecordFolder(const QString& folder);
  void setRecordName(const QString& name);
  void setRecordFrames(int frames);
  /// Repeated takes: `takes` recordings NAME-001.flrec … (1: one recording, NAME.flrec), started
  /// `intervalS` apart start to start; Stop ends the take running and starts no other.
  void setRecordTakes(int takes, double intervalS = 0.0);

  SourceController& controller() { return *controller_; }
  PreviewWorker& preview() { return *preview_; }
  FrameView& view() { return *view_; }
  /// The open camera's features (filled from the controller's featureTree()), edited live.
  FeatureBrowser& features() { return *features_; }
  bool isLive() const { return live_; }
  bool isRecording() const { return recording_; }
  QString currentUri() const { return uri_; }
  /// The path of the last recording that finished (of repeated takes: the last take written).
  QString lastRecording() const { return lastRecording_; }
  /// The takes the last run of repeated takes wrote, in order.
  QStringList lastTakes() const { return lastTakes_; }
  uint64_t framesShown() const { return shown_; }

  void saveSettings(QSettings& settings) const;
  void loadSettings(const QSettings& settings);

 signals:
  void errorOccurred(QString message);
  void message(QString text);
  void recordingFinished(bool ok, QString path);
  void sourceOpened(QString uri);

 private:
  void buildUi();
  void onDevicesListed();
  void onOpened(const QString& uri);
  void showSource(const QString& uri);
  void onFeatures();
  void onFrameReady();
  void onStats();
  void onRecordProgress();
  void onRecordFinished(bool ok, const QString& message);
  void applyControls();
  void updateRange();
  void chooseReplay();
  /// The trigger the Trigger and Activation boxes say, sent to the controller.
  void applyTrigger();
  void updateButtons();
  void onAutoExposure();

  StudioSession& session_;
  capture::LatestFrameConsumer consumer_;
  std::unique_ptr<SourceController> controller_;
  std::unique_ptr<PreviewWorker> preview_;

  QComboBox* devices_ = nullptr;
  QPushButton* replayButton_ = nullptr;
  QPushButton* liveButton_ = nullptr;
  QLabel* sourceLabel_ = nullptr;
  QDoubleSpinBox* exposure_ = nullptr;
  QDoubleSpinBox* gain_ = nullptr;
  QDoubleSpinBox* frameRate_ = nullptr;
  QSpinBox* roi_[4] = {};
  QComboBox* pixelFormat_ = nullptr;
  QComboBox* binning_ = nullptr;  // "HxV" entries within the camera's range; disabled without the feature
  QComboBox* decimation_ = nullptr;
  QPushButton* applyButton_ = nullptr;
  QComboBox* triggerMode_ = nullptr;
  QComboBox* triggerActivation_ = nullptr;
  QDoubleSpinBox* triggerRate_ = nullptr;
  QPushButton* softwareTrigger_ = nullptr;
  QCheckBox* autoExposure_ = nullptr;
  QSpinBox* autoExposureTarget_ = nullptr;  ///< percent of full scale the flame's peak is put at
  QLabel* autoExposureStatus_ = nullptr;
  bool triggerRateFollowsCamera_ = true;  ///< Record rate = the camera's frame rate until the user sets one
  QCheckBox* autoStretch_ = nullptr;
  QSpinBox* low_ = nullptr;
  QSpinBox* high_ = nullptr;
  QCheckBox* markSaturated_ = nullptr;
  HistogramView* histogram_ = nullptr;
  FrameView* view_ = nullptr;
  FeatureBrowser* features_ = nullptr;
  QLabel* counters_ = nullptr;
  QLineEdit* folder_ = nullptr;
  QLineEdit* name_ = nullptr;
  QSpinBox* frames_ = nullptr;
  QSpinBox* takes_ = nullptr;
  QDoubleSpinBox* interval_ = nullptr;
  QCheckBox* keepIncomplete_ = nullptr;
  QPushButton* recordButton_ = nullptr;
  QPushButton* snapshotButton_ = nullptr;
  QLabel* recordStatus_ = nullptr;

  QString uri_;
  QString pendingDefault_;  // when set, the device list decides the default source
  bool wantDefault_ = false;
  bool live_ = false;
  bool recording_ = false;
  capture::TriggerSettings trigger_;  // the source's, as last shown
  QString recordingPath_;
  QString lastRecording_;
  QStringList lastTakes_;
  uint64_t shown_ = 0;
  QElapsedTimer recordClock_;
};

}  // namespace flame::gui
