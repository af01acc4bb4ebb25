// StudioSession: the hand-over between the studio's pages.
#include "gui/StudioSession.h"

#include <QDir>
#include <QFileInfo>

#include "capture/DataDir.h"

namespace flame::gui {

namespace {

/// The same recording, however the path is spelled (trailing slash, relative).
bool samePath(const QString& a, const QString& b) {
  if (a == b) return true;
  if (a.isEmpty() || b.isEmpty()) return false;
  return QFileInfo(a).absoluteFilePath() == QFileInfo(b).absoluteFilePath() ||
         QDir::cleanPath(QFileInfo(a).absoluteFilePath()) == QDir::cleanPath(QFileInfo(b).absoluteFilePath());
}

}  // namespace

void StudioSession::setRecording(const QString& path) {
  QString p = path.trimmed();
  while (p.size() > 1 && p.endsWith('/')) p.chop(1);
  if (samePath(p, recording_)) return;
  recording_ = p;
  selection_.clear();
  model_.clear();
  dropEvaluation();
  emit recordingChanged(recording_);
  emit changed();
}

void StudioSession::setDark(const QString& path) {
  dark_ = path;
  emit changed();
}

void StudioSession::setSelection(const QString& path) {
  selection_ = path;
  emit changed();
}

void StudioSession::setModel(const QString& path) {
  model_ = path;
  dropEvaluation();
  emit changed();
}

void StudioSession::setEvaluation(std::shared_ptr<const Evaluation> evaluation) {
  if (evaluation && evaluation->model != model_) return;
  evaluation_ = std::move(evaluation);
  emit evaluationChanged();
}

void StudioSession::dropEvaluation() {
  if (!evaluation_) return;
  evaluation_.reset();
  emit evaluationChanged();
}

QString StudioSession::dataDir() { return QString::fromStdString(capture::dataDir()); }

QString StudioSession::bundledRecording() { return QDir(dataDir()).filePath("steady.flrec"); }

}  // namespace flame::gui
