// Studio camera page: the Auto exposure toggle runs the flame auto exposure on the demo camera's live stream and shows
// what it set; a replay, which has no exposure, is refused by name.
#include <gtest/gtest.h>
#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QSpinBox>

#include <cmath>
#include <cstdio>

#include "StudioTestSupport.h"
#include "capture/CaptureSource.h"
#include "capture/aravis/DemoCamera.h"
#include "gui/CameraPage.h"
#include "gui/MainWindow.h"
#include "gui/SourceController.h"
#include "gui/StudioSession.h"
#include "support/GigeFakes.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

namespace flame::gui {
namespace {

TEST(CameraPageAutoExposure, TheToggleConvergesOnTheDemoCameraHoldsAndShowsTheExposureItSet) {
  test::LoopbackLock lock;  // the demo camera binds 127.0.0.1:3956
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  ASSERT_EQ(test::openLive(w, "fake:demo", 5), "");
  ASSERT_DOUBLE_EQ(cam.controller().snapshot().info.exposureUs, capture::DemoCamera::kDefaultExposureUs);
  auto* toggle = test::widget<QCheckBox>(cam, "autoExposure");
  auto* status = test::widget<QLabel>(cam, "autoExposureStatus");
  ASSERT_TRUE(toggle && status);
  toggle->click();
  ASSERT_TRUE(toggle->isChecked());
  ASSERT_EQ(test::waitForAutoExposure(w), "");
  const SourceSnapshot at = cam.controller().snapshot();
  std::printf("studio: auto exposure converged after %llu frames at %.0f us, %.1f dB (peak %.3f)\n",
              static_cast<unsigned long long>(at.autoExposureReport.framesNeeded), at.info.exposureUs, at.info.gainDb,
              at.autoExposureReport.peak);
  // The camera's exposure changed (the bundled flame needs about 2.2 times the default) …
  EXPECT_GT(at.info.exposureUs, capture::DemoCamera::kDefaultExposureUs * 1.5);
  EXPECT_NEAR(at.autoExposureReport.peak, 0.85, 0.85 * 0.05);
  // … the page shows it, in its state line and in the controls …
  ASSERT_TRUE(test::waitFor([&] { return status->text().contains("converged after"); }, 10.0))
      << status->text().toStdString();
  auto* exposure = test::widget<QDoubleSpinBox>(cam, "exposure");
  ASSERT_NE(exposure, nullptr);
  ASSERT_TRUE(test::waitFor(
      [&] { return std::abs(exposure->value() - cam.controller().snapshot().info.exposureUs) < 1.0; }, 10.0));
  // … and it holds still over the next 80 frames (2 s).
  const uint64_t seen = at.autoExposureReport.framesSeen;
  ASSERT_TRUE(
      test::waitFor([&] { return cam.controller().snapshot().autoExposureReport.framesSeen >= seen + 80; }, 30.0));
  EXPECT_EQ(cam.controller().snapshot().autoExposureReport.changes, at.autoExposureReport.changes);
  EXPECT_EQ(cam.controller().snapshot().autoExposureReport.saturatedFrames, at.autoExposureReport.saturatedFrames);

  // Off: the controller leaves, the setting stays.
  toggle->click();
  ASSERT_TRUE(test::waitFor([&] { return !cam.controller().snapshot().autoExposure; }, 10.0));
  EXPECT_DOUBLE_EQ(cam.controller().snapshot().info.exposureUs, at.info.exposureUs);
  // The state line follows at the page's next refresh.
  EXPECT_TRUE(test::waitFor([&] { return status->text().isEmpty(); }, 10.0)) << status->text().toStdString();
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

// The AE target box (percent of full scale) is the controller's target: the flame's peak settles
// there, and a new target while it runs takes it there again.
TEST(CameraPageAutoExposure, TheTargetBoxSetsWhereTheFlamesPeakSettlesAndANewOneWhileOnIsFollowed) {
  test::LoopbackLock lock;
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  ASSERT_EQ(test::openLive(w, "fake:demo", 5), "");
  auto* toggle = test::widget<QCheckBox>(cam, "autoExposure");
  auto* target = test::widget<QSpinBox>(cam, "autoExposureTarget");
  ASSERT_TRUE(toggle && target);
  EXPECT_EQ(target->value(), 85) << "the default is flamectl's --ae-target 0.85";
  target->setValue(60);
  toggle->click();
  ASSERT_EQ(test::waitForAutoExposure(w, 60.0, 0.60), "");
  const double at60 = cam.controller().snapshot().info.exposureUs;
  std::printf("studio: AE target 60 %%: %.0f us, peak %.3f\n", at60,
              cam.controller().snapshot().autoExposureReport.peak);
  target->setValue(80);
  ASSERT_EQ(test::waitForAutoExposure(w, 60.0, 0.80), "");
  const double at80 = cam.controller().snapshot().info.exposureUs;
  std::printf("studio: AE target 80 %%: %.0f us, peak %.3f\n", at80,
              cam.controller().snapshot().autoExposureReport.peak);
  EXPECT_GT(at80, at60 * 1.15) << "a brighter target did not take a longer exposure";
  toggle->click();
  ASSERT_TRUE(test::waitFor([&] { return !cam.controller().snapshot().autoExposure; }, 10.0));
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

TEST(CameraPageAutoExposure, OnAReplayTheToggleIsRefusedNamingTheSourceAndGoesOff) {
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  const std::string steady = test::sourceDir() + "/fixtures/data/steady.flrec";
  cam.openSource(QString::fromStdString("replay:" + steady));
  ASSERT_TRUE(test::waitFor([&] { return cam.framesShown() >= 2; }, 30.0)) << w.lastError().toStdString();
  auto* toggle = test::widget<QCheckBox>(cam, "autoExposure");
  ASSERT_NE(toggle, nullptr);
  toggle->click();
  ASSERT_TRUE(test::waitFor([&] { return w.errorCount() > 0 && !toggle->isChecked(); }, 20.0));
  EXPECT_NE(w.lastError().toStdString().find("replay:" + steady + ": has no exposure control"), std::string::npos)
      << w.lastError().toStdString();
  EXPECT_TRUE(cam.isLive());
}

TEST(CameraPageAutoExposure, ADarkOfAnotherSizeIsRefusedNamingItAndTheToggleGoesOff) {
  test::LoopbackLock lock;
  const std::string dir = test::scratchDir();
  auto dark = test::runFlamectl({"dark", "--source", "replay:" + test::sourceDir() + "/fixtures/data/dark.flrec",
                                 "--frames", "32", "--out", dir + "/d.fldark"});
  ASSERT_EQ(dark.exitCode, 0) << dark.err;
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  w.session().setDark(QString::fromStdString(dir + "/d.fldark"));  // 128x128
  const std::string small = dir + "/small.flrec";
  test::writeSyntheticRecording(small, 64, 48, 20, 40.0);  // the demo camera then sends 64x48
  cam.openSource(QString::fromStdString("fake:demo?recording=" + small));
  ASSERT_TRUE(test::waitFor([&] { return cam.framesShown() >= 2; }, 30.0)) << w.lastError().toStdString();
  auto* toggle = test::widget<QCheckBox>(cam, "autoExposure");
  ASSERT_NE(toggle, nullptr);
  toggle->click();
  ASSERT_TRUE(test::waitFor([&] { return w.errorCount() > 0 && !toggle->isChecked(); }, 20.0));
  EXPECT_NE(w.lastError().toStdString().find(dir + "/d.fldark: its hot-pixel map is 128x128"), std::string::npos)
      << w.lastError().toStdString();
  EXPECT_FALSE(cam.controller().snapshot().autoExposure);
  EXPECT_DOUBLE_EQ(cam.controller().snapshot().info.exposureUs, capture::DemoCamera::kDefaultExposureUs);
}

}  // namespace
}  // namespace flame::gui
