// Studio screenshots: with FLAME_SCREENSHOTS=DIR, grabs every page after a short workflow into DIR/*.png (docs/screenshots).
#include <QDir>
#include <QSignalSpy>
#include <gtest/gtest.h>

#include "StudioTestSupport.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"
#include "gui/CameraPage.h"
#include "gui/CurationPage.h"
#include "gui/DarkPage.h"
#include "gui/FitPage.h"
#include "gui/MainWindow.h"
#include "gui/PreviewPage.h"
#include "gui/StudioSession.h"

namespace flame::gui {
namespace {

TEST(Screenshots, EveryPage) {
  const QString out = qEnvironmentVariable("FLAME_SCREENSHOTS");
  if (out.isEmpty()) GTEST_SKIP() << "set FLAME_SCREENSHOTS=DIR to write the screenshots";
  ASSERT_TRUE(QDir().mkpath(out));
  const std::string scratch = test::scratchDir();
  const std::string recording = scratch + "/flame.flrec";
  const std::string darks = scratch + "/darks.flrec";
  const QString source = qEnvironmentVariable("FLAME_SCREENSHOT_SOURCE");
  test::writeSyntheticRecording(recording, 128, 128, 200, 40.0);
  test::writeDarkRecording(darks, 128, 128, 16);
  MainWindow w;
  w.resize(1360, 860);
  w.show();

  w.camera().openSource(source.isEmpty() ? QString::fromStdString("replay:" + recording) : source);
  ASSERT_TRUE(test::waitFor([&] { return w.camera().framesShown() >= 10; }, 30.0)) << w.lastError().toStdString();
  test::waitFor([] { return false; }, 0.6);  // counters refresh
  EXPECT_TRUE(w.grab().save(out + "/camera.png"));

  w.dark().setRecording(QString::fromStdString(darks));
  w.dark().capture(false);
  ASSERT_TRUE(test::waitFor([&] { return !w.dark().busy(); }, 60.0));
  w.showPage(MainWindow::Dark);
  test::waitFor([] { return false; }, 0.2);
  EXPECT_TRUE(w.grab().save(out + "/dark.png"));

  w.session().setRecording(QString::fromStdString(recording));
  w.curation().setRecording(QString::fromStdString(recording));
  w.curation().analyze();
  ASSERT_TRUE(test::waitFor([&] { return !w.curation().busy() && w.curation().selection(); }, 120.0)) << w.lastError().toStdString();
  if (w.curation().selection()) w.curation().scrub(w.curation().selection()->selected.first + 5);
  w.curation().save();
  w.showPage(MainWindow::Curation);
  test::waitFor([] { return false; }, 0.2);
  EXPECT_TRUE(w.grab().save(out + "/curation.png"));

  w.fit().fit();
  ASSERT_TRUE(test::waitFor([&] { return !w.fit().busy(); }, 300.0));
  w.fit().setIterations(20);
  w.fit().learn();
  ASSERT_TRUE(test::waitFor([&] { return !w.fit().busy(); }, 300.0));
  w.showPage(MainWindow::Fit);
  test::waitFor([] { return false; }, 0.3);
  EXPECT_TRUE(w.grab().save(out + "/fit.png"));

  w.showPage(MainWindow::Preview);
  w.preview().play();
  test::waitFor([] { return false; }, 1.0);
  EXPECT_TRUE(w.grab().save(out + "/preview.png"));
  w.preview().pause();
}

}  // namespace
}  // namespace flame::gui
