// StudioSession: what one page hands to the next — the last recording, dark, selection and model — plus data paths.
#pragma once

#include <QObject>
#include <QString>

namespace flame::gui {

/// GUI thread only. Each page reads what earlier pages produced and announces what it produced.
class StudioSession : public QObject {
  Q_OBJECT
 public:
  using QObject::QObject;

  QString recording() const { return recording_; }
  QString dark() const { return dark_; }
  QString selection() const { return selection_; }
  QString model() const { return model_; }
  void setRecording(const QString& path);
  void setDark(const QString& path);
  void setSelection(const QString& path);
  void setModel(const QString& path);

  /// $FLAME_DATA_DIR, else the source tree's fixtures/data.
  static QString dataDir();
  /// The replay the studio falls back on without a demo camera.
  static QString bundledRecording();

 signals:
  void changed();

 private:
  QString recording_;
  QString dark_;
  QString selection_;
  QString model_;
};

}  // namespace flame::gui
