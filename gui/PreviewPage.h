// PreviewPage: the input replayed beside its fitted reconstruction (and the synthesized flame once synthesis exists).
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <thread>

#include <QImage>
#include <QWidget>

class QLabel;
class QPushButton;
class QTimer;

namespace flame::gui {

class FrameView;
class StudioSession;

/// GUI thread for the widgets. While playing, a worker thread reads the model's frames at 40 fps,
/// projects and renders each with model::FlameModel and leaves the mapped pair in a mutex-guarded
/// slot; a 25 ms GUI timer paints the newest pair.
class PreviewPage : public QWidget {
  Q_OBJECT
 public:
  explicit PreviewPage(StudioSession& session, QWidget* parent = nullptr);
  ~PreviewPage() override;

  void play();
  void pause();
  void togglePlay();
  bool playing() const { return playing_; }
  uint64_t framesShown() const { return shown_; }

 signals:
  void errorOccurred(QString message);
  void message(QString text);

 private:
  void stopWorker();
  void showLatest();

  StudioSession& session_;
  FrameView* input_ = nullptr;
  FrameView* reconstruction_ = nullptr;
  FrameView* synthesized_ = nullptr;
  QPushButton* playButton_ = nullptr;
  QLabel* status_ = nullptr;
  QTimer* paint_ = nullptr;
  std::thread worker_;
  std::atomic<bool> stop_{false};
  bool playing_ = false;
  uint64_t shown_ = 0;

  struct Slot {
    std::mutex mutex;
    QImage input, reconstruction;
    uint64_t sequence = 0;
    double psnr = 0.0;
    std::string error;
  };
  std::shared_ptr<Slot> slot_;
  uint64_t lastSequence_ = 0;
};

}  // namespace flame::gui
