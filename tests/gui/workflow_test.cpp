// Studio workflow: dark wizard, curation, fit, learn (no stall over 100 ms), preview — each page driven as a user would.
#include <QSignalSpy>
#include <gtest/gtest.h>

#include <iostream>

#include "StudioTestSupport.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"
#include "calibration/DarkFile.h"
#include "core/curation/Selection.h"
#include "core/model/ModelFile.h"
#include "gui/CurationPage.h"
#include "gui/DarkPage.h"
#include "gui/FitPage.h"
#include "gui/MainWindow.h"
#include "gui/PreviewPage.h"
#include "gui/StudioSession.h"
#include "gui/TimelineView.h"

namespace flame::gui {
namespace {

TEST(Workflow, DarkCurateFitLearnPreview) {
  const std::string scratch = test::scratchDir();
  const std::string recording = scratch + "/flame.flrec";
  const std::string darks = scratch + "/darks.flrec";
  test::writeSyntheticRecording(recording, 96, 96, 160, 40.0);
  test::writeDarkRecording(darks, 96, 96, 16);
  MainWindow w;
  w.show();

  // Dark frames: from a recording of darks, checked, saved and used.
  DarkPage& dark = w.dark();
  dark.setRecording(QString::fromStdString(darks));
  dark.setFrames(16);
  dark.capture(false);
  ASSERT_TRUE(test::waitFor([&] { return !dark.busy(); }, 60.0));
  ASSERT_TRUE(dark.hasDark()) << w.lastError().toStdString();
  EXPECT_NE(dark.summaryText().indexOf("Hot pixels"), -1);
  const QString darkPath = QString::fromStdString(scratch + "/master.fldark");
  QSignalSpy savedDark(&dark, &DarkPage::saved);
  dark.save(darkPath, true);
  ASSERT_TRUE(test::waitFor([&] { return savedDark.count() > 0; }, 30.0)) << w.lastError().toStdString();
  EXPECT_EQ(w.session().dark(), darkPath);
  ASSERT_TRUE(calibration::loadDark(darkPath.toStdString()).ok());

  // Curation: verdicts for every frame, a chosen run, saved next to the recording.
  w.session().setRecording(QString::fromStdString(recording));
  CurationPage& cur = w.curation();
  cur.setRecording(QString::fromStdString(recording));
  QSignalSpy analyzed(&cur, &CurationPage::analyzed);
  cur.analyze();
  ASSERT_TRUE(test::waitFor([&] { return analyzed.count() > 0 || (!cur.busy() && w.errorCount() > 0); }, 120.0));
  ASSERT_NE(cur.selection(), nullptr) << w.lastError().toStdString();
  EXPECT_EQ(cur.selection()->frames.size(), 160u);
  ASSERT_FALSE(cur.selection()->runs.empty()) << w.lastError().toStdString();
  const curation::FrameRun chosen = cur.selection()->selected;
  EXPECT_GT(chosen.length(), 10u);
  // A run that leaves the clean runs is refused with a message; a shorter one inside is kept.
  EXPECT_TRUE(cur.chooseRun(chosen.first, chosen.first + 9)) << w.lastError().toStdString();
  EXPECT_EQ(cur.selection()->selected.length(), 10u);
  cur.scrub(chosen.first + 3);
  EXPECT_EQ(cur.timeline().cursorIndex(), chosen.first + 3);
  ASSERT_TRUE(cur.chooseRun(chosen.first, chosen.last));
  ASSERT_TRUE(cur.save());
  ASSERT_TRUE(curation::Selection::load(w.session().selection().toStdString()).ok());

  // Fit and learn, with the event loop measured while learning.
  FitPage& fit = w.fit();
  QSignalSpy fitted(&fit, &FitPage::fitted);
  fit.fit();
  ASSERT_TRUE(test::waitFor([&] { return !fit.busy(); }, 300.0));
  ASSERT_EQ(fitted.count(), 1) << w.lastError().toStdString();
  ASSERT_NE(fit.model(), nullptr);
  EXPECT_EQ(static_cast<std::size_t>(fit.model()->params().rows()), chosen.length());
  EXPECT_NE(fit.qualityText().indexOf("PSNR"), -1) << fit.qualityText().toStdString();
  std::cout << "reconstruction quality:\n" << fit.qualityText().toStdString() << "\n";

  fit.setMethod("em-kalman");
  fit.setIterations(15);
  QSignalSpy learned(&fit, &FitPage::learned);
  test::StallMeter stall;
  fit.learn();
  ASSERT_TRUE(test::waitFor([&] { return !fit.busy(); }, 300.0));
  ASSERT_EQ(learned.count(), 1) << w.lastError().toStdString();
  std::cout << "longest event-loop stall while learning: " << stall.worstMs() << " ms\n";
  EXPECT_LT(stall.worstMs(), 100.0);
  EXPECT_FALSE(fit.logLikelihoods().empty());
  auto model = model::ModelFile::load(w.session().model().toStdString());
  ASSERT_TRUE(model.ok()) << model.error();
  EXPECT_FALSE(model->dynamics().is_null());

  // Preview: two seconds of input beside its reconstruction.
  w.showPage(MainWindow::Preview);
  PreviewPage& preview = w.preview();
  preview.play();
  ASSERT_TRUE(preview.playing()) << w.lastError().toStdString();
  test::waitFor([] { return false; }, 2.0);
  preview.pause();
  std::cout << "preview: " << preview.framesShown() << " frames shown in 2 s\n";
  EXPECT_GT(preview.framesShown(), 20u) << w.lastError().toStdString();
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

}  // namespace
}  // namespace flame::gui
