// StudioSession: the hand-over between the studio's pages.
#include "gui/StudioSession.h"

#include <QDir>

namespace flame::gui {

void StudioSession::setRecording(const QString& path) {
  recording_ = path;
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
  emit changed();
}

QString StudioSession::dataDir() {
  const QByteArray env = qgetenv("FLAME_DATA_DIR");
  if (!env.isEmpty()) return QString::fromLocal8Bit(env);
  return QStringLiteral(FLAME_DATA_DIR);
}

QString StudioSession::bundledRecording() { return QDir(dataDir()).filePath("steady.flrec"); }

}  // namespace flame::gui
