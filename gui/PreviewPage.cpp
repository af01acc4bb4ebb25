// PreviewPage: real-time side by side of the recording and model::FlameModel's reconstruction of it.
#include "gui/PreviewPage.h"

#include <chrono>

#include <QComboBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <QTimer>
#include <QVBoxLayout>

#include "calibration/DarkFile.h"
#include "capture/RecordingReader.h"
#include "core/model/FrameConditioner.h"
#include "core/model/ModelFile.h"
#include "core/model/Quality.h"
#include "gui/DisplayMapper.h"
#include "gui/FrameView.h"
#include "gui/StudioSession.h"

namespace flame::gui {

PreviewPage::PreviewPage(StudioSession& session, QWidget* parent) : QWidget(parent), session_(session) {
  slot_ = std::make_shared<Slot>();
  input_ = new FrameView;
  input_->setTitle("input (replayed)");
  input_->setPlaceholder("Fit a model on the Fit & learn page, then press Play (Space).");
  reconstruction_ = new FrameView;
  reconstruction_->setTitle("reconstruction");
  synthesized_ = new FrameView;
  synthesized_->setTitle("synthesized");
  synthesized_->setPlaceholder("Synthesis is not available in this build:\ncore/synthesis (Synthesizer) has not landed yet.");
  auto* views = new QHBoxLayout;
  views->addWidget(input_);
  views->addWidget(reconstruction_);
  views->addWidget(synthesized_);

  auto* controls = new QGroupBox("Synthesis controls (not available in this build)");
  auto* form = new QFormLayout(controls);
  for (const char* name : {"Wind / bend", "Height", "Width", "Intensity", "Scale"}) {
    auto* s = new QSlider(Qt::Horizontal);
    s->setRange(-100, 100);
    s->setEnabled(false);
    form->addRow(name, s);
  }
  auto* colourMap = new QComboBox;
  colourMap->addItem("(colour maps come with core/synthesis)");
  colourMap->setEnabled(false);
  form->addRow("Colour map", colourMap);
  auto* exportButton = new QPushButton("Export…");
  exportButton->setEnabled(false);
  exportButton->setToolTip("MP4, PNG sequence and recording export come with core/synthesis");
  form->addRow(exportButton);

  playButton_ = new QPushButton("Play");
  playButton_->setObjectName("play");
  playButton_->setToolTip("Play or pause (Space)");
  status_ = new QLabel;
  auto* bar = new QHBoxLayout;
  bar->addWidget(playButton_);
  bar->addWidget(status_, 1);

  auto* layout = new QVBoxLayout(this);
  layout->addLayout(views, 1);
  layout->addLayout(bar);
  layout->addWidget(controls);

  paint_ = new QTimer(this);
  paint_->setInterval(25);
  connect(paint_, &QTimer::timeout, this, &PreviewPage::showLatest);
  connect(playButton_, &QPushButton::clicked, this, &PreviewPage::togglePlay);
}

PreviewPage::~PreviewPage() { stopWorker(); }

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
  paint_->stop();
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
  }
  worker_ = std::thread([this, slot, modelDir] {
    auto report = [slot](std::string e) {
      std::lock_guard lock(slot->mutex);
      slot->error = std::move(e);
    };
    auto m = model::ModelFile::load(modelDir);
    if (!m) return report(m.error());
    auto reader = capture::RecordingReader::open(m->source().recording);
    if (!reader) return report(reader.error());
    cv::Mat darkLevel;
    if (!m->source().dark.empty()) {
      auto dark = calibration::loadDark(m->source().dark);
      if (!dark) return report(dark.error());
      darkLevel = dark->level;
    }
    const model::FrameConditioner conditioner(m->source().roi, darkLevel);
    const std::size_t first = m->source().firstIndex;
    const std::size_t last = std::min<std::size_t>(m->source().lastIndex, (*reader)->size() - 1);
    capture::Frame frame;
    cv::Mat conditioned, rendered;
    const double full = static_cast<double>((1 << m->bitDepth()) - 1);
    auto next = std::chrono::steady_clock::now();
    for (std::size_t i = first; !stop_; i = i >= last ? first : i + 1) {
      next += std::chrono::microseconds(25000);  // 40 fps
      if (Status st = (*reader)->read(i, frame); !st) return report(st.error());
      if (Status st = conditioner.apply(frame, conditioned); !st) return report(st.error());
      auto x = m->project(conditioned);
      if (!x) return report(x.error());
      m->render(*x, rendered);
      const double top = std::max(1.0, full * 0.5);
      QImage a = floatToImage(conditioned, 0.0, top), b = floatToImage(rendered, 0.0, top);
      const double psnr = model::measureQuality(conditioned, rendered, m->bitDepth()).psnrFlame;
      {
        std::lock_guard lock(slot->mutex);
        slot->input = std::move(a);
        slot->reconstruction = std::move(b);
        slot->psnr = psnr;
        ++slot->sequence;
      }
      std::this_thread::sleep_until(next);
    }
  });
  playing_ = true;
  playButton_->setText("Pause");
  paint_->start();
}

void PreviewPage::showLatest() {
  QImage a, b;
  double psnr = 0.0;
  std::string error;
  uint64_t seq = 0;
  {
    std::lock_guard lock(slot_->mutex);
    seq = slot_->sequence;
    error = slot_->error;
    if (seq != lastSequence_) {
      a = slot_->input;
      b = slot_->reconstruction;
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
  status_->setText(QString("frame %1 · flame PSNR %2 dB").arg(seq).arg(psnr, 0, 'f', 1));
}

}  // namespace flame::gui
