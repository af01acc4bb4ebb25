// SourceController: the control thread between the studio and a CaptureSource (open, live, record, darks).
#include "gui/SourceController.h"

#include <chrono>

#include <QMetaObject>
#include <QTimer>

#include "calibration/DarkFile.h"

namespace flame::gui {

namespace {

// The frames the camera produced: received, or lost on the way (each answers a trigger).
uint64_t produced(const capture::SourceStats& s) { return s.received + s.dropped(); }

int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

SourceController::SourceController(capture::LatestFrameConsumer& preview) : preview_(preview) {
  thread_.setObjectName("source-control");
  moveToThread(&thread_);
  thread_.start();
  post([this] {
    statsTimer_ = new QTimer(this);
    statsTimer_->setInterval(250);
    connect(statsTimer_, &QTimer::timeout, this, &SourceController::sampleStats);
    statsTimer_->start();
  });
}

SourceController::~SourceController() {
  cancel_ = true;
  // Close on the control thread (the source's contract), then let the thread go.
  QMetaObject::invokeMethod(
      this,
      [this] {
        doClose();
        delete statsTimer_;
        statsTimer_ = nullptr;
      },
      Qt::BlockingQueuedConnection);
  thread_.quit();
  thread_.wait();
}

void SourceController::post(std::function<void()> work) {
  QMetaObject::invokeMethod(this, std::move(work), Qt::QueuedConnection);
}

SourceSnapshot SourceController::snapshot() const {
  std::lock_guard lock(mutex_);
  return snap_;
}

std::shared_ptr<const calibration::MasterDark> SourceController::lastDark() const {
  std::lock_guard lock(mutex_);
  return dark_;
}

void SourceController::requestDevices() {
  post([this] {
    std::vector<std::string> notes;
    auto devices = capture::listDevices(&notes);
    {
      std::lock_guard lock(mutex_);
      snap_.devices = std::move(devices);
      snap_.deviceNotes = std::move(notes);
    }
    emit devicesListed();
  });
}

void SourceController::requestOpen(const QString& uri, bool live) {
  post([this, u = uri.toStdString(), live] {
    doOpen(u);
    if (live && source_) doLive(true);
    readFeatures();  // after the live view started: a camera's round trips do not delay its first frame
  });
}

FeatureTree SourceController::featureTree() const {
  std::lock_guard lock(mutex_);
  return features_;
}

void SourceController::readFeatures() {
  FeatureTree tree;
  if (!source_) {
    tree.error = "no source is open";
  } else if (auto read = source_->features(); read) {
    tree.features = std::move(*read);
  } else {
    tree.error = read.error();
  }
  {
    std::lock_guard lock(mutex_);
    tree.generation = features_.generation + 1;
    features_ = std::move(tree);
  }
  emit featuresChanged();
}

void SourceController::requestSetFeature(const QString& name, const QString& value) {
  post([this, name, value] {
    if (!source_) {
      emit featureSet(name, false, "features: no source is open, " + name + " cannot be set");
      return;
    }
    const std::string n = name.toStdString();
    bool command = false;
    {
      std::lock_guard lock(mutex_);
      const capture::Feature* known = capture::findFeature(features_.features, n);
      command = known != nullptr && known->type == capture::FeatureType::Command;
    }
    const bool pause = acquisition_ != nullptr && !command;
    if (pause) doLive(false);
    auto set = source_->setFeature(n, value.toStdString());
    if (pause) doLive(true);
    {
      std::lock_guard lock(mutex_);
      snap_.info = source_->info();
      snap_.caps = source_->capabilities();
    }
    if (set)
      emit featureSet(name, true, QString::fromStdString(set->value));
    else
      emit featureSet(name, false, QString::fromStdString(set.error()));
    emit infoChanged();
    readFeatures();
  });
}

void SourceController::requestLive(bool on) {
  post([this, on] { doLive(on); });
}

void SourceController::requestAutoExposure(bool on, double target, const QString& dark) {
  post([this, on, target, dark = dark.toStdString()] {
    autoExposureWanted_ = on;
    autoExposureTarget_ = target;
    autoExposureDark_ = dark;
    if (on && acquisition_) {
      startAutoExposure();
    } else if (!on) {
      stopAutoExposure();
    }
    {
      std::lock_guard lock(mutex_);
      snap_.autoExposure = autoExposure_ != nullptr;
      if (autoExposure_) snap_.autoExposureReport = autoExposure_->report();
    }
    emit autoExposureChanged();
  });
}

void SourceController::startAutoExposure() {
  stopAutoExposure();
  capture::AutoExposureOptions base;
  base.target = autoExposureTarget_;
  auto options = capture::autoExposureOptionsFor(*source_, base);
  if (!options) {
    autoExposureWanted_ = false;
    emit failed(QString::fromStdString(options.error()));
    return;
  }
  cv::Mat hot;
  if (!autoExposureDark_.empty()) {
    auto dark = calibration::loadDark(autoExposureDark_);
    const capture::SourceInfo info = source_->info();
    std::string why;
    if (!dark) {
      why = dark.error();
    } else if (dark->hotMask.cols != info.width || dark->hotMask.rows != info.height) {
      why = autoExposureDark_ + ": its hot-pixel map is " + std::to_string(dark->hotMask.cols) + "x" +
            std::to_string(dark->hotMask.rows) + ", " + uri_ + " sends " + std::to_string(info.width) + "x" +
            std::to_string(info.height) + " frames";
    } else {
      hot = dark->hotMask;
    }
    if (!why.empty()) {
      autoExposureWanted_ = false;
      emit failed(QString::fromStdString("auto exposure: " + why));
      return;
    }
  }
  autoExposure_ = std::make_unique<capture::AutoExposureConsumer>(*options, hot);
  // The worker's news reaches this thread as an event; the proposal is applied here.
  autoExposure_->setNotify([this] { post([this] { applyAutoExposure(); }); });
  autoExposure_->start(*source_);
  acquisition_->addConsumer(*autoExposure_);
}

void SourceController::stopAutoExposure() {
  if (!autoExposure_) return;
  if (acquisition_) acquisition_->removeConsumer(*autoExposure_);
  autoExposure_->stop();
  autoExposure_.reset();
  std::lock_guard lock(mutex_);
  snap_.autoExposure = false;
}

void SourceController::applyAutoExposure() {
  if (!autoExposure_ || !source_) return;
  auto applied = autoExposure_->applyPending(*source_);
  {
    std::lock_guard lock(mutex_);
    snap_.autoExposure = true;
    snap_.autoExposureReport = autoExposure_->report();
    snap_.info = source_->info();
  }
  if (!applied) emit failed(QString::fromStdString(applied.error()));
  emit autoExposureChanged();
}

void SourceController::doClose() {
  stopAutoExposure();
  if (acquisition_) acquisition_->stop();
  acquisition_.reset();
  if (drain_) drain_();
  source_.reset();
  std::lock_guard lock(mutex_);
  snap_.open = false;
  snap_.live = false;
}

void SourceController::setLive(bool live) {
  {
    std::lock_guard lock(mutex_);
    snap_.live = live;
  }
  emit liveChanged(live);
}

void SourceController::doOpen(const std::string& uri) {
  const bool wasLive = acquisition_ != nullptr;
  doClose();
  if (wasLive) emit liveChanged(false);
  capture::SourceOptions options;
  options.loop = true;  // a replay keeps the preview going
  auto source = capture::openSource(uri, options);
  if (!source) {
    emit failed(QString::fromStdString(source.error()));
    return;
  }
  source_ = std::move(*source);
  uri_ = uri;
  {
    std::lock_guard lock(mutex_);
    snap_.open = true;
    snap_.info = source_->info();
    snap_.caps = source_->capabilities();
    snap_.stats = {};
    snap_.fps = 0.0;
  }
  emit opened(QString::fromStdString(uri));
}

void SourceController::doLive(bool on) {
  if (!on) {
    stopAutoExposure();
    if (acquisition_) acquisition_->stop();
    acquisition_.reset();
    setLive(false);
    return;
  }
  if (acquisition_) return;
  if (!source_) {
    emit failed("live view: no source is open (pick one in the device list)");
    return;
  }
  endedBySource_ = false;
  acquisition_ = std::make_unique<capture::Acquisition>(*source_);
  acquisition_->addConsumer(preview_);
  if (Status st = acquisition_->start(); !st) {
    acquisition_.reset();
    emit failed(QString::fromStdString(st.error()));
    return;
  }
  lastReceived_ = source_->stats().received;
  lastSampleNs_ = nowNs();
  ledger_.reset(produced(source_->stats()));
  {
    std::lock_guard lock(mutex_);
    snap_.triggers = ledger_.counts();
  }
  if (autoExposureWanted_) startAutoExposure();
  setLive(true);
}

void SourceController::sampleStats() {
  if (!source_) return;
  const capture::SourceStats stats = source_->stats();
  const int64_t t = nowNs();
  double fps = 0.0;
  if (lastSampleNs_ > 0 && t > lastSampleNs_ && stats.received >= lastReceived_)
    fps = static_cast<double>(stats.received - lastReceived_) * 1e9 / static_cast<double>(t - lastSampleNs_);
  lastReceived_ = stats.received;
  lastSampleNs_ = t;
  if (acquisition_) ledger_.update(produced(stats));
  {
    std::lock_guard lock(mutex_);
    snap_.triggers = ledger_.counts();
    snap_.stats = stats;
    snap_.fps = acquisition_ ? fps : 0.0;
    snap_.info = source_->info();
    if (autoExposure_) snap_.autoExposureReport = autoExposure_->report();  // its frame counts, while it holds
  }
  // A source that ended by itself (camera lost, a replay without loop) is reported once.
  if (acquisition_ && !source_->running() && !endedBySource_.exchange(true)) {
    Status why = acquisition_->wait(0, 0.001);
    stopAutoExposure();
    acquisition_->stop();
    acquisition_.reset();
    setLive(false);
    if (!why) emit failed(QString::fromStdString(why.error()));
  }
  emit statsChanged();
}

void SourceController::requestControls(const ControlValues& values) {
  post([this, values] {
    if (!source_) {
      emit failed("controls: no source is open");
      return;
    }
    const bool wasLive = acquisition_ != nullptr;
    if (wasLive) doLive(false);  // setters apply while the source is stopped
    Status st;
    if (values.pixelFormat.size() && values.pixelFormat != source_->info().pixelFormat)
      st = source_->setPixelFormat(values.pixelFormat);
    if (st && values.binning && !(*values.binning == source_->info().binning))
      st = source_->setBinning(*values.binning);
    if (st && values.decimation && !(*values.decimation == source_->info().decimation))
      st = source_->setDecimation(*values.decimation);
    if (st && values.roi) st = source_->setRoi(*values.roi);
    if (st && values.frameRate) st = source_->setFrameRate(*values.frameRate);
    if (st && values.exposureUs) st = source_->setExposureUs(*values.exposureUs);
    if (st && values.gainDb) st = source_->setGainDb(*values.gainDb);
    {
      std::lock_guard lock(mutex_);
      snap_.info = source_->info();
    }
    if (!st) emit failed(QString::fromStdString(st.error()));
    emit opened(QString::fromStdString(uri_));
    if (wasLive) doLive(true);
    readFeatures();
  });
}

void SourceController::requestTrigger(const capture::TriggerSettings& trigger) {
  post([this, trigger] {
    if (!source_) {
      emit failed("trigger: no source is open");
      return;
    }
    const bool wasLive = acquisition_ != nullptr;
    if (wasLive) doLive(false);  // the trigger applies while the source is stopped
    Status st = source_->setTrigger(trigger);
    {
      std::lock_guard lock(mutex_);
      snap_.info = source_->info();
      snap_.caps = source_->capabilities();
    }
    if (!st) emit failed(QString::fromStdString(st.error()));
    emit infoChanged();
    if (wasLive) doLive(true);
    readFeatures();
  });
}

void SourceController::requestSoftwareTrigger() {
  post([this] {
    if (!source_ || !acquisition_) {
      emit failed("trigger: start the live view first (the triggered frame arrives on the stream)");
      return;
    }
    if (Status st = source_->softwareTrigger(); !st) {
      emit failed(QString::fromStdString(st.error()));
      return;
    }
    ledger_.sent();
    ledger_.update(produced(source_->stats()));
    {
      std::lock_guard lock(mutex_);
      snap_.triggers = ledger_.counts();
    }
    emit statsChanged();
  });
}

void SourceController::requestRecord(const capture::RecordSettings& settings, const capture::TakeSettings& takes) {
  cancel_ = false;
  {
    std::lock_guard lock(mutex_);
    snap_.recording = true;
    snap_.record = {};
    snap_.take = 0;
    snap_.takes = takes.takes > 1 ? takes.takes : 0;
    snap_.takeOuts.clear();
  }
  post([this, settings, takes] { doRecord(settings, takes); });
}

void SourceController::doRecord(capture::RecordSettings settings, capture::TakeSettings takes) {
  auto finish = [this](bool ok, const QString& message) {
    {
      std::lock_guard lock(mutex_);
      snap_.recording = false;
    }
    emit recordFinished(ok, message);
  };
  if (!source_ && !settings.source.empty()) doOpen(settings.source);
  if (!source_) {
    finish(false, "record: no source is open (pick one in the device list)");
    return;
  }
  // Controls the recording asks for that the source does not stream with: applied first, with the
  // live view paused while the source is stopped (the only time setters apply).
  if (!capture::checkStreamingControls(*source_, settings)) {
    const bool wasLive = acquisition_ != nullptr;
    if (wasLive) doLive(false);
    Status st = capture::applyControls(*source_, settings);
    {
      std::lock_guard lock(mutex_);
      snap_.info = source_->info();
    }
    emit opened(QString::fromStdString(uri_));
    if (wasLive) doLive(true);
    readFeatures();
    if (!st) {
      finish(false, QString::fromStdString(st.error()));
      return;
    }
  }
  // The source has them now, as it applied them (a device may round a value).
  settings.pixelFormat.clear();
  settings.binning.reset();
  settings.decimation.reset();
  settings.roi.reset();
  settings.fps.reset();
  settings.exposureUs.reset();
  settings.gainDb.reset();
  if (settings.source.empty()) settings.source = uri_;

  const bool live = acquisition_ != nullptr;
  capture::RecordHooks hooks;
  if (!live) hooks.consumers = {&preview_};  // live, the preview is a consumer already
  hooks.cancel = &cancel_;
  hooks.progress = [this](const capture::RecordSummary& s) {
    {
      std::lock_guard lock(mutex_);
      snap_.record = s;
      snap_.stats = s.sourceStats;
    }
    emit recordProgress();
  };
  if (!live) setLive(true);  // the recording feeds the preview
  Result<capture::RecordSummary> result = fail("record: no take was recorded");
  std::optional<capture::TakesSummary> run;
  if (takes.takes > 1) {
    capture::TakeEvents events;
    events.starting = [this](uint64_t k, uint64_t, const std::string&) {
      {
        std::lock_guard lock(mutex_);
        snap_.take = k;
        snap_.record = {};
      }
      emit recordProgress();
    };
    events.finished = [this, &settings, &takes](uint64_t k, uint64_t, const capture::RecordSummary& s) {
      std::lock_guard lock(mutex_);
      snap_.record = s;
      snap_.takeOuts.push_back(capture::takeName(settings.out, k, takes.takes));
    };
    auto taken = capture::recordTakes(*source_, acquisition_.get(), settings, takes, hooks, events);
    if (taken) {
      run = *taken;
      if (!taken->takes.empty()) result = taken->takes.back();
      if (!taken->ended) result = Error{taken->ended.error()};
    } else {
      result = std::move(taken).takeError();
    }
  } else {
    result = capture::record(*source_, acquisition_.get(), settings, hooks);
  }
  if (!live) setLive(false);
  // The stats timer could not sample while the recording held this thread: start its rate afresh.
  lastReceived_ = source_->stats().received;
  lastSampleNs_ = nowNs();
  {
    std::lock_guard lock(mutex_);
    if (result) snap_.record = *result;
    snap_.stats = source_->stats();
  }
  if (run) {
    uint64_t frames = 0;
    for (const auto& t : run->takes) frames += t.written;
    const QString done = QString("recorded %1 of %2 takes (%3 frames) into %4 …")
                             .arg(run->takes.size())
                             .arg(run->asked)
                             .arg(frames)
                             .arg(QString::fromStdString(capture::takeName(settings.out, 1, run->asked)));
    if (!run->ended)
      finish(false, QString::fromStdString(run->ended.error()));
    else
      finish(true, done + (run->cancelled ? " (stopped: no further takes)" : ""));
  } else if (!result) {
    finish(false, QString::fromStdString(result.error()));
  } else if (!result->ended) {
    finish(false, QString::fromStdString(result->ended.error() + " (the recording holds the " +
                                         std::to_string(result->written) + " frames written before)"));
  } else {
    finish(true, QString("recorded %1 frames into %2").arg(result->written).arg(QString::fromStdString(settings.out)));
  }
}

void SourceController::requestDark(std::size_t frames, const calibration::DarkBuilderOptions& options) {
  post([this, frames, options] {
    if (!source_) {
      emit darkFinished(false, "dark frames: no source is open (pick one on the Camera page)");
      return;
    }
    const bool wasLive = acquisition_ != nullptr;
    if (wasLive) doLive(false);
    auto dark = calibration::DarkBuilder::fromSource(*source_, frames, options, 60.0);
    if (wasLive) doLive(true);
    if (!dark) {
      emit darkFinished(false, QString::fromStdString(dark.error()));
      return;
    }
    {
      std::lock_guard lock(mutex_);
      dark_ = std::make_shared<calibration::MasterDark>(std::move(*dark));
    }
    emit darkFinished(true, QString("captured a dark of %1 frames").arg(frames));
  });
}

}  // namespace flame::gui
