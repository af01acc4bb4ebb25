// CameraPage: the studio's camera page — pick a source, set it up, watch it live, record it.
#include "gui/CameraPage.h"

#include <algorithm>
#include <cmath>

#include <QCheckBox>
#include <QComboBox>
#include <QDateTime>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QScrollArea>
#include <QSettings>
#include <QSpinBox>
#include <QSplitter>
#include <QStandardPaths>
#include <QVBoxLayout>

#include "capture/PngFile.h"
#include "gui/FeatureBrowser.h"
#include "gui/FrameView.h"
#include "gui/HistogramView.h"
#include "gui/StudioSession.h"

namespace flame::gui {

namespace {

QString replayUri(const QString& path) { return "replay:" + path; }

QString defaultFolder() {
  return QDir(QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation)).filePath("FlameStudio");
}

}  // namespace

CameraPage::CameraPage(StudioSession& session, QWidget* parent) : QWidget(parent), session_(session) {
  controller_ = std::make_unique<SourceController>(consumer_);
  preview_ = std::make_unique<PreviewWorker>(consumer_);
  controller_->setDrain([worker = preview_.get()] { worker->drain(); });
  buildUi();
  connect(controller_.get(), &SourceController::devicesListed, this, &CameraPage::onDevicesListed);
  connect(controller_.get(), &SourceController::opened, this, &CameraPage::onOpened);
  connect(controller_.get(), &SourceController::liveChanged, this, [this](bool live) {
    live_ = live;
    if (!live && !recording_) view_->setPlaceholder("Live view stopped — press Space or Live to start");
    updateButtons();
  });
  connect(controller_.get(), &SourceController::statsChanged, this, &CameraPage::onStats);
  connect(controller_.get(), &SourceController::recordProgress, this, &CameraPage::onRecordProgress);
  connect(controller_.get(), &SourceController::recordFinished, this, &CameraPage::onRecordFinished);
  connect(controller_.get(), &SourceController::failed, this, &CameraPage::errorOccurred);
  connect(controller_.get(), &SourceController::featuresChanged, this, &CameraPage::onFeatures);
  connect(controller_.get(), &SourceController::infoChanged, this, [this] { showSource(uri_); });
  connect(controller_.get(), &SourceController::featureSet, this, [this](QString name, bool ok, QString text) {
    features_->setResult(name, ok, text);
    if (ok)
      emit message(name + " = " + text);
    else
      emit errorOccurred(text);
  });
  connect(features_, &FeatureBrowser::setRequested, this,
          [this](QString name, QString value) { controller_->requestSetFeature(name, value); });
  connect(preview_.get(), &PreviewWorker::frameReady, this, &CameraPage::onFrameReady);
  controller_->requestDevices();
}

CameraPage::~CameraPage() {
  controller_->cancelRecord();
  controller_.reset();  // joins the control thread: no frame reaches the consumer after this
  preview_.reset();
}

void CameraPage::buildUi() {
  auto* controls = new QWidget;
  auto* side = new QVBoxLayout(controls);

  auto* sourceBox = new QGroupBox("Source");
  auto* sourceLayout = new QVBoxLayout(sourceBox);
  devices_ = new QComboBox;
  devices_->setObjectName("devices");
  // Long replay URIs must not widen the control column (the tooltip and the label show them whole).
  devices_->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
  devices_->setMinimumContentsLength(20);
  devices_->setToolTip("Every device the built-in backends found, and replays");
  sourceLayout->addWidget(devices_);
  auto* sourceButtons = new QHBoxLayout;
  replayButton_ = new QPushButton("Replay file…");
  liveButton_ = new QPushButton("Live");
  liveButton_->setObjectName("live");
  liveButton_->setCheckable(true);
  liveButton_->setToolTip("Start or stop the live view (Space)");
  sourceButtons->addWidget(replayButton_);
  sourceButtons->addWidget(liveButton_);
  sourceLayout->addLayout(sourceButtons);
  sourceLabel_ = new QLabel("No source open");
  sourceLabel_->setWordWrap(true);
  sourceLayout->addWidget(sourceLabel_);
  side->addWidget(sourceBox);

  auto* controlBox = new QGroupBox("Camera controls");
  auto* form = new QFormLayout(controlBox);
  exposure_ = new QDoubleSpinBox;
  exposure_->setObjectName("exposure");
  exposure_->setSuffix(" µs");
  exposure_->setDecimals(0);
  gain_ = new QDoubleSpinBox;
  gain_->setSuffix(" dB");
  frameRate_ = new QDoubleSpinBox;
  frameRate_->setSuffix(" fps");
  form->addRow("Exposure", exposure_);
  form->addRow("Gain", gain_);
  form->addRow("Frame rate", frameRate_);
  auto* roiRow = new QHBoxLayout;
  const char* roiTips[4] = {"ROI x", "ROI y", "ROI width (0: full frame)", "ROI height (0: full frame)"};
  for (int i = 0; i < 4; ++i) {
    roi_[i] = new QSpinBox;
    roi_[i]->setToolTip(roiTips[i]);
    roiRow->addWidget(roi_[i]);
  }
  form->addRow("ROI x,y,w,h", roiRow);
  pixelFormat_ = new QComboBox;
  pixelFormat_->setObjectName("pixelFormat");
  form->addRow("Pixel format", pixelFormat_);
  binning_ = new QComboBox;
  binning_->setObjectName("binning");
  form->addRow("Binning", binning_);
  decimation_ = new QComboBox;
  decimation_->setObjectName("decimation");
  form->addRow("Decimation", decimation_);
  applyButton_ = new QPushButton("Apply");
  applyButton_->setObjectName("apply");
  form->addRow(applyButton_);
  autoExposure_ = new QCheckBox("Auto exposure");
  autoExposure_->setObjectName("autoExposure");
  autoExposure_->setToolTip(
      "Set exposure, then gain, so that the flame's peak sits at the AE target of full scale and no flame pixel "
      "saturates (flamectl record --auto-exposure --ae-target); the hot pixels of the session's dark are ignored; "
      "holds still once converged");
  autoExposureTarget_ = new QSpinBox;
  autoExposureTarget_->setObjectName("autoExposureTarget");
  autoExposureTarget_->setRange(10, 99);
  autoExposureTarget_->setValue(85);
  autoExposureTarget_->setSuffix(" %");
  autoExposureTarget_->setToolTip(
      "Auto exposure: where the flame's robust peak is put, in percent of full scale (flamectl record --ae-target "
      "0.85); a change while it runs starts it again towards the new target");
  autoExposureStatus_ = new QLabel;
  autoExposureStatus_->setObjectName("autoExposureStatus");
  autoExposureStatus_->setWordWrap(true);
  form->addRow(autoExposure_);
  form->addRow("AE target", autoExposureTarget_);
  form->addRow(autoExposureStatus_);
  side->addWidget(controlBox);

  auto* triggerBox = new QGroupBox("Trigger");
  auto* triggerForm = new QFormLayout(triggerBox);
  triggerMode_ = new QComboBox;
  triggerMode_->setObjectName("triggerMode");
  triggerMode_->setToolTip(
      "What starts a frame: the camera's clock (free-run), the Trigger button and the "
      "recorder (software), or one of the camera's trigger lines");
  triggerForm->addRow("Mode", triggerMode_);
  triggerActivation_ = new QComboBox;
  triggerActivation_->setObjectName("triggerActivation");
  triggerActivation_->setToolTip("The edge or level of the line that starts a frame (the camera's TriggerActivation)");
  triggerForm->addRow("Activation", triggerActivation_);
  triggerRate_ = new QDoubleSpinBox;
  triggerRate_->setObjectName("triggerRate");
  triggerRate_->setRange(0.1, 1000.0);
  triggerRate_->setValue(10.0);  // until a source reports its frame rate
  triggerRate_->setSuffix(" Hz");
  triggerRate_->setToolTip(
      "Software trigger: the rate Record sends triggers at, by default the camera's frame rate (with a frame "
      "count N, it sends N; a trigger with no frame within 1 s counts as dropped)");
  triggerForm->addRow("Record rate", triggerRate_);
  softwareTrigger_ = new QPushButton("Trigger");
  softwareTrigger_->setObjectName("softwareTrigger");
  softwareTrigger_->setToolTip("Send one software trigger: the camera takes one frame");
  triggerForm->addRow(softwareTrigger_);
  side->addWidget(triggerBox);

  auto* displayBox = new QGroupBox("Display");
  auto* displayLayout = new QVBoxLayout(displayBox);
  auto* rangeRow = new QHBoxLayout;
  autoStretch_ = new QCheckBox("Auto-stretch");
  autoStretch_->setChecked(true);
  low_ = new QSpinBox;
  high_ = new QSpinBox;
  low_->setRange(0, 65535);
  high_->setRange(0, 65535);
  high_->setValue(4095);
  low_->setEnabled(false);
  high_->setEnabled(false);
  rangeRow->addWidget(autoStretch_);
  rangeRow->addWidget(low_);
  rangeRow->addWidget(new QLabel("–"));
  rangeRow->addWidget(high_);
  displayLayout->addLayout(rangeRow);
  markSaturated_ = new QCheckBox("Saturated pixels in red");
  markSaturated_->setChecked(true);
  displayLayout->addWidget(markSaturated_);
  histogram_ = new HistogramView;
  displayLayout->addWidget(histogram_);
  side->addWidget(displayBox);

  auto* countBox = new QGroupBox("Counters");
  auto* countLayout = new QVBoxLayout(countBox);
  counters_ = new QLabel("—");
  counters_->setObjectName("counters");
  counters_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  countLayout->addWidget(counters_);
  side->addWidget(countBox);

  auto* recordBox = new QGroupBox("Record");
  auto* recordForm = new QFormLayout(recordBox);
  folder_ = new QLineEdit(defaultFolder());
  auto* browse = new QPushButton("…");
  browse->setMaximumWidth(32);
  auto* folderRow = new QHBoxLayout;
  folderRow->addWidget(folder_);
  folderRow->addWidget(browse);
  recordForm->addRow("Folder", folderRow);
  name_ = new QLineEdit("flame");
  name_->setObjectName("recordName");
  recordForm->addRow("Name", name_);
  frames_ = new QSpinBox;
  frames_->setRange(0, 10'000'000);
  frames_->setValue(400);
  frames_->setSpecialValueText("until Stop");
  recordForm->addRow("Frames", frames_);
  takes_ = new QSpinBox;
  takes_->setObjectName("takes");
  takes_->setRange(1, 10000);
  takes_->setValue(1);
  takes_->setToolTip(
      "Takes: more than 1 records NAME-001.flrec, NAME-002.flrec, … from the camera kept open (flamectl record "
      "--takes); Stop ends the take running and starts no other");
  interval_ = new QDoubleSpinBox;
  interval_->setObjectName("takeInterval");
  interval_->setRange(0.0, 7 * 24 * 3600.0);
  interval_->setDecimals(1);
  interval_->setSuffix(" s");
  interval_->setToolTip(
      "From the start of one take to the start of the next (a take that lasts longer starts the next at once)");
  auto* takesRow = new QHBoxLayout;
  takesRow->addWidget(takes_);
  takesRow->addWidget(new QLabel("every"));
  takesRow->addWidget(interval_);
  recordForm->addRow("Takes", takesRow);
  keepIncomplete_ = new QCheckBox("Keep incomplete frames");
  keepIncomplete_->setObjectName("keepIncomplete");
  keepIncomplete_->setChecked(true);
  keepIncomplete_->setToolTip(
      "Record frames that lost packets, with the lines that arrived and a list of the missing "
      "ones (unchecked: drop them and count them as dropped)");
  recordForm->addRow(keepIncomplete_);
  auto* recordRow = new QHBoxLayout;
  recordButton_ = new QPushButton("Record");
  recordButton_->setObjectName("record");
  recordButton_->setToolTip("Start or stop recording (Ctrl+R)");
  snapshotButton_ = new QPushButton("Snapshot");
  snapshotButton_->setToolTip("Save the frame on screen as a 16-bit PNG (Ctrl+S)");
  recordRow->addWidget(recordButton_);
  recordRow->addWidget(snapshotButton_);
  recordForm->addRow(recordRow);
  recordStatus_ = new QLabel("Not recording");
  recordStatus_->setObjectName("recordStatus");
  recordForm->addRow(recordStatus_);
  side->addWidget(recordBox);
  side->addStretch(1);

  auto* scroll = new QScrollArea;
  scroll->setWidget(controls);
  scroll->setWidgetResizable(true);
  // Wide enough for the controls beside the vertical scroll bar: no horizontal scroll bar.
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  scroll->setMinimumWidth(380);
  scroll->setMaximumWidth(420);

  view_ = new FrameView;
  view_->setPlaceholder("Opening the default source…");
  view_->setToolTip(
      "Wheel: zoom about the cursor · drag: pan · double-click: fit\n"
      "Bottom left: x, y and the raw value of the pixel under the cursor");
  auto* featureBox = new QGroupBox("Camera features");
  featureBox->setObjectName("featureBox");
  auto* featureLayout = new QVBoxLayout(featureBox);
  features_ = new FeatureBrowser;
  featureLayout->addWidget(features_);
  auto* splitter = new QSplitter(Qt::Horizontal);
  splitter->addWidget(view_);
  splitter->addWidget(featureBox);
  splitter->setStretchFactor(0, 3);
  splitter->setStretchFactor(1, 2);
  splitter->setSizes({600, 400});  // the tree's value column on screen beside a 128-px frame at 4×
  splitter->setCollapsible(0, false);
  splitter->setCollapsible(1, true);  // dragged to the edge, the features fold away
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(scroll);
  layout->addWidget(splitter, 1);

  connect(devices_, &QComboBox::activated, this,
          [this](int index) { openSource(devices_->itemData(index).toString()); });
  connect(replayButton_, &QPushButton::clicked, this, &CameraPage::chooseReplay);
  connect(liveButton_, &QPushButton::clicked, this, [this](bool on) { setLive(on); });
  connect(applyButton_, &QPushButton::clicked, this, &CameraPage::applyControls);
  connect(triggerMode_, &QComboBox::activated, this, [this] { applyTrigger(); });
  connect(triggerActivation_, &QComboBox::activated, this, [this] { applyTrigger(); });
  connect(softwareTrigger_, &QPushButton::clicked, this, [this] { controller_->requestSoftwareTrigger(); });
  connect(autoExposure_, &QCheckBox::toggled, this, [this](bool on) {
    controller_->requestAutoExposure(on, autoExposureTarget_->value() / 100.0, session_.dark());
  });
  connect(autoExposureTarget_, &QSpinBox::valueChanged, this, [this](int percent) {
    if (autoExposure_->isChecked()) controller_->requestAutoExposure(true, percent / 100.0, session_.dark());
  });
  // A rate set here (by the user or a test) stays until another source opens.
  connect(triggerRate_, &QDoubleSpinBox::valueChanged, this, [this] { triggerRateFollowsCamera_ = false; });
  connect(controller_.get(), &SourceController::autoExposureChanged, this, &CameraPage::onAutoExposure);
  connect(autoStretch_, &QCheckBox::toggled, this, &CameraPage::updateRange);
  connect(low_, &QSpinBox::valueChanged, this, &CameraPage::updateRange);
  connect(high_, &QSpinBox::valueChanged, this, &CameraPage::updateRange);
  connect(markSaturated_, &QCheckBox::toggled, this, &CameraPage::updateRange);
  connect(recordButton_, &QPushButton::clicked, this, &CameraPage::toggleRecording);
  connect(snapshotButton_, &QPushButton::clicked, this, [this] { snapshot(); });
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, "Folder for recordings", folder_->text());
    if (!dir.isEmpty()) folder_->setText(dir);
  });
  updateButtons();
}

void CameraPage::openDefaultSource() {
  wantDefault_ = true;
  if (devices_->count() > 0) onDevicesListed();
}

void CameraPage::onDevicesListed() {
  const SourceSnapshot s = controller_->snapshot();
  const QString current = devices_->currentData().toString();
  devices_->clear();
  bool haveDemo = false;
  for (const auto& d : s.devices) {
    const QString uri = QString::fromStdString(d.uri);
    devices_->addItem(QString("%1 — %2").arg(QString::fromStdString(d.backend),
                                             QString::fromStdString(d.description.empty() ? d.model : d.description)),
                      uri);
    if (uri == "fake:demo" || uri == "fake:") haveDemo = true;
  }
  const QString bundled = StudioSession::bundledRecording();
  if (QFileInfo::exists(bundled)) devices_->addItem("replay — bundled steady flame", replayUri(bundled));
  if (!current.isEmpty() && devices_->findData(current) < 0) devices_->addItem(current, current);
  if (!current.isEmpty()) devices_->setCurrentIndex(devices_->findData(current));
  for (const auto& note : s.deviceNotes) emit message(QString::fromStdString(note));
  if (!wantDefault_) return;
  wantDefault_ = false;
  if (!pendingDefault_.isEmpty()) {
    openSource(pendingDefault_);
  } else if (haveDemo) {
    openSource(devices_->itemData(0).toString());
  } else if (QFileInfo::exists(bundled)) {
    openSource(replayUri(bundled));
  } else {
    emit errorOccurred(bundled +
                       ": the bundled demo recording is missing and no camera was found (set FLAME_DATA_DIR)");
  }
}

void CameraPage::openSource(const QString& uri) {
  if (uri.isEmpty()) return;
  if (recording_) {
    emit errorOccurred("source: stop the recording before switching to " + uri);
    return;
  }
  uri_ = uri;
  if (devices_->findData(uri) < 0) devices_->addItem(uri, uri);
  devices_->setCurrentIndex(devices_->findData(uri));
  view_->setPlaceholder("Opening " + uri + "…");
  controller_->requestOpen(uri, true);
}

void CameraPage::chooseReplay() {
  const QString path =
      QFileDialog::getExistingDirectory(this, "Recording to replay (NAME.flrec folder)",
                                        session_.recording().isEmpty() ? folder_->text() : session_.recording());
  if (path.isEmpty()) return;
  openSource(replayUri(path));
  session_.setRecording(path);  // the replayed file is the one curation, fit and preview work on
}

void CameraPage::setLive(bool on) {
  if (recording_) return;
  controller_->requestLive(on);
}

void CameraPage::toggleLive() { setLive(!live_); }

void CameraPage::onOpened(const QString& uri) {
  triggerRateFollowsCamera_ = true;
  showSource(uri);
  emit sourceOpened(uri);
  emit message("opened " + uri);
}

void CameraPage::onFeatures() {
  const FeatureTree tree = controller_->featureTree();
  if (tree.error.empty())
    features_->setFeatures(tree.features);
  else
    features_->clear(QString::fromStdString(tree.error));
}

void CameraPage::showSource(const QString& uri) {
  const SourceSnapshot s = controller_->snapshot();
  const auto& caps = s.caps;
  const auto& info = s.info;
  sourceLabel_->setText(QString("%1\n%2 %3 · %4×%5 · %6-bit · %7")
                            .arg(uri, QString::fromStdString(info.backend), QString::fromStdString(info.model))
                            .arg(info.width)
                            .arg(info.height)
                            .arg(info.bitDepth)
                            .arg(QString::fromStdString(info.pixelFormat)));
  auto setup = [](QDoubleSpinBox* box, const capture::Range& r, double value) {
    const bool present = !(r.min == 0.0 && r.max == 0.0);
    box->setEnabled(present);
    box->setToolTip(present ? QString("%1 – %2").arg(r.min).arg(r.max) : "The device does not report this control");
    if (present) {
      box->setRange(r.min, r.max);
      box->setValue(value);
    }
  };
  setup(exposure_, caps.exposureUs, info.exposureUs);
  setup(gain_, caps.gainDb, info.gainDb);
  setup(frameRate_, caps.frameRate, info.fps);
  const bool roi = caps.roiSupported && caps.maxWidth > 0 && caps.maxHeight > 0;
  const int maxima[4] = {caps.maxWidth, caps.maxHeight, caps.maxWidth, caps.maxHeight};
  const int values[4] = {info.roi.x, info.roi.y, info.roi.width, info.roi.height};
  for (int i = 0; i < 4; ++i) {
    roi_[i]->setEnabled(roi);
    roi_[i]->setRange(0, std::max(0, maxima[i]));
    roi_[i]->setSingleStep(i % 2 == 0 ? std::max(1, caps.roiStepX) : std::max(1, caps.roiStepY));
    roi_[i]->setValue(values[i]);
  }
  pixelFormat_->clear();
  for (const auto& f : caps.pixelFormats) pixelFormat_->addItem(QString::fromStdString(f));
  pixelFormat_->setEnabled(!caps.pixelFormats.empty());
  if (!caps.pixelFormats.empty()) pixelFormat_->setCurrentText(QString::fromStdString(info.pixelFormat));
  // Binning and decimation: the usual factors within the camera's ranges, the current one selected.
  auto factors = [](QComboBox* box, const capture::Range& h, const capture::Range& v, const capture::PixelFactor& now,
                    const char* feature) {
    box->clear();
    const bool present = h.max > 0 && v.max > 0;
    box->setEnabled(present);
    box->setToolTip(present ? QString("%1Horizontal %2–%3, %1Vertical %4–%5 (as the camera reads it back)")
                                  .arg(feature)
                                  .arg(h.min)
                                  .arg(h.max)
                                  .arg(v.min)
                                  .arg(v.max)
                            : QString("The camera has no %1Horizontal/Vertical feature").arg(feature));
    if (!present) {
      box->addItem("1x1");
      return;
    }
    for (const capture::PixelFactor f : {capture::PixelFactor{1, 1}, {2, 1}, {1, 2}, {2, 2}, {3, 3}, {4, 4}, {8, 8}})
      if (h.contains(f.h) && v.contains(f.v)) box->addItem(QString::fromStdString(f.toString()));
    const QString current = QString::fromStdString(now.toString());
    if (box->findText(current) < 0) box->addItem(current);
    box->setCurrentText(current);
  };
  factors(binning_, caps.binningH, caps.binningV, info.binning, "Binning");
  factors(decimation_, caps.decimationH, caps.decimationV, info.decimation, "Decimation");
  applyButton_->setEnabled(exposure_->isEnabled() || gain_->isEnabled() || frameRate_->isEnabled() || roi ||
                           pixelFormat_->isEnabled() || binning_->isEnabled() || decimation_->isEnabled());
  high_->setMaximum((1 << info.bitDepth) - 1);
  // Software triggers go out at the camera's own rate unless the user chose another.
  if (triggerRateFollowsCamera_ && info.fps > 0) {
    const QSignalBlocker block(triggerRate_);
    triggerRate_->setValue(std::clamp(info.fps, triggerRate_->minimum(), triggerRate_->maximum()));
  }

  // The trigger: free-run, software where offered, the camera's lines; the source's own selected.
  trigger_ = info.trigger;
  {
    const QSignalBlocker b1(triggerMode_), b2(triggerActivation_);
    triggerMode_->clear();
    triggerMode_->addItem("free-run");
    if (std::find(caps.triggerModes.begin(), caps.triggerModes.end(), capture::TriggerMode::Software) !=
        caps.triggerModes.end())
      triggerMode_->addItem("software");
    for (const auto& line : caps.triggerLines) triggerMode_->addItem(QString::fromStdString(line));
    const QString current = trigger_.mode == capture::TriggerMode::External
                                ? QString::fromStdString(trigger_.line)
                                : QString::fromStdString(std::string(capture::toString(trigger_.mode)));
    triggerMode_->setCurrentIndex(std::max(0, triggerMode_->findText(current)));
    triggerActivation_->clear();
    for (const auto& a : caps.triggerActivations) triggerActivation_->addItem(QString::fromStdString(a));
    if (!trigger_.activation.empty())
      triggerActivation_->setCurrentIndex(
          std::max(0, triggerActivation_->findText(QString::fromStdString(trigger_.activation))));
  }
  updateButtons();
}

void CameraPage::applyTrigger() {
  const QString text = triggerMode_->currentText();
  auto parsed = capture::parseTrigger(text.toStdString(), "trigger");
  if (!parsed) {
    emit errorOccurred(QString::fromStdString(parsed.error()));
    return;
  }
  if (parsed->mode == capture::TriggerMode::External && triggerActivation_->count() > 0)
    parsed->activation = triggerActivation_->currentText().toStdString();
  controller_->requestTrigger(*parsed);
}

void CameraPage::onAutoExposure() {
  const SourceSnapshot s = controller_->snapshot();
  if (!s.autoExposure) {
    if (autoExposure_->isChecked() && s.live) {
      // Refused (a source without an exposure control; the error names it): the box goes off.
      const QSignalBlocker block(autoExposure_);
      autoExposure_->setChecked(false);
    }
    autoExposureStatus_->setText(autoExposure_->isChecked() ? "waits for the live view" : "");
    return;
  }
  const capture::AutoExposureReport& r = s.autoExposureReport;
  QString state = QString::fromUtf8(capture::toString(r.state).data());
  if (r.settled()) state += QString(" after %1 frames").arg(r.framesNeeded);
  autoExposureStatus_->setText(QString("%1 · %2 µs · %3 dB · peak %4 of full scale")
                                   .arg(state)
                                   .arg(r.setting.exposureUs, 0, 'f', 0)
                                   .arg(r.setting.gainDb, 0, 'f', 1)
                                   .arg(r.peak, 0, 'f', 2));
  // The controls show what it set.
  if (exposure_->isEnabled()) exposure_->setValue(s.info.exposureUs);
  if (gain_->isEnabled()) gain_->setValue(s.info.gainDb);
}

void CameraPage::applyControls() {
  ControlValues v;
  if (exposure_->isEnabled()) v.exposureUs = exposure_->value();
  if (gain_->isEnabled()) v.gainDb = gain_->value();
  if (frameRate_->isEnabled()) v.frameRate = frameRate_->value();
  if (roi_[0]->isEnabled() && roi_[2]->value() > 0 && roi_[3]->value() > 0)
    v.roi = capture::Roi{roi_[0]->value(), roi_[1]->value(), roi_[2]->value(), roi_[3]->value()};
  if (pixelFormat_->isEnabled()) v.pixelFormat = pixelFormat_->currentText().toStdString();
  if (binning_->isEnabled())
    if (auto b = capture::parsePixelFactor(binning_->currentText().toStdString(), "binning")) v.binning = *b;
  if (decimation_->isEnabled())
    if (auto d = capture::parsePixelFactor(decimation_->currentText().toStdString(), "decimation")) v.decimation = *d;
  // A new binning or decimation moves the region itself (same place on the sensor, new pixels):
  // the ROI boxes, in the old pixels, are sent only when they were edited.
  const capture::SourceInfo now = controller_->snapshot().info;
  const bool factorsChange =
      (v.binning && !(*v.binning == now.binning)) || (v.decimation && !(*v.decimation == now.decimation));
  if (factorsChange && v.roi && *v.roi == now.roi) v.roi.reset();
  controller_->requestControls(v);
}

void CameraPage::updateRange() {
  DisplayRange r;
  r.autoStretch = autoStretch_->isChecked();
  r.low = low_->value();
  r.high = high_->value();
  r.markSaturated = markSaturated_->isChecked();
  low_->setEnabled(!r.autoStretch);
  high_->setEnabled(!r.autoStretch);
  preview_->setRange(r);
}

void CameraPage::onFrameReady() {
  DisplayFrame f = preview_->latest();
  if (f.image.isNull()) return;
  ++shown_;
  view_->setImage(f.image, f.raw);
  histogram_->setHistogram(std::move(f.histogram), f.low, f.high, f.bitDepth);
  if (autoStretch_->isChecked()) {
    const QSignalBlocker b1(low_), b2(high_);
    low_->setValue(f.low);
    high_->setValue(f.high);
  }
  view_->setTitle(
      QString("frame %1 · range %2–%3 · %4 saturated").arg(f.frameId).arg(f.low).arg(f.high).arg(f.saturated));
}

void CameraPage::onStats() {
  const SourceSnapshot s = controller_->snapshot();
  if (s.recording) return;
  QString text = QString("%1 fps · received %2\ndropped %3 · incomplete %4")
                     .arg(s.fps, 0, 'f', 1)
                     .arg(s.stats.received)
                     .arg(s.stats.dropped())
                     .arg(s.stats.incomplete);
  if (s.info.trigger.mode == capture::TriggerMode::Software)
    text += QString("\ntriggers sent %1 · frames %2 · missed %3")
                .arg(s.triggers.sent)
                .arg(s.triggers.answered)
                .arg(s.triggers.missed);
  counters_->setText(text);
}

void CameraPage::startRecording() {
  if (recording_) return;
  if (uri_.isEmpty()) {
    emit errorOccurred("record: no source is open (pick one in the device list)");
    return;
  }
  QString name = name_->text().trimmed();
  if (name.isEmpty()) {
    emit errorOccurred("record: the name is empty");
    return;
  }
  if (!name.endsWith(".flrec")) name += ".flrec";
  const QString folder = folder_->text().trimmed();
  if (!QDir().mkpath(folder)) {
    emit errorOccurred(folder + ": cannot create the recordings folder");
    return;
  }
  capture::RecordSettings s;
  s.source = uri_.toStdString();
  s.out = QDir(folder).filePath(name).toStdString();
  s.frames = static_cast<uint64_t>(frames_->value());
  if (s.frames == 0) s.seconds = 24.0 * 3600.0;  // until Stop
  s.keepIncomplete = keepIncomplete_->isChecked();
  const SourceSnapshot snap = controller_->snapshot();
  // The format and controls shown here: the controller applies any the source does not stream
  // with yet before the recorder joins it (the source is never reopened).
  if (pixelFormat_->isEnabled() && !pixelFormat_->currentText().isEmpty())
    s.pixelFormat = pixelFormat_->currentText().toStdString();
  // Under auto exposure the recording takes the setting it has found (shown with a lag).
  const bool manual = !autoExposure_->isChecked();
  if (manual && exposure_->isEnabled() && std::abs(exposure_->value() - snap.info.exposureUs) > 0.5)
    s.exposureUs = exposure_->value();
  if (manual && gain_->isEnabled() && std::abs(gain_->value() - snap.info.gainDb) > 1e-3) s.gainDb = gain_->value();
  if (frameRate_->isEnabled() && std::abs(frameRate_->value() - snap.info.fps) > 1e-3) s.fps = frameRate_->value();
  if (binning_->isEnabled())
    if (auto b = capture::parsePixelFactor(binning_->currentText().toStdString(), "binning");
        b && !(*b == snap.info.binning))
      s.binning = *b;
  if (decimation_->isEnabled())
    if (auto d = capture::parsePixelFactor(decimation_->currentText().toStdString(), "decimation");
        d && !(*d == snap.info.decimation))
      s.decimation = *d;
  if (!session_.dark().isEmpty()) s.calibration = session_.dark().toStdString();
  // Software trigger: the recorder sends the triggers, at the Record rate.
  if (trigger_.mode == capture::TriggerMode::Software) s.triggerRate = triggerRate_->value();
  if (Status st = s.check(); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return;
  }
  capture::TakeSettings takes;
  takes.takes = static_cast<uint64_t>(takes_->value());
  takes.intervalS = interval_->value();
  if (takes.takes > 1) {
    // Every take's name before the first: none is replaced.
    if (Status st = capture::checkTakeOutputs(s, takes); !st) {
      emit errorOccurred(QString::fromStdString(st.error()));
      return;
    }
  }
  recording_ = true;
  recordingPath_ = QString::fromStdString(takes.takes > 1 ? capture::takeName(s.out, 1, takes.takes) : s.out);
  recordClock_.start();
  recordStatus_->setText("Starting…");
  updateButtons();
  controller_->requestRecord(s, takes);
}

void CameraPage::stopRecording() {
  if (recording_) controller_->cancelRecord();
}

void CameraPage::toggleRecording() {
  if (recording_)
    stopRecording();
  else
    startRecording();
}

void CameraPage::onRecordProgress() {
  const SourceSnapshot s = controller_->snapshot();
  const double seconds = recordClock_.elapsed() / 1000.0;
  const double rate = s.record.seconds > 0 ? static_cast<double>(s.record.bytes) / 1e6 / s.record.seconds : 0.0;
  const QString take = s.takes > 0 ? QString("take %1 of %2 · ").arg(s.take).arg(s.takes) : QString();
  recordStatus_->setText(QString("● %1%2 s · %3 frames · %4 MB/s")
                             .arg(take)
                             .arg(seconds, 0, 'f', 1)
                             .arg(s.record.written)
                             .arg(rate, 0, 'f', 1));
  QString text = QString("received %1\ndropped %2 (recorder %3) · incomplete %4")
                     .arg(s.stats.received)
                     .arg(s.stats.dropped() + s.record.recorderDrops + s.record.triggers.missed)
                     .arg(s.record.recorderDrops)
                     .arg(s.stats.incomplete);
  if (s.record.trigger.mode == capture::TriggerMode::Software)
    text += QString("\ntriggers sent %1 · frames %2 · missed %3")
                .arg(s.record.triggers.sent)
                .arg(s.record.triggers.answered)
                .arg(s.record.triggers.missed);
  counters_->setText(text);
}

void CameraPage::onRecordFinished(bool ok, const QString& finished) {
  QString text = finished;
  recording_ = false;
  const SourceSnapshot s = controller_->snapshot();
  QString rate;
  if (s.record.measuredFps > 0) {
    rate = QString(" · %1 fps measured").arg(s.record.measuredFps, 0, 'f', 1);
    if (s.record.rateShort()) rate += QString(" (%1 asked)").arg(s.record.requestedFps, 0, 'g', 4);
  }
  recordStatus_->setText(QString("%1 · %2 frames in %3 s%4")
                             .arg(ok ? "Done" : "Stopped")
                             .arg(s.record.written)
                             .arg(s.record.seconds, 0, 'f', 1)
                             .arg(rate));
  if (ok && s.record.rateShort())
    text += QString(" — the camera delivered %1 fps, below 95 % of the %2 fps asked")
                .arg(s.record.measuredFps, 0, 'f', 1)
                .arg(s.record.requestedFps, 0, 'g', 4);
  if (s.takes > 0) {
    lastTakes_.clear();
    for (const auto& out : s.takeOuts) lastTakes_ << QString::fromStdString(out);
    if (!lastTakes_.isEmpty()) recordingPath_ = lastTakes_.back();
    recordStatus_->setText(QString("%1 · %2 of %3 takes · the last %4 frames in %5 s")
                               .arg(ok ? "Done" : "Stopped")
                               .arg(lastTakes_.size())
                               .arg(s.takes)
                               .arg(s.record.written)
                               .arg(s.record.seconds, 0, 'f', 1));
  }
  if (s.record.written > 0) {
    lastRecording_ = recordingPath_;
    session_.setRecording(recordingPath_);
  }
  updateButtons();
  if (ok)
    emit message(text);
  else
    emit errorOccurred(text);
  emit recordingFinished(ok && s.record.written > 0, recordingPath_);
}

QString CameraPage::snapshot() {
  const capture::Frame f = preview_->latestRaw();
  if (f.image.empty()) {
    emit errorOccurred("snapshot: no frame has arrived yet");
    return {};
  }
  const QString folder = folder_->text().trimmed();
  QDir().mkpath(folder);
  const QString path = QDir(folder).filePath(
      QString("snapshot-%1-%2.png").arg(QDateTime::currentDateTime().toString("yyyyMMdd-hhmmss")).arg(f.info.frameId));
  if (auto st = capture::writePng(path.toStdString(), f.image); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return {};
  }
  emit message("saved " + path);
  return path;
}

void CameraPage::updateButtons() {
  const QSignalBlocker block(liveButton_);
  liveButton_->setChecked(live_);
  liveButton_->setText(live_ ? "Pause" : "Live");
  liveButton_->setEnabled(!recording_);
  recordButton_->setText(recording_ ? "Stop" : "Record");
  devices_->setEnabled(!recording_);
  replayButton_->setEnabled(!recording_);
  features_->setEditable(!recording_);  // a set would wait for the recording's end
  takes_->setEnabled(!recording_);
  interval_->setEnabled(!recording_);
  const bool software = trigger_.mode == capture::TriggerMode::Software;
  triggerMode_->setEnabled(!recording_ && triggerMode_->count() > 1);
  triggerActivation_->setEnabled(!recording_ && trigger_.mode == capture::TriggerMode::External &&
                                 triggerActivation_->count() > 0);
  triggerRate_->setEnabled(software && !recording_);
  softwareTrigger_->setEnabled(software && live_ && !recording_);  // while recording, the recorder triggers
}

void CameraPage::setRecordFolder(const QString& folder) { folder_->setText(folder); }
void CameraPage::setRecordName(const QString& name) { name_->setText(name); }
void CameraPage::setRecordFrames(int frames) { frames_->setValue(frames); }
void CameraPage::setRecordTakes(int takes, double intervalS) {
  takes_->setValue(takes);
  interval_->setValue(intervalS);
}

void CameraPage::saveSettings(QSettings& settings) const {
  settings.setValue("camera/lastSource", uri_);
  settings.setValue("camera/exposureUs", exposure_->value());
  settings.setValue("camera/gainDb", gain_->value());
  settings.setValue("camera/frameRate", frameRate_->value());
  settings.setValue("camera/autoStretch", autoStretch_->isChecked());
  settings.setValue("camera/low", low_->value());
  settings.setValue("camera/high", high_->value());
  settings.setValue("folders/recordings", folder_->text());
  settings.setValue("camera/recordName", name_->text());
  settings.setValue("camera/recordFrames", frames_->value());
  settings.setValue("camera/keepIncomplete", keepIncomplete_->isChecked());
  settings.setValue("camera/autoExposureTargetPercent", autoExposureTarget_->value());
}

void CameraPage::loadSettings(const QSettings& settings) {
  pendingDefault_ = settings.value("camera/lastSource").toString();
  if (pendingDefault_.startsWith("replay:") && !QFileInfo::exists(pendingDefault_.mid(7))) pendingDefault_.clear();
  exposure_->setValue(settings.value("camera/exposureUs", exposure_->value()).toDouble());
  gain_->setValue(settings.value("camera/gainDb", gain_->value()).toDouble());
  frameRate_->setValue(settings.value("camera/frameRate", frameRate_->value()).toDouble());
  autoStretch_->setChecked(settings.value("camera/autoStretch", true).toBool());
  high_->setValue(settings.value("camera/high", 4095).toInt());
  low_->setValue(settings.value("camera/low", 0).toInt());
  folder_->setText(settings.value("folders/recordings", folder_->text()).toString());
  name_->setText(settings.value("camera/recordName", name_->text()).toString());
  frames_->setValue(settings.value("camera/recordFrames", frames_->value()).toInt());
  keepIncomplete_->setChecked(settings.value("camera/keepIncomplete", true).toBool());
  autoExposureTarget_->setValue(settings.value("camera/autoExposureTargetPercent", 85).toInt());
  updateRange();
}

}  // namespace flame::gui
