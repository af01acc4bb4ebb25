// StudioSession: what one page hands to the next — the last recording, dark, selection and model — plus data paths.
#pragma once

#include <QObject>
#include <QString>

namespace flame::gui {

/// GUI thread only. Each page reads what earlier pages produced and announces what it produced.
/// The recording is the one the user last opened, recorded or replayed on any page; curation,
/// fit, learn and preview all work on it. A selection and a model belong to their recording:
/// choosing another recording forgets them (a model of the old one stays on disk), so no page
/// pairs one recording's selection with another recording.
class StudioSession : public QObject {
  Q_OBJECT
 public:
  using QObject::QObject;

  QString recording() const { return recording_; }
  QString dark() const { return dark_; }
  QString selection() const { return selection_; }
  QString model() const { return model_; }
  /// Makes `path` the recording every page works on; another recording than the current one
  /// drops the selection and the model, and emits recordingChanged.
  void setRecording(const QString& path);
  void setDark(const QString& path);
  /// A selection of the current recording.
  void setSelection(const QString& path);
  void setModel(const QString& path);

  /// The bundled data folder (capture::dataDir(): $FLAME_DATA_DIR, the source tree's fixtures/data, or
  /// one found up from the executable); "" when there is none.
  static QString dataDir();
  /// The replay the studio falls back on without a demo camera.
  static QString bundledRecording();

 signals:
  /// Any of the four changed.
  void changed();
  /// The user's recording is another one (the selection and model were dropped).
  void recordingChanged(QString path);

 private:
  QString recording_;
  QString dark_;
  QString selection_;
  QString model_;
};

}  // namespace flame::gui
