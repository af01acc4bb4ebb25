// PreviewWorker: takes the newest frame from a LatestFrameConsumer and maps it for display on its own thread.
#pragma once

#include <atomic>
#include <mutex>

#include <QObject>
#include <QThread>
#include <opencv2/core.hpp>

#include "capture/Acquisition.h"
#include "gui/DisplayMapper.h"

class QTimer;

namespace flame::gui {

/// Threading: a timer on the worker's thread polls the consumer every few milliseconds (the
/// source's thread only ever fills the consumer's slot); the 12→8-bit mapping runs there; the
/// GUI thread gets frameReady() (queued) and picks the result up with latest(). Settings may be
/// changed from any thread.
class PreviewWorker : public QObject {
  Q_OBJECT
 public:
  explicit PreviewWorker(capture::LatestFrameConsumer& consumer);
  ~PreviewWorker() override;

  void setRange(const DisplayRange& range);
  DisplayRange range() const;
  /// The newest mapped frame (any thread).
  DisplayFrame latest() const;
  /// A copy of the newest raw frame, for snapshots (any thread).
  capture::Frame latestRaw() const;
  uint64_t mapped() const { return mapped_.load(); }
  /// Empties the consumer's slot and waits until the worker holds no frame: after it returns, no
  /// reference into the source's FramePool is left here (call before the source is destroyed).
  void drain();

 signals:
  void frameReady();

 private:
  void poll();

  capture::LatestFrameConsumer& consumer_;
  QThread thread_;
  QTimer* timer_ = nullptr;
  std::mutex pollMutex_;  // held while the worker holds a FrameRef
  mutable std::mutex mutex_;
  DisplayRange range_;
  DisplayFrame latest_;
  capture::Frame raw_;
  std::atomic<uint64_t> mapped_{0};
};

}  // namespace flame::gui
