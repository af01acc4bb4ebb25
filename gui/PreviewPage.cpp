// PreviewPage: real-time side by side of the recording, model::FlameModel's reconstruction of it and a synthesized
// flame.
#include "gui/PreviewPage.h"

#include <algorithm>
#include <chrono>

#include <QComboBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QMetaObject>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QSlider>
#include <QSplitter>
#include <QStandardItemModel>
#include <QTimer>
#include <QVBoxLayout>

#include <opencv2/core.hpp>

#include "core/model/HeldOut.h"
#include "core/model/ModelFile.h"
#include "core/model/ModelInput.h"
#include "core/model/Reconstructor.h"
#include "core/model/ReportSession.h"
#include "core/synthesis/SynthesisSession.h"
#include "core/synthesis/Synthesizer.h"
#include "gui/BackgroundJob.h"
#include "gui/DisplayMapper.h"
#include "gui/FrameView.h"
#include "gui/RealismView.h"
#include "gui/StudioSession.h"

namespace flame::gui {

namespace {

constexpr char kLutItem[] = "LUT file…";
constexpr char kLearnedItem[] = "learned";

QSlider* percentSlider(int low, int high, int value) {
  auto* s = new QSlider(Qt::Horizontal);
  s->setRange(low, high);
  s->setValue(value);
  return s;
}

QImage rgbToImage(const cv::Mat& rgb) {
  return QImage(rgb.data, rgb.cols, rgb.rows, static_cast<qsizetype>(rgb.step), QImage::Format_RGB888).copy();
}

}  // namespace

PreviewPage::PreviewPage(StudioSession& session, QWidget* parent) : QWidget(parent), session_(session) {
  slot_ = std::make_shared<Slot>();
  input_ = new FrameView;
  input_->setTitle("input (replayed)");
  input_->setPlaceholder("Fit a model on the Fit & learn page, then press Play (Space).");
  reconstruction_ = new FrameView;
  reconstruction_->setTitle("reconstruction");
  synthesized_ = new FrameView;
  synthesized_->setObjectName("synthesized");
  synthesized_->setTitle("synthesized");
  synthesized_->setPlaceholder("Learn dynamics on the Fit & learn page,\nthen press Play (Space).");
  auto* views = new QHBoxLayout;
  views->addWidget(input_);
  views->addWidget(reconstruction_);
  views->addWidget(synthesized_);

  slot_->colormap = std::make_shared<const synthesis::Colormap>(*synthesis::Colormap::named("flame"));
  auto* controls = new QGroupBox("Synthesis");
  auto* form = new QFormLayout(controls);
  // Strength in hundredths of the flame's height ([0, 5]), direction in degrees, the rest in percent.
  windStrength_ = percentSlider(0, 500, 0);
  windDirection_ = percentSlider(-180, 180, 0);
  height_ = percentSlider(25, 300, 100);
  width_ = percentSlider(25, 300, 100);
  intensity_ = percentSlider(10, 300, 100);
  scale_ = percentSlider(25, 300, 100);
  const std::pair<const char*, QSlider*> rows[] = {{"Wind strength", windStrength_},
                                                   {"Wind direction", windDirection_},
                                                   {"Height", height_},
                                                   {"Width", width_},
                                                   {"Intensity", intensity_},
                                                   {"Scale", scale_}};
  for (const auto& [name, slider] : rows) {
    auto* value = new QLabel;
    value->setMinimumWidth(60);
    auto* row = new QHBoxLayout;
    row->addWidget(slider, 1);
    row->addWidget(value);
    form->addRow(name, row);
    auto show = [value, slider = slider, this] {
      if (slider == windStrength_)
        value->setText(QString::number(slider->value() / 100.0, 'f', 2));
      else if (slider == windDirection_)
        value->setText(QString("%1°").arg(slider->value()));
      else
        value->setText(QString("%1 %").arg(slider->value()));
    };
    show();
    connect(slider, &QSlider::valueChanged, this, show);
    connect(slider, &QSlider::valueChanged, this, &PreviewPage::manipulationChanged);
  }
  colormapBox_ = new QComboBox;
  colormapBox_->setObjectName("colormap");
  colormapBox_->addItem(kLearnedItem);
  for (const std::string& name : synthesis::Colormap::names()) colormapBox_->addItem(QString::fromStdString(name));
  colormapBox_->addItem(kLutItem);
  colormapBox_->setCurrentIndex(colormapBox_->findText(colormapSpec_));
  form->addRow("Colour map", colormapBox_);
  connect(colormapBox_, &QComboBox::activated, this, &PreviewPage::colormapChosen);
  modelChanged();
  connect(&session_, &StudioSession::changed, this, &PreviewPage::modelChanged);
  exportButton_ = new QPushButton("Export…");
  exportButton_->setToolTip("Synthesize to an MP4 (.mp4), a recording (.flrec) or a folder of PNGs (any other name)");
  exportProgress_ = new QProgressBar;
  exportProgress_->setVisible(false);
  sideBySideButton_ = new QPushButton("Export side by side…");
  sideBySideButton_->setToolTip(
      "Input | fitted reconstruction | synthesized, one frame per fitted frame, as an MP4 (.mp4) or a folder of PNGs");
  auto* exportRow = new QHBoxLayout;
  exportRow->addWidget(exportButton_);
  exportRow->addWidget(sideBySideButton_);
  exportRow->addWidget(exportProgress_, 1);
  form->addRow(exportRow);
  exportJob_ = new BackgroundJob(this);
  exportDone_ = std::make_shared<std::atomic<uint64_t>>(0);
  exportTotal_ = std::make_shared<std::atomic<uint64_t>>(0);
  exportTimer_ = new QTimer(this);
  exportTimer_->setInterval(100);
  connect(exportTimer_, &QTimer::timeout, this, [this] {
    exportProgress_->setRange(0, static_cast<int>(exportTotal_->load()));
    exportProgress_->setValue(static_cast<int>(exportDone_->load()));
  });
  connect(exportButton_, &QPushButton::clicked, this, &PreviewPage::chooseExport);
  connect(sideBySideButton_, &QPushButton::clicked, this, &PreviewPage::chooseSideBySideExport);

  playButton_ = new QPushButton("Play");
  playButton_->setObjectName("play");
  playButton_->setToolTip("Play or pause (Space)");
  status_ = new QLabel;
  auto* bar = new QHBoxLayout;
  bar->addWidget(playButton_);
  bar->addWidget(status_, 1);

  source_ = new QLabel;
  source_->setObjectName("previewSource");
  source_->setWordWrap(true);
  auto showSource = [this] {
    source_->setText(
        session_.model().isEmpty()
            ? QString("Recording: %1 · no model yet").arg(session_.recording().isEmpty() ? "—" : session_.recording())
            : QString("Model: %1 · recording: %2").arg(session_.model(), session_.recording()));
  };
  connect(&session_, &StudioSession::changed, this, showSource);
  // The model belongs to the recording: a player of the old one stops.
  connect(&session_, &StudioSession::recordingChanged, this, [this] {
    if (playing_) pause();
  });
  showSource();
  // The realism report's plots, from the evaluation the Fit page made after learning (shared by the
  // session), beside the synthesis controls; a splitter gives the panels or the plots more room.
  realism_ = new RealismView(session_);
  auto* realismBox = new QGroupBox("Realism (synthesized against input)");
  auto* realismLayout = new QVBoxLayout(realismBox);
  realismLayout->setContentsMargins(4, 4, 4, 4);
  realismLayout->addWidget(realism_);
  controls->setMaximumWidth(460);
  auto* top = new QWidget;
  auto* topLayout = new QVBoxLayout(top);
  topLayout->setContentsMargins(0, 0, 0, 0);
  topLayout->addWidget(source_);
  topLayout->addLayout(views, 1);
  topLayout->addLayout(bar);
  auto* bottom = new QWidget;
  auto* bottomLayout = new QHBoxLayout(bottom);
  bottomLayout->setContentsMargins(0, 0, 0, 0);
  bottomLayout->addWidget(controls, 0, Qt::AlignTop);
  bottomLayout->addWidget(realismBox, 1);
  auto* splitter = new QSplitter(Qt::Vertical);
  splitter->setChildrenCollapsible(false);
  splitter->addWidget(top);
  splitter->addWidget(bottom);
  splitter->setStretchFactor(0, 1);
  splitter->setStretchFactor(1, 1);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(splitter);

  connect(playButton_, &QPushButton::clicked, this, &PreviewPage::togglePlay);
}

PreviewPage::~PreviewPage() { stopWorker(); }

QString PreviewPage::sourceText() const { return source_->text(); }

void PreviewPage::togglePlay() {
  if (playing_)
    pause();
  else
    play();
}

void PreviewPage::stopWorker() {
  stop_ = true;
  if (worker_.joinable()) worker_.join();
}

void PreviewPage::pause() {
  stopWorker();
  playing_ = false;
  playButton_->setText("Play");
}

void PreviewPage::play() {
  if (playing_) return;
  const std::string modelDir = session_.model().toStdString();
  if (modelDir.empty()) {
    emit errorOccurred("preview: fit a model first (Fit & learn page)");
    return;
  }
  stopWorker();
  stop_ = false;
  auto slot = slot_;
  {
    std::lock_guard lock(slot->mutex);
    slot->error.clear();
    slot->synthNote.clear();
  }
  // The recording the user works on (the model's: the session drops a model with its recording);
  // model.json's paths are only opened inside the model folder (ModelSource::pathOf).
  const std::string recording = session_.recording().toStdString();
  worker_ = std::thread([this, slot, modelDir, recording] {
    // As qcam hands a finished request over: the slot is filled under its mutex and one queued
    // call asks the GUI thread to paint; frames that arrive before it ran are coalesced. The
    // destructor joins this thread first, and Qt drops calls queued for a deleted page.
    auto post = [this, slot] {
      if (!slot->posted.exchange(true))
        QMetaObject::invokeMethod(
            this, [this] { showLatest(); }, Qt::QueuedConnection);
    };
    auto report = [slot, post](std::string e) {
      {
        std::lock_guard lock(slot->mutex);
        slot->error = std::move(e);
      }
      post();
    };
    auto loaded = model::ModelFile::load(modelDir);
    if (!loaded) return report(loaded.error());
    // The Synthesizer refers to the model: it lives here until the worker has dropped the synthesizer.
    auto m = std::make_shared<model::FlameModel>(std::move(*loaded));
    std::shared_ptr<synthesis::Synthesizer> synth;
    auto process = synthesis::processOf(*m, modelDir);
    Status usable = process ? synthesis::Synthesizer::check(*m, *process) : Status(Error{process.error()});
    {
      std::lock_guard lock(slot->mutex);
      if (usable) {
        synth = std::make_shared<synthesis::Synthesizer>(*m, *process, 1);
        synth->setManipulation(slot->manipulation);
        slot->synth = synth;
      } else {
        slot->synthNote = usable.error();
      }
    }
    struct DropSynth {
      std::shared_ptr<Slot> slot;
      ~DropSynth() {
        std::lock_guard lock(slot->mutex);
        slot->synth.reset();
      }
    } dropSynth{slot};
    // The frames the model was fitted on, conditioned as flamectl report conditions them (the
    // model's ROI and dark, hot pixels repaired); fitted frames keep their x. The fitted range is
    // taken from the model, not from the selection file, which may have changed since.
    auto spec = model::ReportSession::inputFor(*m, {recording, {}, {}, m->source().roi});
    if (!spec) return report(spec.error());
    auto input = model::ModelInput::open(*spec);
    if (!input) return report(input.error());
    const std::size_t first = std::min<std::size_t>(m->source().firstIndex, input->stream->size() - 1);
    const std::size_t last = std::clamp<std::size_t>(m->source().lastIndex, first, input->stream->size() - 1);
    model::RangeFrameStream fitted(*input->stream, first, last - first + 1);
    model::Reconstructor recon(*m, fitted, input->conditioner, model::ReportSession::isFittedRecording(*m, *input));
    if (recon.size() == 0) return report(recording + ": no frames to replay");
    model::Reconstruction f;
    cv::Mat synthRgb, synthesized(m->height(), m->width(), CV_16UC1);
    // Paced at the recording's rate (40 fps when the model does not know it).
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / (m->source().fps > 0 ? m->source().fps : 40.0)));
    // One display range for the whole run and all three panels, the exports' --display auto
    // (synthesis::displayFor: the robust peak of the fitted flame's renders).
    // With the learned colour, which was fitted on absolute intensities, the range is absolute, as
    // the exports make it (synthesis::exportColour).
    const synthesis::DisplayMapping stretched = synthesis::displayFor(*m, {});
    synthesis::DisplayMapping absolute;
    absolute.mode = synthesis::DisplayMapping::Mode::Absolute;
    absolute = synthesis::displayFor(*m, absolute);
    auto next = std::chrono::steady_clock::now();
    for (std::size_t i = 0; !stop_; i = i + 1 >= recon.size() ? 0 : i + 1) {
      next += period;
      if (Status st = recon.read(i, f); !st) return report(st.error());
      std::shared_ptr<const synthesis::Colormap> colormap;
      bool learnedColour = false;
      {
        std::lock_guard lock(slot->mutex);
        colormap = slot->colormap;
        learnedColour = slot->absolute;
      }
      const synthesis::DisplayMapping& display = learnedColour ? absolute : stretched;
      const cv::Mat& conditioned = f.conditioned;
      const cv::Mat& rendered = f.rendered;
      QImage a = floatToImage(conditioned, display.low, display.high),
             b = floatToImage(rendered, display.low, display.high);
      const double psnr = f.quality.psnrFlame;
      QImage c;
      if (synth) {
        if (Status st = synth->next(synthesized); !st) return report(modelDir + ": synthesis: " + st.error());
        colormap->apply(synthesized, display.low, display.high, synthRgb);
        c = rgbToImage(synthRgb);
      }
      {
        std::lock_guard lock(slot->mutex);
        slot->input = std::move(a);
        slot->reconstruction = std::move(b);
        slot->synthesized = std::move(c);
        slot->psnr = psnr;
        ++slot->sequence;
      }
      post();
      std::this_thread::sleep_until(next);
    }
  });
  playing_ = true;
  playButton_->setText("Pause");
}

void PreviewPage::showLatest() {
  slot_->posted = false;
  QImage a, b, c;
  double psnr = 0.0;
  std::string error, note;
  uint64_t seq = 0;
  {
    std::lock_guard lock(slot_->mutex);
    seq = slot_->sequence;
    error = slot_->error;
    note = slot_->synthNote;
    if (seq != lastSequence_) {
      a = slot_->input;
      b = slot_->reconstruction;
      c = slot_->synthesized;
      psnr = slot_->psnr;
    }
  }
  if (!error.empty()) {
    pause();
    emit errorOccurred(QString::fromStdString(error));
    return;
  }
  if (seq == lastSequence_) return;
  lastSequence_ = seq;
  ++shown_;
  input_->setImage(a);
  reconstruction_->setImage(b);
  if (!c.isNull()) {
    synthesized_->setImage(c);
    ++synthShown_;
  } else if (!note.empty()) {
    synthesized_->setPlaceholder(QString::fromStdString(note));
  }
  status_->setText(QString("frame %1 · flame PSNR %2 dB").arg(seq).arg(psnr, 0, 'f', 1));
}

synthesis::Manipulation PreviewPage::manipulation() const {
  synthesis::Manipulation m;
  m.windStrength = windStrength_->value() / 100.0;
  m.windDirectionDeg = windDirection_->value();
  m.heightScale = height_->value() / 100.0;
  m.widthScale = width_->value() / 100.0;
  m.intensityScale = intensity_->value() / 100.0;
  m.scale = scale_->value() / 100.0;
  return m;
}

void PreviewPage::setManipulation(const synthesis::Manipulation& m) {
  windStrength_->setValue(static_cast<int>(std::lround(m.windStrength * 100)));
  windDirection_->setValue(static_cast<int>(std::lround(m.windDirectionDeg)));
  height_->setValue(static_cast<int>(std::lround(m.heightScale * 100)));
  width_->setValue(static_cast<int>(std::lround(m.widthScale * 100)));
  intensity_->setValue(static_cast<int>(std::lround(m.intensityScale * 100)));
  scale_->setValue(static_cast<int>(std::lround(m.scale * 100)));
}

void PreviewPage::manipulationChanged() {
  const synthesis::Manipulation m = manipulation();
  std::lock_guard lock(slot_->mutex);
  slot_->manipulation = m;
  if (slot_->synth) slot_->synth->setManipulation(m);
}

bool PreviewPage::setColormap(const QString& nameOrPath) {
  if (!applyColormap(nameOrPath)) return false;
  // Choosing "learned" is choosing the default: each model's learned colour, else flame.
  colormapChosen_ = nameOrPath != kLearnedItem;
  return true;
}

bool PreviewPage::applyColormap(const QString& nameOrPath) {
  const bool learned = nameOrPath == kLearnedItem;
  Result<synthesis::Colormap> colormap = Error{""};
  if (learned) {
    if (!learned_) {
      emit errorOccurred(
          QString(
              "colour map: %1 has no learned colour (fit it on a colour video or image folder); choose flame, gray, "
              "ice or a LUT file")
              .arg(session_.model().isEmpty() ? "the preview's model (none yet)" : session_.model()));
      return false;
    }
    colormap = *learned_;
  } else {
    colormap = synthesis::Colormap::fromSpec(nameOrPath.toStdString());
  }
  if (!colormap) {
    emit errorOccurred(QString::fromStdString(colormap.error()));
    return false;
  }
  colormapSpec_ = nameOrPath;
  const int index = colormapBox_->findText(nameOrPath);
  if (index >= 0) {
    colormapBox_->setCurrentIndex(index);
  } else {
    const int lut = colormapBox_->findText(kLutItem);
    colormapBox_->insertItem(lut, nameOrPath);
    colormapBox_->setCurrentIndex(lut);
  }
  std::lock_guard lock(slot_->mutex);
  slot_->colormap = std::make_shared<const synthesis::Colormap>(std::move(*colormap));
  slot_->absolute = learned;
  return true;
}

void PreviewPage::modelChanged() {
  // Read again at every change of the session: a model fitted again in place may have learned
  // another colour, or none.
  const QString model = session_.model();
  learned_.reset();
  if (!model.isEmpty()) {
    // model.json alone, a few kB; a model that cannot be read is reported when it is played or exported.
    auto description = model::ModelFile::loadDescription(model.toStdString());
    if (description && description->colour())
      learned_ = std::make_shared<const synthesis::Colormap>(synthesis::Colormap::fromTransfer(*description->colour()));
  }
  // The "learned" entry is offered only for a model that has one.
  if (auto* items = qobject_cast<QStandardItemModel*>(colormapBox_->model()))
    if (QStandardItem* item = items->item(colormapBox_->findText(kLearnedItem))) item->setEnabled(learned_ != nullptr);
  if (!colormapChosen_) applyColormap(learned_ ? kLearnedItem : "flame");
}

void PreviewPage::colormapChosen(int index) {
  const QString text = colormapBox_->itemText(index);
  if (text != kLutItem) {
    setColormap(text);
    return;
  }
  const QString path =
      QFileDialog::getOpenFileName(this, "Colour map LUT file", QString(), "LUT files (*.lut *.txt);;All files (*)");
  if (path.isEmpty() || !setColormap(path)) colormapBox_->setCurrentIndex(colormapBox_->findText(colormapSpec_));
}

bool PreviewPage::exporting() const { return exportJob_->busy(); }

void PreviewPage::chooseExport() {
  askAndExport("Export synthesized flame", "MP4 video (*.mp4);;Recording (*.flrec);;PNG folder (*)",
               [this](const QString& path) { exportTo(path, 400); });
}

void PreviewPage::chooseSideBySideExport() {
  askAndExport("Export input | reconstruction | synthesized", "MP4 video (*.mp4);;PNG folder (*)",
               [this](const QString& path) { exportSideBySideTo(path); });
}

void PreviewPage::askAndExport(const QString& title, const QString& filter,
                               const std::function<void(const QString&)>& start) {
  // While an export runs its button cancels it.
  if (exporting()) {
    exportJob_->cancel();
    return;
  }
  const QString path = QFileDialog::getSaveFileName(this, title, QString(), filter);
  if (!path.isEmpty()) start(path);
}

bool PreviewPage::exportTo(const QString& path, uint64_t frames) {
  synthesis::SynthJob job;
  job.frames = frames;
  job.out = path.toStdString();
  job.manipulation = manipulation();
  job.colormap = colormapSpec_.toStdString();
  job.overwrite = true;  // the save dialog has asked already
  if (Status st = job.check(); !st) {
    emit errorOccurred(QString::fromStdString(st.error()));
    return false;
  }
  return startExport(
      path, frames,
      [job](const model::FlameModel& m, const std::string& modelDir, const synthesis::Progress& progress,
            const std::atomic<bool>* cancel) { return synthesis::synthesize(m, modelDir, job, progress, cancel); });
}

bool PreviewPage::exportSideBySideTo(const QString& path) {
  synthesis::SideBySideJob job;
  job.out = path.toStdString();
  job.manipulation = manipulation();
  job.colormap = colormapSpec_.toStdString();
  job.overwrite = true;
  // The user's recording and selection (the model's: the session drops a model with its recording).
  const std::string recording = session_.recording().toStdString();
  const std::string selection = session_.selection().toStdString();
  return startExport(
      path, 0,
      [job, recording, selection](const model::FlameModel& m, const std::string& modelDir,
                                  const synthesis::Progress& progress, const std::atomic<bool>* cancel) -> Status {
        // The frames the model was fitted on, conditioned as they were (selection, the model's dark, ROI).
        synthesis::SideBySideJob j = job;
        auto spec = model::ReportSession::inputFor(
            m, {recording, m.source().selection.empty() ? std::string() : selection, {}, m.source().roi});
        if (!spec) return Error{spec.error()};
        j.input = *spec;
        return synthesis::sideBySide(m, modelDir, j, progress, cancel);
      });
}

bool PreviewPage::startExport(const QString& path, uint64_t frames, ExportWork work) {
  if (exporting()) return false;
  const std::string modelDir = session_.model().toStdString();
  if (modelDir.empty()) {
    emit errorOccurred("export: fit a model and learn its dynamics first (Fit & learn page)");
    return false;
  }
  exportDone_->store(0);
  exportTotal_->store(frames);
  exportProgress_->setVisible(true);
  exportButton_->setText("Cancel export");
  sideBySideButton_->setText("Cancel export");
  exportTimer_->start();
  auto done = exportDone_;
  auto total = exportTotal_;
  const std::atomic<bool>* cancel = &exportJob_->cancelFlag();
  exportJob_->start([this, work, modelDir, done, total, cancel, path]() -> std::function<void()> {
    Status st;
    auto m = model::ModelFile::load(modelDir);
    if (!m)
      st = Error{m.error()};
    else
      st = work(
          *m, modelDir,
          [done, total](uint64_t d, uint64_t t) {
            total->store(t);
            done->store(d);
          },
          cancel);
    const bool cancelled = cancel->load();
    return [this, st, path, cancelled] {
      exportTimer_->stop();
      exportProgress_->setVisible(false);
      exportButton_->setText("Export…");
      sideBySideButton_->setText("Export side by side…");
      if (st) {
        emit message(path + ": exported");
      } else {
        emit errorOccurred(cancelled ? path + ": export cancelled" : QString::fromStdString(st.error()));
      }
      emit exported(static_cast<bool>(st), path);
    };
  });
  return true;
}

void PreviewPage::saveSettings(QSettings& settings) const {
  settings.setValue("preview/windStrength", windStrength_->value());
  settings.setValue("preview/windDirection", windDirection_->value());
  settings.setValue("preview/height", height_->value());
  settings.setValue("preview/width", width_->value());
  settings.setValue("preview/intensity", intensity_->value());
  settings.setValue("preview/scale", scale_->value());
  settings.setValue("preview/colormap", colormapSpec_);
  settings.setValue("preview/colormapChosen", colormapChosen_);
}

void PreviewPage::loadSettings(const QSettings& settings) {
  windStrength_->setValue(settings.value("preview/windStrength", windStrength_->value()).toInt());
  windDirection_->setValue(settings.value("preview/windDirection", windDirection_->value()).toInt());
  height_->setValue(settings.value("preview/height", height_->value()).toInt());
  width_->setValue(settings.value("preview/width", width_->value()).toInt());
  intensity_->setValue(settings.value("preview/intensity", intensity_->value()).toInt());
  scale_->setValue(settings.value("preview/scale", scale_->value()).toInt());
  // The colour map the user chose (a LUT file gone since is reported); "learned", and "flame" as
  // the default for a model without a learned colour, leave the default to each model.
  const QString colormap = settings.value("preview/colormap", colormapSpec_).toString();
  if (colormap == kLearnedItem || !settings.value("preview/colormapChosen", colormap != "flame").toBool()) return;
  setColormap(colormap);
}

}  // namespace flame::gui
