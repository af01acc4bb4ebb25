// PreviewPage: the input replayed beside its fitted reconstruction and a synthesized flame, with manipulation,
// export and the realism report's plots.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include <QImage>
#include <QWidget>

#include "core/synthesis/Colormap.h"
#include "core/synthesis/Manipulation.h"
#include "core/synthesis/SynthesisSession.h"

class QComboBox;
class QLabel;
class QProgressBar;
class QSettings;
class QPushButton;
class QSlider;
class QTimer;

namespace flame::synthesis {
class Synthesizer;
}

namespace flame::gui {

class BackgroundJob;
class FrameView;
class RealismView;
class StudioSession;

/// GUI thread for the widgets. While playing, a worker thread reads the model's frames at the
/// recording's rate (model source fps; 40 without one), reconstructs each with
/// model::Reconstructor (as flamectl report does), draws the next synthesized frame from a
/// synthesis::Synthesizer (when the model holds learned dynamics) and leaves the mapped images in
/// a mutex-guarded slot, then posts one queued paint to the GUI thread (no polling). The sliders reach the worker's
/// Synthesizer through its thread-safe setManipulation(); export runs synthesis::synthesize() on a
/// BackgroundJob.
class PreviewPage : public QWidget {
  Q_OBJECT
 public:
  explicit PreviewPage(StudioSession& session, QWidget* parent = nullptr);
  ~PreviewPage() override;

  void play();
  void pause();
  void togglePlay();
  bool playing() const { return playing_; }
  uint64_t framesShown() const { return shown_; }
  uint64_t synthesizedShown() const { return synthShown_; }

  /// The sliders' manipulation (GUI thread); setting it moves the sliders.
  synthesis::Manipulation manipulation() const;
  void setManipulation(const synthesis::Manipulation& m);
  /// "learned" (the colour the model learned from a colour input, when it has one), a name from
  /// synthesis::Colormap::names() or a LUT file; false (and an error) when it fails to load. Until
  /// the user chooses, a model with a learned colour is shown in it and any other in "flame", as
  /// flamectl synth does by default.
  bool setColormap(const QString& nameOrPath);
  QString colormap() const { return colormapSpec_; }
  /// Whether the session's model has a learned colour (the "learned" entry is offered).
  bool modelHasColour() const { return learned_ != nullptr; }
  /// Synthesizes `frames` frames with the current manipulation and colour map into `path` (MP4,
  /// .flrec or PNG folder, chosen by the path); false when it cannot start. exported() follows.
  bool exportTo(const QString& path, uint64_t frames);
  /// Input | fitted reconstruction | synthesized (with the current manipulation and colour map),
  /// one frame per fitted frame, into an MP4 or a PNG folder; exported() follows.
  bool exportSideBySideTo(const QString& path);
  bool exporting() const;
  /// Which model and recording the page works on, as shown above the panels.
  QString sourceText() const;
  /// The realism report's plots (StudioSession::evaluation()), below the panels.
  RealismView& realism() const { return *realism_; }

  /// The sliders and the colour map.
  void saveSettings(QSettings& settings) const;
  void loadSettings(const QSettings& settings);

 signals:
  void errorOccurred(QString message);
  void message(QString text);
  void exported(bool ok, QString path);

 private:
  using ExportWork = std::function<flame::Status(const model::FlameModel&, const std::string& modelDir,
                                                 const synthesis::Progress&, const std::atomic<bool>* cancel)>;
  bool startExport(const QString& path, uint64_t frames, ExportWork work);
  void chooseSideBySideExport();
  void stopWorker();
  void showLatest();
  void manipulationChanged();
  void chooseExport();
  /// The export buttons: cancel a running export, or ask for a path and start one.
  void askAndExport(const QString& title, const QString& filter, const std::function<void(const QString&)>& start);
  void colormapChosen(int index);
  /// The session's model changed: its learned colour is read (model.json alone) and offered.
  void modelChanged();
  /// setColormap() without marking the colour map as the user's choice.
  bool applyColormap(const QString& nameOrPath);

  StudioSession& session_;
  FrameView* input_ = nullptr;
  FrameView* reconstruction_ = nullptr;
  FrameView* synthesized_ = nullptr;
  RealismView* realism_ = nullptr;
  QPushButton* playButton_ = nullptr;
  QLabel* status_ = nullptr;
  QLabel* source_ = nullptr;
  QSlider* windStrength_ = nullptr;
  QSlider* windDirection_ = nullptr;
  QSlider* height_ = nullptr;
  QSlider* width_ = nullptr;
  QSlider* intensity_ = nullptr;
  QSlider* scale_ = nullptr;
  QComboBox* colormapBox_ = nullptr;
  QString colormapSpec_ = "flame";
  bool colormapChosen_ = false;  // by the user (setColormap, the box, the settings): kept across models
  std::shared_ptr<const synthesis::Colormap> learned_;
  QPushButton* exportButton_ = nullptr;
  QPushButton* sideBySideButton_ = nullptr;
  QProgressBar* exportProgress_ = nullptr;
  QTimer* exportTimer_ = nullptr;
  BackgroundJob* exportJob_ = nullptr;
  std::shared_ptr<std::atomic<uint64_t>> exportDone_, exportTotal_;
  uint64_t synthShown_ = 0;
  std::thread worker_;
  std::atomic<bool> stop_{false};
  bool playing_ = false;
  uint64_t shown_ = 0;

  struct Slot {
    std::mutex mutex;
    QImage input, reconstruction, synthesized;
    std::string synthNote;                          // why there is no synthesized flame (no dynamics, …)
    std::shared_ptr<synthesis::Synthesizer> synth;  // while the worker runs
    std::shared_ptr<const synthesis::Colormap> colormap;
    bool absolute = false;  // the colour map is the learned one: absolute intensities, as the exports map them
    synthesis::Manipulation manipulation;
    uint64_t sequence = 0;
    std::atomic<bool> posted{false};  // a paint is queued on the GUI thread
    double psnr = 0.0;
    std::string error;
  };
  std::shared_ptr<Slot> slot_;
  uint64_t lastSequence_ = 0;
};

}  // namespace flame::gui
