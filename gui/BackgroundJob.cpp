// BackgroundJob: worker thread plus queued continuation, the studio's way to keep library work off the GUI thread.
#include "gui/BackgroundJob.h"

#include <QMetaObject>

namespace flame::gui {

BackgroundJob::BackgroundJob(QObject* parent) : QObject(parent) {}

BackgroundJob::~BackgroundJob() {
  cancel_ = true;
  if (thread_.joinable()) thread_.join();
}

bool BackgroundJob::start(Work work) {
  if (busy_) return false;
  if (thread_.joinable()) thread_.join();  // the previous worker has posted its continuation
  busy_ = true;
  cancel_ = false;
  thread_ = std::thread([this, work = std::move(work)] {
    std::function<void()> done = work();
    QMetaObject::invokeMethod(
        this,
        [this, done = std::move(done)] {
          busy_ = false;
          if (done) done();
          emit finished();
        },
        Qt::QueuedConnection);
  });
  return true;
}

}  // namespace flame::gui
