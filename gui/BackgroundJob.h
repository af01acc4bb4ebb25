// BackgroundJob: runs one piece of library work on a worker thread and its result handler on the GUI thread.
#pragma once

#include <atomic>
#include <functional>
#include <thread>

#include <QObject>

namespace flame::gui {

/// One job at a time. `work` runs on a std::thread and must touch only what it captured by value
/// (shared_ptr state, options); it returns the continuation, which runs on this object's thread
/// (the GUI thread) and may update widgets. Destroying the job sets cancel and joins the worker;
/// a continuation not yet run is then dropped.
class BackgroundJob : public QObject {
  Q_OBJECT
 public:
  using Work = std::function<std::function<void()>()>;
  explicit BackgroundJob(QObject* parent = nullptr);
  ~BackgroundJob() override;

  /// False (and nothing runs) while another job is busy.
  bool start(Work work);
  bool busy() const { return busy_; }
  /// Set by cancel() and the destructor; work checks it (or hands it to the library).
  const std::atomic<bool>& cancelFlag() const { return cancel_; }
  void cancel() { cancel_ = true; }

 signals:
  void finished();

 private:
  std::thread thread_;
  std::atomic<bool> cancel_{false};
  bool busy_ = false;  // GUI thread
};

}  // namespace flame::gui
