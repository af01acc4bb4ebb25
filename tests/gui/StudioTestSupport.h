// StudioTestSupport: the QApplication for the studio's GoogleTest tests and helpers to wait on the event loop.
#pragma once

#include <chrono>
#include <functional>
#include <string>

#include <QElapsedTimer>
#include <QObject>
#include <QTimer>

namespace flame::test {

/// The longest event-loop stall a test accepts: the studio's goal (issue: "fails above 100 ms").
/// The studio's tests run alone under ctest (RUN_SERIAL), so the figure is the GUI's own.
inline constexpr double kStallBoundMs = 100.0;

/// Measures the longest gap between ticks of a 5 ms timer: how long the event loop was blocked.
class StallMeter : public QObject {
 public:
  StallMeter() {
    timer_.setInterval(5);
    QObject::connect(&timer_, &QTimer::timeout, this, [this] {
      const qint64 now = clock_.nsecsElapsed();
      if (last_ > 0) worstMs_ = std::max(worstMs_, static_cast<double>(now - last_) / 1e6);
      last_ = now;
    });
    clock_.start();
    timer_.start();
  }
  double worstMs() const { return worstMs_; }

 private:
  QTimer timer_;
  QElapsedTimer clock_;
  qint64 last_ = 0;
  double worstMs_ = 0.0;
};

/// Spins the event loop until `done` or `timeoutS`; true when done.
bool waitFor(const std::function<bool()>& done, double timeoutS);

/// A recording of `count` dark frames (level ~100 DN with noise) for the dark wizard.
void writeDarkRecording(const std::string& dir, int width, int height, std::size_t count);

}  // namespace flame::test
