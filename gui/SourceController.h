// SourceController: owns the open CaptureSource on its own control thread — open, live view, controls, record, darks.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <QObject>
#include <QString>
#include <QThread>

#include "calibration/DarkBuilder.h"
#include "capture/Acquisition.h"
#include "capture/AutoExposureConsumer.h"
#include "capture/CaptureSource.h"
#include "capture/RecordingSession.h"
#include "capture/TakeSession.h"
#include "capture/TriggerLedger.h"

class QTimer;

namespace flame::gui {

/// Values to apply to the source; unset fields are left as they are.
struct ControlValues {
  std::optional<double> exposureUs;
  std::optional<double> gainDb;
  std::optional<double> frameRate;
  std::optional<capture::Roi> roi;
  std::string pixelFormat;
  std::optional<capture::PixelFactor> binning;  ///< set before the ROI (which is in binned pixels)
  std::optional<capture::PixelFactor> decimation;
};

/// What the GUI shows of the source, copied under a mutex (snapshot()).
struct SourceSnapshot {
  bool open = false;
  bool live = false;
  bool recording = false;
  capture::SourceInfo info;
  capture::SourceCapabilities caps;
  capture::SourceStats stats;
  double fps = 0.0;               ///< measured over the last half second
  capture::RecordSummary record;  ///< progress of the running (or last) recording
  /// Repeated takes (requestRecord with takes > 1): the take running or last run (1-based), of how
  /// many, and the files of the takes written so far.
  uint64_t take = 0, takes = 0;
  std::vector<std::string> takeOuts;
  /// Software triggers sent with requestSoftwareTrigger() since the live view last started, against
  /// the frames the camera produced (a trigger with no frame within 1 s is missed).
  capture::TriggerCounts triggers;
  std::vector<capture::DeviceDescription> devices;
  std::vector<std::string> deviceNotes;
  bool autoExposure = false;                       ///< the auto exposure runs on the live stream
  capture::AutoExposureReport autoExposureReport;  ///< what it did (valid while autoExposure)
};

/// The open source's feature tree as last read on the control thread (CaptureSource::features()).
struct FeatureTree {
  std::vector<capture::Feature> features;
  std::string error;        ///< why there are none: no source, or one without features (a replay); "" when read
  uint64_t generation = 0;  ///< counts the reads
};

/// Threading (the CaptureSource contract): every call into the source is made on this object's
/// control thread, which it starts itself; the request*() functions may be called from any thread
/// and queue the work there. Frames go from the source's thread straight into the borrowed
/// `preview` (a LatestFrameConsumer: one mutex-guarded slot) — the GUI never waits for the camera.
/// Signals are emitted on the control thread; connect them with queued connections (the default
/// across threads) to reach the GUI thread.
class SourceController : public QObject {
  Q_OBJECT
 public:
  explicit SourceController(capture::LatestFrameConsumer& preview);
  ~SourceController() override;

  SourceSnapshot snapshot() const;
  /// Called on the control thread before a source (and its FramePool) goes away; must leave no
  /// reference to its frames in the preview (PreviewWorker::drain). Set once, before use.
  void setDrain(std::function<void()> drain) { drain_ = std::move(drain); }

  void requestDevices();
  /// Opens `uri` (closing what was open) and, when `live` and the open succeeded, starts live view.
  void requestOpen(const QString& uri, bool live = false);
  void requestLive(bool on);
  void requestControls(const ControlValues& values);
  /// Sets what starts a frame (CaptureSource::setTrigger) with the live view paused, then resumes
  /// it; the trigger counts start again. A refusal comes as failed(); infoChanged() follows.
  void requestTrigger(const capture::TriggerSettings& trigger);
  /// Sends one software trigger to the live source and counts it in SourceSnapshot::triggers; the
  /// frame it asks for reaches the preview like any other. Refused (failed()) when not live.
  void requestSoftwareTrigger();
  /// Records from the open source without closing it (capture::record(source, acquisition, …)):
  /// while live, the recorder joins the live view's acquisition and leaves it at the end, so the
  /// preview keeps every frame and the source stays live; otherwise the source streams for the
  /// recording only, into the preview as well. Controls in `settings` that differ from the
  /// source's are applied first (pausing the live view for as long as that takes). With no source
  /// open, settings.source is opened first.
  /// With `takes` more than one: capture::recordTakes, take k into NAME-00k.flrec, the interval
  /// apart start to start; cancelRecord() closes the take running and starts no other.
  void requestRecord(const capture::RecordSettings& settings, const capture::TakeSettings& takes = {});
  /// Stops a running recording early (any thread).
  void cancelRecord() { cancel_ = true; }
  /// Stops live view, takes `frames` complete frames from the open source into a master dark.
  void requestDark(std::size_t frames, const calibration::DarkBuilderOptions& options);
  /// The dark from the last requestDark() (valid after darkFinished(true, …)).
  std::shared_ptr<const calibration::MasterDark> lastDark() const;
  /// The feature tree, read after every open (emptied when none is open or the open failed),
  /// after the controls are applied and after every requestSetFeature (any thread).
  FeatureTree featureTree() const;
  /// Sets one feature through CaptureSource::setFeature (checked, written, read back): a value
  /// is written with the live view paused (geometry and pixel format apply only while the
  /// source is stopped), a command runs on the streaming source (a software trigger). Answers
  /// with featureSet(), then reads the tree again (ranges follow other features) and emits
  /// featuresChanged(). While a recording runs, the request waits for its end.
  void requestSetFeature(const QString& name, const QString& value);
  /// Runs the flame auto exposure (capture::AutoExposureConsumer, the controller flamectl record
  /// --auto-exposure runs) on the live stream while `on`, putting the flame's peak at `target` of
  /// full scale; it pauses with the live view and resumes with it, and holds still while a recording
  /// runs (the control thread records). Its state is in snapshot(), announced by autoExposureChanged().
  /// `dark`: a .fldark whose hot pixels it ignores ("" for none); one that cannot be read or is not
  /// the frames' size is refused (failed(), naming it) and the auto exposure stays off.
  void requestAutoExposure(bool on, double target = 0.85, const QString& dark = {});

 signals:
  void devicesListed();
  void opened(QString uri);
  void liveChanged(bool live);
  void statsChanged();
  void recordProgress();
  void recordFinished(bool ok, QString message);
  void darkFinished(bool ok, QString message);
  /// A one-line error naming the device or option (open failed, setting refused, camera lost).
  void failed(QString message);
  /// featureTree() was read again.
  void featuresChanged();
  /// The answer to requestSetFeature(name, …): ok with the value read back, or the one-line refusal
  /// naming the source and the feature (read-only, out of range, not an entry, the camera's error).
  void featureSet(QString name, bool ok, QString valueOrError);
  /// The source's info() and capabilities() in snapshot() changed without a reopen (a feature set).
  void infoChanged();
  /// The auto exposure was turned on or off, changed the setting or its state (snapshot()).
  void autoExposureChanged();

 private:
  void post(std::function<void()> work);
  void doOpen(const std::string& uri);
  void doLive(bool on);
  void doClose();
  void sampleStats();
  void setLive(bool live);
  void doRecord(capture::RecordSettings settings, capture::TakeSettings takes);
  void readFeatures();
  void startAutoExposure();
  void stopAutoExposure();
  void applyAutoExposure();

  capture::LatestFrameConsumer& preview_;
  std::function<void()> drain_;
  QThread thread_;
  QTimer* statsTimer_ = nullptr;  // lives on the control thread
  // Control-thread state.
  std::unique_ptr<capture::CaptureSource> source_;
  std::unique_ptr<capture::Acquisition> acquisition_;
  std::string uri_;
  uint64_t lastReceived_ = 0;
  int64_t lastSampleNs_ = 0;
  std::atomic<bool> cancel_{false};
  std::atomic<bool> endedBySource_{false};
  capture::TriggerLedger ledger_;  // the live view's software triggers
  std::unique_ptr<capture::AutoExposureConsumer> autoExposure_;
  bool autoExposureWanted_ = false;
  double autoExposureTarget_ = 0.85;
  std::string autoExposureDark_;
  // Shared with the GUI thread.
  mutable std::mutex mutex_;
  SourceSnapshot snap_;
  std::shared_ptr<const calibration::MasterDark> dark_;
  FeatureTree features_;
};

}  // namespace flame::gui
