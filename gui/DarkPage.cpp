// DarkPage: the dark wizard over calibration::DarkBuilder, summarize() and saveDark().
#include "gui/DarkPage.h"

#include <atomic>

#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QRadioButton>
#include <QSettings>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>

#include "calibration/DarkBuilder.h"
#include "calibration/DarkFile.h"
#include "capture/FrameSequence.h"
#include "gui/BackgroundJob.h"
#include "gui/CameraPage.h"
#include "gui/DisplayMapper.h"
#include "gui/FrameView.h"
#include "gui/StudioSession.h"

namespace flame::gui {

DarkPage::DarkPage(StudioSession& session, CameraPage& camera, QWidget* parent)
    : QWidget(parent), session_(session), camera_(camera) {
  job_ = new BackgroundJob(this);
  done_ = std::make_shared<std::atomic<std::size_t>>(0);

  auto* steps = new QLabel(
      "<b>1.</b> Cover the lens (or close the shutter) — the exposure and gain must be those you will record with.<br>"
      "<b>2.</b> Choose how many frames to average and capture them from the camera, or take them from a recording of "
      "darks.<br>"
      "<b>3.</b> Check the figures: a dark that shows light is refused.<br>"
      "<b>4.</b> Save the master dark and use it for recording, curation and fitting.");
  steps->setWordWrap(true);

  auto* sourceBox = new QGroupBox("Frames");
  auto* form = new QFormLayout(sourceBox);
  fromCamera_ = new QRadioButton("The camera page's source");
  fromFile_ = new QRadioButton("A recording of darks");
  fromCamera_->setChecked(true);
  form->addRow(fromCamera_);
  recording_ = new QLineEdit(QDir(StudioSession::dataDir()).filePath("dark.flrec"));
  auto* browse = new QPushButton("…");
  browse->setMaximumWidth(32);
  auto* fileRow = new QHBoxLayout;
  fileRow->addWidget(fromFile_);
  fileRow->addWidget(recording_, 1);
  fileRow->addWidget(browse);
  form->addRow(fileRow);
  frames_ = new QSpinBox;
  frames_->setRange(2, 10000);
  frames_->setValue(32);
  form->addRow("Frames", frames_);
  captureButton_ = new QPushButton("Capture dark");
  captureButton_->setObjectName("captureDark");
  progress_ = new QProgressBar;
  progress_->setRange(0, 1);
  progress_->setValue(0);
  auto* captureRow = new QHBoxLayout;
  captureRow->addWidget(captureButton_);
  captureRow->addWidget(progress_, 1);
  form->addRow(captureRow);

  auto* resultBox = new QGroupBox("Check");
  auto* resultLayout = new QVBoxLayout(resultBox);
  summary_ = new QLabel("No dark yet.");
  summary_->setObjectName("darkSummary");
  summary_->setWordWrap(true);
  summary_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  resultLayout->addWidget(summary_);

  auto* saveBox = new QGroupBox("Save and use");
  auto* saveLayout = new QHBoxLayout(saveBox);
  savePath_ = new QLineEdit;
  saveButton_ = new QPushButton("Save and use");
  saveButton_->setEnabled(false);
  saveLayout->addWidget(savePath_, 1);
  saveLayout->addWidget(saveButton_);

  auto* left = new QVBoxLayout;
  left->addWidget(steps);
  left->addWidget(sourceBox);
  left->addWidget(resultBox);
  left->addWidget(saveBox);
  left->addStretch(1);
  auto* leftWidget = new QWidget;
  leftWidget->setLayout(left);
  leftWidget->setMaximumWidth(460);
  view_ = new FrameView;
  view_->setPlaceholder("The dark level map appears here (hot pixels in red).");
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(leftWidget);
  layout->addWidget(view_, 1);

  poll_ = new QTimer(this);
  poll_->setInterval(100);
  connect(poll_, &QTimer::timeout, this, [this] { progress_->setValue(static_cast<int>(done_->load())); });
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, "Recording of darks (NAME.flrec)", recording_->text());
    if (!dir.isEmpty()) {
      recording_->setText(dir);
      fromFile_->setChecked(true);
    }
  });
  connect(captureButton_, &QPushButton::clicked, this, [this] { capture(fromCamera_->isChecked()); });
  connect(saveButton_, &QPushButton::clicked, this, [this] { save(savePath_->text(), true); });
  connect(&camera_.controller(), &SourceController::darkFinished, this, [this](bool ok, const QString& text) {
    if (!cameraBusy_) return;
    cameraBusy_ = false;
    progress_->setRange(0, 1);
    progress_->setValue(ok ? 1 : 0);
    captureButton_->setEnabled(true);
    if (!ok) {
      emit errorOccurred(text);
      return;
    }
    emit message(text);
    showDark(camera_.controller().lastDark());
  });
}

DarkPage::~DarkPage() = default;

bool DarkPage::busy() const { return cameraBusy_ || job_->busy(); }

void DarkPage::setRecording(const QString& path) {
  recording_->setText(path);
  fromFile_->setChecked(true);
}

void DarkPage::setFrames(int frames) { frames_->setValue(frames); }

void DarkPage::capture(bool fromCamera) {
  if (busy()) return;
  calibration::DarkBuilderOptions options;
  const auto frames = static_cast<std::size_t>(frames_->value());
  captureButton_->setEnabled(false);
  if (fromCamera) {
    if (camera_.currentUri().isEmpty()) {
      captureButton_->setEnabled(true);
      emit errorOccurred("dark frames: no source is open on the Camera page");
      return;
    }
    cameraBusy_ = true;
    progress_->setRange(0, 0);  // busy: fromSource reports no progress
    camera_.controller().requestDark(frames, options);
    return;
  }
  const std::string path = recording_->text().toStdString();
  done_->store(0);
  progress_->setRange(0, static_cast<int>(frames));
  poll_->start();
  auto done = done_;
  job_->start([this, path, frames, options, done]() -> std::function<void()> {
    auto sequence = capture::FrameSequence::open(path);
    if (!sequence)
      return [this, e = sequence.error()] {
        poll_->stop();
        captureButton_->setEnabled(true);
        emit errorOccurred(QString::fromStdString(e));
      };
    auto dark = calibration::DarkBuilder::fromSequence(**sequence, frames, options, {},
                                                       [done](std::size_t d, std::size_t) { done->store(d); });
    if (!dark)
      return [this, e = dark.error()] {
        poll_->stop();
        captureButton_->setEnabled(true);
        emit errorOccurred(QString::fromStdString(e));
      };
    auto shared = std::make_shared<const calibration::MasterDark>(std::move(*dark));
    return [this, shared, frames] {
      poll_->stop();
      progress_->setValue(static_cast<int>(frames));
      captureButton_->setEnabled(true);
      emit message(QString("built a dark from %1 frames of %2").arg(frames).arg(recording_->text()));
      showDark(shared);
    };
  });
}

void DarkPage::showDark(std::shared_ptr<const calibration::MasterDark> dark) {
  dark_ = std::move(dark);
  if (!dark_) return;
  summary_->setText(summaryText());
  QImage level = floatToImage(dark_->level);
  for (int y = 0; y < dark_->hotMask.rows; ++y) {
    const uint8_t* row = dark_->hotMask.ptr<uint8_t>(y);
    for (int x = 0; x < dark_->hotMask.cols; ++x)
      if (row[x] == calibration::kHotPixel) level.setPixel(x, y, qRgb(255, 0, 0));
  }
  view_->setImage(level, dark_->level);  // the readout gives the dark's level in DN
  if (savePath_->text().isEmpty() || !QFileInfo(savePath_->text()).dir().exists()) {
    const QString folder = QDir(QDir::homePath()).filePath("FlameStudio");
    savePath_->setText(QDir(folder).filePath("master.fldark"));
  }
  saveButton_->setEnabled(true);
  emit darkReady();
}

QString DarkPage::summaryText() const {
  if (!dark_) return "No dark yet.";
  const calibration::DarkSummary s = calibration::summarize(*dark_);
  return QString(
             "Level (bias + dark current): %1 DN, spread %2 DN\nTemporal noise: %3 DN\nHot pixels: %4 (%5 %)\nSize "
             "%6×%7")
      .arg(s.level, 0, 'f', 1)
      .arg(s.levelSpread, 0, 'f', 2)
      .arg(s.noise, 0, 'f', 2)
      .arg(s.hotPixels)
      .arg(100.0 * s.hotFraction, 0, 'f', 3)
      .arg(dark_->level.cols)
      .arg(dark_->level.rows);
}

void DarkPage::save(const QString& path, bool use) {
  if (!dark_) {
    emit errorOccurred("dark frames: capture a dark before saving");
    return;
  }
  if (path.isEmpty()) {
    emit errorOccurred("dark frames: the file name is empty");
    return;
  }
  savePath_->setText(path);
  QDir().mkpath(QFileInfo(path).absolutePath());
  auto dark = dark_;
  job_->start([this, dark, path, use]() -> std::function<void()> {
    Status st = calibration::saveDark(path.toStdString(), *dark, true);
    return [this, st, path, use] {
      if (!st) {
        emit errorOccurred(QString::fromStdString(st.error()));
        return;
      }
      if (use) session_.setDark(path);
      emit message("saved " + path + (use ? " (used from now on)" : ""));
      emit saved(path);
    };
  });
}

void DarkPage::saveSettings(QSettings& settings) const {
  settings.setValue("dark/frames", frames_->value());
  settings.setValue("dark/recording", recording_->text());
  settings.setValue("folders/dark", savePath_->text());
  settings.setValue("dark/use", session_.dark());
}

void DarkPage::loadSettings(const QSettings& settings) {
  frames_->setValue(settings.value("dark/frames", frames_->value()).toInt());
  recording_->setText(settings.value("dark/recording", recording_->text()).toString());
  savePath_->setText(settings.value("folders/dark", savePath_->text()).toString());
  const QString use = settings.value("dark/use").toString();
  if (!use.isEmpty() && QFileInfo::exists(use)) session_.setDark(use);
}

}  // namespace flame::gui
