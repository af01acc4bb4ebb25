// StudioSession: what one page hands to the next — the last recording, dark, selection and model — plus data paths.
#pragma once

#include <memory>
#include <string>

#include <QObject>
#include <QString>

#include "core/synthesis/Plots.h"
#include "core/synthesis/RealismReport.h"

namespace flame::gui {

/// The realism evaluation of a learned model: what synthesis::evaluate returned (the report flamectl
/// evaluate prints and the series its --plots draw), or why it failed.
struct Evaluation {
  QString model;      ///< the model folder evaluated
  std::string error;  ///< why there is no report ("" when report and series hold one)
  synthesis::RealismReport report;
  synthesis::EvaluationSeries series;
};

/// GUI thread only. Each page reads what earlier pages produced and announces what it produced.
/// The model's realism evaluation is made once, by the page that learned the model, and shared here.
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
  /// A model (re)written at `path`: the evaluation of the one before is dropped.
  void setModel(const QString& path);
  /// The realism evaluation of the session's model, made once after each learn (the Fit page) and
  /// drawn by the Preview page; null when the model has none yet.
  std::shared_ptr<const Evaluation> evaluation() const { return evaluation_; }
  /// Ignored unless it evaluates the session's model; emits evaluationChanged.
  void setEvaluation(std::shared_ptr<const Evaluation> evaluation);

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
  /// evaluation() is another one (or none): a learn finished, or a fit or another recording dropped it.
  void evaluationChanged();

 private:
  QString recording_;
  QString dark_;
  QString selection_;
  QString model_;
  std::shared_ptr<const Evaluation> evaluation_;

  void dropEvaluation();
};

}  // namespace flame::gui
