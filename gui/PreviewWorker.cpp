// PreviewWorker: the preview's mapping thread between the capture path and the GUI thread.
#include "gui/PreviewWorker.h"

#include <QMetaObject>
#include <QTimer>

namespace flame::gui {

PreviewWorker::PreviewWorker(capture::LatestFrameConsumer& consumer) : consumer_(consumer) {
  thread_.setObjectName("preview-map");
  moveToThread(&thread_);
  thread_.start();
  QMetaObject::invokeMethod(
      this,
      [this] {
        timer_ = new QTimer(this);
        timer_->setInterval(5);
        connect(timer_, &QTimer::timeout, this, &PreviewWorker::poll);
        timer_->start();
      },
      Qt::QueuedConnection);
}

PreviewWorker::~PreviewWorker() {
  QMetaObject::invokeMethod(
      this,
      [this] {
        delete timer_;
        timer_ = nullptr;
      },
      Qt::BlockingQueuedConnection);
  thread_.quit();
  thread_.wait();
}

void PreviewWorker::setRange(const DisplayRange& range) {
  std::lock_guard lock(mutex_);
  range_ = range;
}

DisplayRange PreviewWorker::range() const {
  std::lock_guard lock(mutex_);
  return range_;
}

DisplayFrame PreviewWorker::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

capture::Frame PreviewWorker::latestRaw() const {
  std::lock_guard lock(mutex_);
  capture::Frame copy;
  copy.info = raw_.info;
  copy.image = raw_.image.clone();
  return copy;
}

void PreviewWorker::drain() {
  std::lock_guard busy(pollMutex_);
  consumer_.take().reset();
}

void PreviewWorker::poll() {
  std::lock_guard busy(pollMutex_);
  capture::FrameRef ref = consumer_.take();
  if (!ref) return;
  DisplayFrame mapped = mapForDisplay(*ref, range());
  capture::Frame raw;
  raw.info = ref->info;
  ref->image.copyTo(raw.image);
  mapped.raw = raw.image;  // shared with raw_, never written after this (latestRaw() clones)
  ref.reset();             // the buffer goes back to the source's pool before the GUI sees anything
  {
    std::lock_guard lock(mutex_);
    latest_ = mapped;
    raw_ = std::move(raw);
  }
  ++mapped_;
  emit frameReady();
}

}  // namespace flame::gui
