// Studio screenshots: with FLAME_SCREENSHOTS=DIR, grabs every page after a short workflow into DIR/*.png
// (docs/screenshots, taken with FLAME_DATA_DIR naming the demo's 512x512 scene: docs/studio.md).
#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <QDir>
#include <QImage>
#include <QLabel>
#include <QSignalSpy>

#include "StudioTestSupport.h"
#include "core/synthesis/Manipulation.h"
#include "gui/CameraPage.h"
#include "gui/CurationPage.h"
#include "gui/DarkPage.h"
#include "gui/FitPage.h"
#include "gui/MainWindow.h"
#include "gui/PreviewPage.h"
#include "gui/StudioSession.h"
#include "support/TestSupport.h"

namespace flame::gui {
namespace {

TEST(Screenshots, EveryPage) {
  const QString out = qEnvironmentVariable("FLAME_SCREENSHOTS");
  if (out.isEmpty()) GTEST_SKIP() << "set FLAME_SCREENSHOTS=DIR to write the screenshots";
  ASSERT_TRUE(QDir().mkpath(out));
  // The session's folder: FLAME_SCREENSHOT_FOLDER (a new folder, so the shots show a lab's paths
  // rather than the test's), else the test's scratch folder.
  const QString folder = qEnvironmentVariable("FLAME_SCREENSHOT_FOLDER");
  if (!folder.isEmpty()) {
    ASSERT_FALSE(std::filesystem::exists(folder.toStdString()))
        << folder.toStdString() << ": FLAME_SCREENSHOT_FOLDER must name a new folder (nothing is replaced)";
    ASSERT_TRUE(QDir().mkpath(folder));
  }
  const std::string scratch = folder.isEmpty() ? test::scratchDir() : folder.toStdString();
  // The data folder's flame (the bundled one, or with FLAME_DATA_DIR the demo's 512x512 scene) and
  // darks of the same camera, copied because curation and fitting write next to the recording.
  const std::string data = StudioSession::dataDir().toStdString();
  const std::string recording = scratch + "/candle.flrec";
  const std::string darks = scratch + "/dark.flrec";
  std::filesystem::copy(data + "/steady.flrec", recording, std::filesystem::copy_options::recursive);
  std::filesystem::copy(data + "/dark.flrec", darks, std::filesystem::copy_options::recursive);
  const QString source = qEnvironmentVariable("FLAME_SCREENSHOT_SOURCE");
  MainWindow w;
  w.resize(1360, 860);
  w.show();

  w.camera().openSource(source.isEmpty() ? QString::fromStdString("replay:" + recording) : source);
  ASSERT_TRUE(test::waitFor([&] { return w.camera().framesShown() >= 10; }, 30.0)) << w.lastError().toStdString();
  // The counters show a measured rate once the page has refreshed them.
  auto* counters = w.camera().findChild<QLabel*>("counters");
  ASSERT_NE(counters, nullptr);
  ASSERT_TRUE(
      test::waitFor([&] { return counters->text().contains(" fps") && !counters->text().startsWith("0.0"); }, 30.0))
      << counters->text().toStdString();
  EXPECT_TRUE(w.grab().save(out + "/camera.png"));

  w.dark().setRecording(QString::fromStdString(darks));
  w.dark().setFrames(32);
  w.dark().capture(false);
  ASSERT_TRUE(test::waitFor([&] { return !w.dark().busy(); }, 60.0));
  ASSERT_TRUE(w.dark().hasDark()) << w.lastError().toStdString();
  QSignalSpy savedDark(&w.dark(), &DarkPage::saved);
  w.dark().save(QString::fromStdString(scratch + "/master.fldark"), true);
  ASSERT_TRUE(test::waitFor([&] { return savedDark.count() > 0; }, 30.0)) << w.lastError().toStdString();
  w.showPage(MainWindow::Dark);
  EXPECT_TRUE(w.grab().save(out + "/dark.png"));

  w.session().setRecording(QString::fromStdString(recording));
  w.curation().setRecording(QString::fromStdString(recording));
  w.curation().analyze();
  ASSERT_TRUE(test::waitFor([&] { return !w.curation().busy() && w.curation().selection(); }, 120.0))
      << w.lastError().toStdString();
  ASSERT_FALSE(w.curation().selection()->runs.empty()) << w.lastError().toStdString();
  w.curation().scrub(w.curation().selection()->selected.first + 5);
  ASSERT_TRUE(w.curation().save()) << w.lastError().toStdString();
  w.showPage(MainWindow::Curation);
  EXPECT_TRUE(w.grab().save(out + "/curation.png"));

  w.fit().fit();
  ASSERT_TRUE(test::waitFor([&] { return !w.fit().busy(); }, 300.0));
  ASSERT_NE(w.fit().model(), nullptr) << w.lastError().toStdString();
  w.fit().setIterations(20);
  QSignalSpy learned(&w.fit(), &FitPage::learned);
  w.fit().learn();
  ASSERT_TRUE(test::waitFor([&] { return !w.fit().busy(); }, 300.0));
  ASSERT_EQ(learned.count(), 1) << w.lastError().toStdString();
  w.showPage(MainWindow::Fit);
  EXPECT_TRUE(w.grab().save(out + "/fit.png"));

  w.showPage(MainWindow::Preview);
  synthesis::Manipulation steer;
  steer.windStrength = 0.5;
  steer.heightScale = 1.2;
  w.preview().setManipulation(steer);
  w.preview().play();
  ASSERT_TRUE(test::waitFor([&] { return w.preview().synthesizedShown() >= 20; }, 30.0)) << w.lastError().toStdString();
  EXPECT_TRUE(w.grab().save(out + "/preview.png"));
  // Every page was grabbed at the window's size, with more than a blank background in it.
  for (const char* name : {"camera", "dark", "curation", "fit", "preview"}) {
    QImage shot(out + "/" + name + ".png");
    ASSERT_FALSE(shot.isNull()) << name;
    EXPECT_EQ(shot.size(), w.grab().size()) << name;
    std::set<QRgb> colours;
    for (int y = 0; y < shot.height(); y += 7)
      for (int x = 0; x < shot.width(); x += 7) colours.insert(shot.pixel(x, y));
    EXPECT_GT(colours.size(), 20u) << name << ": the screenshot is nearly blank";
  }
  w.preview().pause();
}

}  // namespace
}  // namespace flame::gui
