// StudioTestSupport: creates the QApplication once (offscreen) for every studio test and isolates QSettings.
#include "StudioTestSupport.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <QApplication>
#include <QCoreApplication>
#include <QDir>
#include <QEventLoop>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTest>
#include <QTimer>

#include "capture/AutoExposure.h"
#include "capture/CaptureSource.h"
#include "capture/RecordingWriter.h"
#include "gui/CameraPage.h"
#include "gui/CurationPage.h"
#include "gui/FitPage.h"
#include "gui/MainWindow.h"
#include "gui/SourceController.h"

// Under Xvfb, Qt's accessibility bridge leaks a libdbus buffer at exit; not ours to fix.
extern "C" const char* __lsan_default_suppressions() { return "leak:libdbus-1.so\n"; }

namespace flame::test {

namespace {

class QtEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM") && qEnvironmentVariableIsEmpty("DISPLAY"))
      qputenv("QT_QPA_PLATFORM", "offscreen");
    static int argc = 1;
    static char name[] = "gui_tests";
    static char* argv[] = {name, nullptr};
    app_ = new QApplication(argc, argv);
    QStandardPaths::setTestModeEnabled(true);  // settings and documents go to a test location
    QCoreApplication::setOrganizationName("FlameStudioTests");
    QCoreApplication::setApplicationName("gui_tests");
    QSettings().clear();
  }
  void TearDown() override {
    delete app_;
    app_ = nullptr;
  }

 private:
  QApplication* app_ = nullptr;
};

const auto* const environment = ::testing::AddGlobalTestEnvironment(new QtEnvironment);

}  // namespace

bool waitFor(const std::function<bool()>& done, double timeoutS) {
  if (done()) return true;
  // A real event loop, as QApplication::exec runs it: the GUI thread sleeps in the dispatcher until
  // an event or timer is due (the condition is checked every 5 ms). Spinning processEvents instead
  // kept the GUI thread busy on one of the two cores, starving the workers it waits for, and under
  // the glib dispatcher let 100 ms pass without a timer firing.
  QEventLoop loop;
  QTimer check;
  check.setTimerType(Qt::PreciseTimer);
  check.setInterval(5);
  QObject::connect(&check, &QTimer::timeout, &loop, [&] {
    if (done()) loop.quit();
  });
  QTimer limit;
  limit.setSingleShot(true);
  QObject::connect(&limit, &QTimer::timeout, &loop, &QEventLoop::quit);
  check.start();
  limit.start(static_cast<int>(std::min(timeoutS * 1000.0, 2.0e9)));
  loop.exec();
  return done();
}

bool haveDemoCamera() {
  for (const auto& d : capture::listDevices())
    if (d.uri.rfind("fake:", 0) == 0) return true;
  return false;
}

void typePath(QLineEdit* field, const std::string& path) {
  field->setFocus();
  field->selectAll();
  QTest::keyClicks(field, QString::fromStdString(path));
  QTest::keyClick(field, Qt::Key_Return);
}

void writeDarkRecording(const std::string& dir, int width, int height, std::size_t count) {
  capture::RecordingWriter writer;
  capture::RecordingInfo info;
  info.backend = "test";
  info.model = "dark";
  info.width = width;
  info.height = height;
  info.bitDepth = 12;
  info.fps = 40.0;
  capture::RecordingOptions options;
  options.overwrite = true;
  ASSERT_TRUE(writer.open(dir, info, options).ok());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (std::size_t i = 0; i < count; ++i) {
    capture::Frame f;
    f.image.create(height, width, CV_16UC1);
    f.info.frameId = i;
    f.info.bitDepth = 12;
    f.info.exposureUs = 10000;
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) f.image.at<uint16_t>(y, x) = static_cast<uint16_t>(100 + (x % 7) + noise(rng));
    ASSERT_TRUE(writer.write(f).ok());
  }
  ASSERT_TRUE(writer.close(count, 0).ok());
}

std::string openLive(gui::MainWindow& w, const std::string& uri, int frames, double timeoutS) {
  gui::CameraPage& cam = w.camera();
  cam.openSource(QString::fromStdString(uri));
  if (waitFor([&] { return cam.framesShown() >= static_cast<uint64_t>(frames) && cam.isLive(); }, timeoutS)) return "";
  return uri + ": " + std::to_string(cam.framesShown()) + " of " + std::to_string(frames) + " frames shown in " +
         std::to_string(static_cast<int>(timeoutS)) + " s; " + w.lastError().toStdString();
}

std::string fitTypedRecording(gui::MainWindow& w, const std::string& recording, double timeoutS) {
  w.showPage(gui::MainWindow::Curation);
  typePath(widget<QLineEdit>(w.curation(), "recording"), recording);
  w.showPage(gui::MainWindow::Fit);
  gui::FitPage& fit = w.fit();
  QSignalSpy fitted(&fit, &gui::FitPage::fitted);
  widget<QPushButton>(fit, "fit")->click();
  if (!waitFor([&] { return !fit.busy(); }, timeoutS))
    return recording + ": the fit did not end within " + std::to_string(static_cast<int>(timeoutS)) + " s";
  if (fitted.count() != 1 || fit.model() == nullptr) return recording + ": not fitted; " + w.lastError().toStdString();
  return "";
}

std::string waitForAutoExposure(gui::MainWindow& w, double timeoutS, double peak) {
  gui::CameraPage& cam = w.camera();
  auto settled = [&] {
    const gui::SourceSnapshot s = cam.controller().snapshot();
    return s.autoExposure && s.autoExposureReport.state == capture::AutoExposureState::Converged &&
           (peak <= 0.0 || std::abs(s.autoExposureReport.peak - peak) <= peak * 0.05);
  };
  if (waitFor(settled, timeoutS)) return "";
  const gui::SourceSnapshot s = cam.controller().snapshot();
  return std::string("auto exposure ") + (s.autoExposure ? "on" : "off") + ", state " +
         std::string(capture::toString(s.autoExposureReport.state)) + ", peak " +
         std::to_string(s.autoExposureReport.peak) + "; " + w.lastError().toStdString();
}

}  // namespace flame::test
