// StudioTestSupport: the QApplication for the studio's GoogleTest tests and helpers to wait on the event loop.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>

#include <gtest/gtest.h>
#include <QElapsedTimer>
#include <QObject>
#include <QTimer>
#include <QWidget>

class QLineEdit;

namespace flame::gui {
class CameraPage;
class MainWindow;
}  // namespace flame::gui

namespace flame::test {

/// The longest event-loop stall a test accepts: the studio's goal (issue: "fails above 100 ms").
/// The studio's tests run alone under ctest (RUN_SERIAL); StallMeter counts the GUI thread's own
/// stall, not the time it waited for a CPU that other processes held.
inline constexpr double kStallBoundMs = 100.0;

/// Measures the longest gap between ticks of a 5 ms timer: how long the event loop was blocked.
/// worstMs() is the GUI's own part of a gap: the wall-clock gap less the time the GUI thread spent
/// runnable but waiting for a CPU (the kernel's run_delay, /proc/thread-self/schedstat), so a busy
/// machine (a CPU hog, a parallel build) does not count as the studio's stall; blocking on a lock,
/// on I/O or on its own work does. worstWallMs() is the plain wall-clock gap. Without schedstat the
/// two are the same.
class StallMeter : public QObject {
 public:
  StallMeter() {
    timer_.setTimerType(Qt::PreciseTimer);
    timer_.setInterval(5);
    QObject::connect(&timer_, &QTimer::timeout, this, [this] {
      const qint64 now = clock_.nsecsElapsed();
      const long long waited = runDelayNs();
      if (last_ > 0) {
        const double wall = static_cast<double>(now - last_) / 1e6;
        const double queued = waited >= 0 && lastWaited_ >= 0 ? static_cast<double>(waited - lastWaited_) / 1e6 : 0.0;
        const double own = std::max(0.0, wall - queued);
        if (own > worstMs_) {
          worstMs_ = own;
          worstQueuedMs_ = queued;
        }
        worstWallMs_ = std::max(worstWallMs_, wall);
      }
      last_ = now;
      lastWaited_ = waited;
    });
    clock_.start();
    timer_.start();
  }
  double worstMs() const { return worstMs_; }
  double worstWallMs() const { return worstWallMs_; }
  /// "12.3 ms (wall clock: longest gap 40.1 ms; the worst own gap also waited 2.0 ms for a CPU)".
  std::string describe() const {
    char line[160];
    std::snprintf(line, sizeof line,
                  "%.1f ms (wall clock: longest gap %.1f ms; the worst own gap also waited %.1f ms for a CPU)",
                  worstMs_, worstWallMs_, worstQueuedMs_);
    return line;
  }

  /// Nanoseconds this thread has spent runnable but not running (-1 when the kernel does not say).
  static long long runDelayNs() {
    std::FILE* f = std::fopen("/proc/thread-self/schedstat", "r");
    if (!f) return -1;
    unsigned long long onCpu = 0, delay = 0;
    const int got = std::fscanf(f, "%llu %llu", &onCpu, &delay);
    std::fclose(f);
    return got == 2 ? static_cast<long long>(delay) : -1;
  }

 private:
  QTimer timer_;
  QElapsedTimer clock_;
  qint64 last_ = 0;
  long long lastWaited_ = -1;
  double worstMs_ = 0.0;
  double worstWallMs_ = 0.0;
  double worstQueuedMs_ = 0.0;
};

/// Runs the event loop (sleeping between events, as exec() does) until `done` or `timeoutS`; true
/// when done.
bool waitFor(const std::function<bool()>& done, double timeoutS);

/// The page's child widget of that object name (a test fails clearly when a page renames it).
template <typename T>
T* widget(QWidget& page, const char* name) {
  T* w = page.findChild<T*>(name);
  EXPECT_NE(w, nullptr) << "no " << name << " on the page";
  return w;
}

/// True when the demo camera (fake:demo, the in-process ArvGvFakeCamera) is built in.
bool haveDemoCamera();

/// Types `path` into a line edit and presses Enter, as a user opens a recording.
void typePath(QLineEdit* field, const std::string& path);

/// Opens `uri` on the studio's Camera page and waits until it shows `frames` live frames: "" then,
/// else what the studio said, for ASSERT_EQ(openLive(...), "").
std::string openLive(gui::MainWindow& w, const std::string& uri, int frames = 3, double timeoutS = 30.0);

/// Waits until the Camera page's flame auto exposure is on and has converged, its peak within 5 %
/// of `peak` when one is given: "" then, else its state, peak and the studio's last error.
std::string waitForAutoExposure(gui::MainWindow& w, double timeoutS = 60.0, double peak = 0.0);

/// Opens `recording` on the Curation page by typing its path, then presses Fit on the Fit page and
/// waits for the fit: "" once it has fitted one model, else what the studio said.
std::string fitTypedRecording(gui::MainWindow& w, const std::string& recording, double timeoutS = 600.0);

/// A recording of `count` dark frames (level ~100 DN with noise) for the dark wizard.
void writeDarkRecording(const std::string& dir, int width, int height, std::size_t count);

}  // namespace flame::test
