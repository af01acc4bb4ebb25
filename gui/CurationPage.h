// CurationPage: analyse a recording, show its verdict timeline, adjust the chosen run, scrub frames, save the
// selection.
#pragma once

#include <memory>

#include <QWidget>

#include "capture/RecordingReader.h"
#include "core/curation/Curator.h"
#include "core/curation/Selection.h"

class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTimer;

namespace flame::gui {

class BackgroundJob;
class FrameView;
class StudioSession;
class TimelineView;

/// GUI thread. curation::Curator runs on a BackgroundJob; scrubbing reads one page of the
/// recording on the GUI thread (a single TIFF page).
class CurationPage : public QWidget {
  Q_OBJECT
 public:
  explicit CurationPage(StudioSession& session, QWidget* parent = nullptr);
  ~CurationPage() override;

  /// Opens `path` for every page (StudioSession::setRecording), as the field and "…" do.
  void setRecording(const QString& path);
  /// The recording the shown analysis is of ("" when there is none).
  QString recording() const;
  void analyze();
  /// Validates a user's run (inside one clean run) and keeps it, or reports why not.
  bool chooseRun(std::size_t first, std::size_t last);
  void scrub(std::size_t index);
  /// Writes the selection (default: next to the recording) and hands it to the next pages.
  bool save(const QString& path = {});
  bool busy() const;
  const curation::Selection* selection() const { return selection_.get(); }
  TimelineView& timeline() { return *timeline_; }
  FrameView& frameView() { return *view_; }
  /// The mask file the last analysis used ("" when the mask left nothing out).
  QString maskPath() const { return maskPath_; }

 signals:
  void errorOccurred(QString message);
  void message(QString text);
  void analyzed();
  void saved(QString path);

 private:
  void showSummary();
  /// Forgets the analysis shown (another recording, or a new analysis starting).
  void dropSelection();
  bool maskHasExclusions() const;
  /// Writes the edited mask next to the recording and names it in `req` (folding a rectangle in).
  Status writeMask(curation::CurateRequest& req);

  StudioSession& session_;
  BackgroundJob* job_ = nullptr;
  QLineEdit* recording_ = nullptr;
  QLineEdit* roi_ = nullptr;
  QPushButton* editMask_ = nullptr;
  QPushButton* clearMask_ = nullptr;
  QString maskPath_;
  QSpinBox* runLength_ = nullptr;
  QPushButton* analyzeButton_ = nullptr;
  QPushButton* saveButton_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* summary_ = nullptr;
  QLabel* frameLabel_ = nullptr;
  TimelineView* timeline_ = nullptr;
  FrameView* view_ = nullptr;
  QTimer* poll_ = nullptr;
  std::shared_ptr<std::atomic<uint64_t>> done_;
  std::shared_ptr<std::atomic<uint64_t>> total_;
  std::unique_ptr<curation::Selection> selection_;
  QString analyzedRecording_;  ///< the recording selection_ is of
  std::unique_ptr<capture::RecordingReader> reader_;
};

}  // namespace flame::gui
