// CurationPage: the studio's view of curation::Curator — verdict timeline, chosen run, scrubbing, selection file.
#include "gui/CurationPage.h"

#include <atomic>

#include <QFileDialog>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSaveFile>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>

#include "capture/Roi.h"
#include "core/curation/Curator.h"
#include "gui/BackgroundJob.h"
#include "gui/DisplayMapper.h"
#include "gui/FrameView.h"
#include "gui/StudioSession.h"
#include "gui/TimelineView.h"

namespace flame::gui {

CurationPage::CurationPage(StudioSession& session, QWidget* parent) : QWidget(parent), session_(session) {
  job_ = new BackgroundJob(this);
  done_ = std::make_shared<std::atomic<uint64_t>>(0);
  total_ = std::make_shared<std::atomic<uint64_t>>(0);

  auto* box = new QGroupBox("Recording");
  auto* form = new QFormLayout(box);
  recording_ = new QLineEdit;
  recording_->setObjectName("recording");
  recording_->setPlaceholderText("NAME.flrec (the last recording is filled in)");
  recording_->setToolTip(
      "The recording every page works on: the one opened here, recorded or replayed on the Camera page");
  auto* browse = new QPushButton("…");
  browse->setMaximumWidth(32);
  auto* row = new QHBoxLayout;
  row->addWidget(recording_, 1);
  row->addWidget(browse);
  form->addRow("Recording", row);
  roi_ = new QLineEdit;
  roi_->setPlaceholderText("x,y,w,h (empty: whole frame)");
  form->addRow("Analysed region", roi_);
  editMask_ = new QPushButton("Edit mask");
  editMask_->setCheckable(true);
  editMask_->setToolTip(
      "On the frame: left-drag leaves pixels out of the analysis (a wick holder, a reflection), "
      "right-drag puts them back, Shift-drag draws the analysed rectangle; middle-drag pans");
  clearMask_ = new QPushButton("Clear mask");
  auto* maskRow = new QHBoxLayout;
  maskRow->addWidget(editMask_);
  maskRow->addWidget(clearMask_);
  form->addRow("Region editor", maskRow);
  runLength_ = new QSpinBox;
  runLength_->setRange(0, 100000);
  runLength_->setValue(100);
  runLength_->setSpecialValueText("whole best run");
  form->addRow("Run length", runLength_);
  analyzeButton_ = new QPushButton("Analyse");
  analyzeButton_->setObjectName("analyze");
  saveButton_ = new QPushButton("Save selection");
  saveButton_->setObjectName("saveSelection");
  saveButton_->setEnabled(false);
  progress_ = new QProgressBar;
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(analyzeButton_);
  buttons->addWidget(saveButton_);
  buttons->addWidget(progress_, 1);
  form->addRow(buttons);
  summary_ = new QLabel;
  summary_->setWordWrap(true);
  auto* legend = new QLabel(
      "<span style='color:#3cb45a'>■</span> accepted  <span style='color:#f0961e'>■</span> multiple plumes  "
      "<span style='color:#787878'>■</span> no flame  <span style='color:#dc3232'>■</span> saturated  "
      "<span style='color:#9650c8'>■</span> incomplete  <span style='color:#c8c83c'>■</span> cut off  "
      "<b>|</b> gap  <span style='color:#5a8cdc'>▬</span> clean runs  <span style='color:#ffd200'>▭</span> chosen run "
      "(drag its ends)");
  legend->setWordWrap(true);

  timeline_ = new TimelineView;
  view_ = new FrameView;
  view_->setPlaceholder("Scrub the timeline to see a frame with its flame outlined.");
  frameLabel_ = new QLabel;

  auto* left = new QVBoxLayout;
  left->addWidget(box);
  left->addWidget(summary_);
  left->addWidget(frameLabel_);
  left->addStretch(1);
  auto* leftWidget = new QWidget;
  leftWidget->setLayout(left);
  leftWidget->setMaximumWidth(440);
  auto* top = new QHBoxLayout;
  top->addWidget(leftWidget);
  top->addWidget(view_, 1);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(top, 1);
  layout->addWidget(legend);
  layout->addWidget(timeline_);

  poll_ = new QTimer(this);
  poll_->setInterval(100);
  connect(poll_, &QTimer::timeout, this, [this] {
    progress_->setRange(0, static_cast<int>(std::max<uint64_t>(1, total_->load())));
    progress_->setValue(static_cast<int>(done_->load()));
  });
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, "Recording to curate (NAME.flrec)", recording_->text());
    if (!dir.isEmpty()) setRecording(dir);
  });
  connect(analyzeButton_, &QPushButton::clicked, this, &CurationPage::analyze);
  connect(editMask_, &QPushButton::toggled, view_, &FrameView::setMaskEditing);
  connect(clearMask_, &QPushButton::clicked, this, [this] {
    view_->clearMask();
    roi_->clear();
  });
  connect(view_, &FrameView::roiDrawn, this, [this](QRect r) {
    roi_->setText(QString("%1,%2,%3,%4").arg(r.x()).arg(r.y()).arg(r.width()).arg(r.height()));
  });
  connect(saveButton_, &QPushButton::clicked, this, [this] { save(); });
  connect(timeline_, &TimelineView::scrubbed, this, &CurationPage::scrub);
  connect(timeline_, &TimelineView::runEdited, this, [this](std::size_t f, std::size_t l) { chooseRun(f, l); });
  // Typing or pasting a path and pressing Enter (or leaving the field) opens it for every page.
  connect(recording_, &QLineEdit::editingFinished, this, [this] {
    if (!recording_->text().trimmed().isEmpty()) session_.setRecording(recording_->text().trimmed());
  });
  connect(&session_, &StudioSession::recordingChanged, this, [this](const QString& path) {
    if (recording_->text().trimmed() != path) recording_->setText(path);
    dropSelection();
  });
  if (!session_.recording().isEmpty()) recording_->setText(session_.recording());
}

CurationPage::~CurationPage() = default;

bool CurationPage::busy() const { return job_->busy(); }

void CurationPage::setRecording(const QString& path) {
  recording_->setText(path);
  session_.setRecording(path);
}

QString CurationPage::recording() const { return analyzedRecording_; }

void CurationPage::dropSelection() {
  selection_.reset();
  reader_.reset();
  analyzedRecording_.clear();
  timeline_->setSelection(nullptr);
  saveButton_->setEnabled(false);
  summary_->clear();
  frameLabel_->clear();
}

void CurationPage::analyze() {
  if (job_->busy()) return;
  const QString recording = recording_->text().trimmed();
  if (!recording.isEmpty()) session_.setRecording(recording);
  // Whatever this analysis gives, the previous one is gone: Save never writes a selection of
  // another recording (or of settings since changed) under this recording's name.
  dropSelection();
  curation::CurateRequest req;
  req.recording = recording.isEmpty() ? std::string() : session_.recording().toStdString();
  req.dark = session_.dark().toStdString();
  req.roi = roi_->text().trimmed().toStdString();
  req.options.runLength = runLength_->value();
  if (Status st = writeMask(req); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return;
  }
  if (req.recording.empty()) {
    emit errorOccurred("curation: choose a recording first (record one on the Camera page)");
    return;
  }
  if (Status st = req.check(); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return;
  }
  analyzeButton_->setEnabled(false);
  done_->store(0);
  total_->store(0);
  poll_->start();
  auto done = done_, total = total_;
  job_->start([this, req, done, total]() -> std::function<void()> {
    auto sel = curation::Curator::analyze(req, [done, total](uint64_t d, uint64_t t) {
      done->store(d);
      total->store(t);
    });
    if (!sel)
      return [this, e = sel.error()] {
        poll_->stop();
        analyzeButton_->setEnabled(true);
        emit errorOccurred(QString::fromStdString(e));
      };
    auto selection = std::make_shared<curation::Selection>(std::move(*sel));
    Status chosen = curation::Curator::select(*selection, req);
    auto reader = capture::RecordingReader::open(req.recording);
    auto holder = std::make_shared<std::unique_ptr<capture::RecordingReader>>();
    if (reader) *holder = std::move(*reader);
    const QString analysed = QString::fromStdString(req.recording);
    return [this, selection, chosen, holder, analysed] {
      poll_->stop();
      progress_->setValue(progress_->maximum());
      analyzeButton_->setEnabled(true);
      if (analysed != session_.recording()) return;  // the user opened another recording meanwhile
      analyzedRecording_ = analysed;
      selection_ = std::make_unique<curation::Selection>(*selection);
      reader_ = std::move(*holder);
      timeline_->setSelection(selection_.get());
      saveButton_->setEnabled(true);  // without a run the file still holds every verdict
      showSummary();
      if (!chosen) emit errorOccurred(QString::fromStdString(chosen.error()));
      if (!selection_->frames.empty()) scrub(selection_->selected.first);
      emit analyzed();
    };
  });
}

bool CurationPage::maskHasExclusions() const {
  const QImage& m = view_->mask();
  for (int y = 0; y < m.height(); ++y) {
    const uchar* row = m.constScanLine(y);
    for (int x = 0; x < m.width(); ++x)
      if (row[x] == 0) return true;
  }
  return false;
}

Status CurationPage::writeMask(curation::CurateRequest& req) {
  maskPath_.clear();
  if (!maskHasExclusions()) return {};
  QImage mask = view_->mask();
  // The rectangle, if one is given too, becomes part of the mask: the analysis takes one or the other.
  if (!req.roi.empty()) {
    auto roi = capture::parseRoi(req.roi, "analysed region");
    if (!roi) return Error{roi.error()};
    const QRect keep(roi->x, roi->y, roi->width, roi->height);
    for (int y = 0; y < mask.height(); ++y) {
      uchar* row = mask.scanLine(y);
      for (int x = 0; x < mask.width(); ++x)
        if (!keep.contains(x, y)) row[x] = 0;
    }
    req.roi.clear();
  }
  // Next to the recording, never inside it (a recording stays as it was taken).
  QString base = QString::fromStdString(req.recording);
  while (base.endsWith('/')) base.chop(1);
  if (base.endsWith(".flrec")) base.chop(6);
  const QString path = base + ".mask.png";
  QSaveFile file(path);
  if (!file.open(QIODevice::WriteOnly) || !mask.save(&file, "PNG") || !file.commit())
    return fail(path.toStdString() + ": cannot write the mask (" + file.errorString().toStdString() + ")");
  maskPath_ = path;
  req.mask = path.toStdString();
  return {};
}

void CurationPage::showSummary() {
  if (!selection_) return;
  QString text = QString("%1 frames: %2 accepted").arg(selection_->frames.size()).arg(selection_->acceptedCount());
  for (curation::Reason r : curation::kAllReasons)
    if (std::size_t n = selection_->rejectedBy(r))
      text += QString(", %1 %2").arg(n).arg(QString::fromStdString(std::string(curation::toString(r))));
  if (selection_->hasSelected)
    text += QString("\n%1 clean runs; chosen %2–%3 (%4 frames)%5")
                .arg(selection_->runs.size())
                .arg(selection_->selected.first)
                .arg(selection_->selected.last)
                .arg(selection_->selected.length())
                .arg(selection_->userSelected ? ", chosen by hand" : "");
  else
    text += QString("\n%1 clean runs; none chosen").arg(selection_->runs.size());
  text += "\n" + QString::fromStdString(selection_->saturation.summary());
  if (!selection_->background.empty()) text += "\n" + QString::fromStdString(selection_->background);
  summary_->setText(text);
}

bool CurationPage::chooseRun(std::size_t first, std::size_t last) {
  if (!selection_) return false;
  curation::CurateRequest req;
  req.recording = recording_->text().toStdString();
  req.options = selection_->settings;
  req.first = first;
  req.last = last;
  curation::Selection candidate = *selection_;
  if (Status st = curation::Curator::select(candidate, req); !st) {
    timeline_->setRun(selection_->selected);
    emit errorOccurred(QString::fromStdString(st.error()));
    return false;
  }
  *selection_ = std::move(candidate);
  timeline_->setRun(selection_->selected);
  saveButton_->setEnabled(true);
  showSummary();
  return true;
}

void CurationPage::scrub(std::size_t index) {
  if (!selection_ || !reader_ || index >= selection_->frames.size()) return;
  timeline_->setCursor(index);
  capture::Frame frame;
  if (Status st = reader_->read(index, frame); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return;
  }
  DisplayRange range;
  view_->setImage(mapForDisplay(frame, range).image, frame.image);
  const curation::FrameEntry& e = selection_->frames[index];
  std::vector<QRect> outlines;
  if (e.flamePresent && e.boundingBox.area() > 0)
    outlines.emplace_back(e.boundingBox.x, e.boundingBox.y, e.boundingBox.width, e.boundingBox.height);
  view_->setOutlines(std::move(outlines));
  QStringList reasons;
  for (auto r : e.reasons) reasons << QString::fromStdString(std::string(curation::toString(r)));
  frameLabel_->setText(QString("Frame %1 (id %2): %3 · %4 plume(s), area %5 px, %6 saturated")
                           .arg(index)
                           .arg(e.frameId)
                           .arg(reasons.isEmpty() ? "accepted" : reasons.join(", "))
                           .arg(e.plumes)
                           .arg(e.area)
                           .arg(e.saturatedPixels));
}

bool CurationPage::save(const QString& path) {
  if (!selection_) {
    emit errorOccurred("curation: analyse a recording before saving");
    return false;
  }
  QString out = path;
  if (out.isEmpty()) {
    QString rec = analyzedRecording_;
    while (rec.endsWith('/')) rec.chop(1);
    if (rec.endsWith(".flrec")) rec.chop(6);
    out = rec + ".sel.json";
  }
  if (Status st = selection_->save(out.toStdString()); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return false;
  }
  if (analyzedRecording_ == session_.recording() && selection_->hasSelected) session_.setSelection(out);
  emit message("saved " + out);
  emit saved(out);
  return true;
}

}  // namespace flame::gui
