// Studio workflow: dark wizard, curation, fit, learn (no stall over 100 ms), preview — each page driven as a user would.
#include <QSettings>
#include <QSignalSpy>
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "StudioTestSupport.h"
#include "support/TestSupport.h"
#include "calibration/DarkFile.h"
#include "core/curation/Selection.h"
#include "core/model/ModelFile.h"
#include "core/synthesis/Manipulation.h"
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
  // The committed fixtures: a steady flame and darks of the same camera (same exposure and gain).
  // Copied, because curation and fitting write their files next to the recording.
  const std::string data = StudioSession::dataDir().toStdString();
  const std::string recording = scratch + "/steady.flrec";
  const std::string darks = scratch + "/dark.flrec";
  std::filesystem::copy(data + "/steady.flrec", recording, std::filesystem::copy_options::recursive);
  std::filesystem::copy(data + "/dark.flrec", darks, std::filesystem::copy_options::recursive);
  MainWindow w;
  w.show();

  // Dark frames: from a recording of darks, checked, saved and used.
  DarkPage& dark = w.dark();
  dark.setRecording(QString::fromStdString(darks));
  dark.setFrames(32);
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
  EXPECT_EQ(cur.selection()->frames.size(), 200u);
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

  // Before learning, the preview plays input and reconstruction but cannot synthesize.
  {
    PreviewPage early(w.session());
    early.play();
    ASSERT_TRUE(early.playing()) << w.lastError().toStdString();
    test::waitFor([&] { return early.framesShown() >= 5; }, 10.0);
    early.pause();
    EXPECT_GE(early.framesShown(), 5u);
    EXPECT_EQ(early.synthesizedShown(), 0u);
  }

  fit.setMethod("em-kalman");
  fit.setIterations(15);
  QSignalSpy learned(&fit, &FitPage::learned);
  test::StallMeter stall;
  fit.learn();
  ASSERT_TRUE(test::waitFor([&] { return !fit.busy(); }, 300.0));
  ASSERT_EQ(learned.count(), 1) << w.lastError().toStdString();
  std::cout << "longest event-loop stall while learning: " << stall.worstMs() << " ms\n";
  EXPECT_LT(stall.worstMs(), test::kStallBoundMs);
  EXPECT_FALSE(fit.logLikelihoods().empty());
  auto model = model::ModelFile::load(w.session().model().toStdString());
  ASSERT_TRUE(model.ok()) << model.error();
  EXPECT_FALSE(model->dynamics().is_null());

  // Preview: two seconds of input beside its reconstruction and a synthesized flame, steered by the
  // sliders halfway through.
  w.showPage(MainWindow::Preview);
  PreviewPage& preview = w.preview();
  preview.play();
  ASSERT_TRUE(preview.playing()) << w.lastError().toStdString();
  test::StallMeter previewStall;
  test::waitFor([] { return false; }, 1.0);
  synthesis::Manipulation steer;
  steer.windStrength = 1.5;
  steer.windDirectionDeg = 180;
  steer.heightScale = 1.2;
  steer.intensityScale = 0.8;
  preview.setManipulation(steer);
  EXPECT_DOUBLE_EQ(preview.manipulation().windStrength, 1.5);
  EXPECT_DOUBLE_EQ(preview.manipulation().heightScale, 1.2);
  EXPECT_TRUE(preview.setColormap("ice"));
  test::waitFor([] { return false; }, 1.0);
  preview.pause();
  std::cout << "preview: " << preview.framesShown() << " frames shown in 2 s (" << preview.synthesizedShown()
            << " synthesized), longest event-loop stall " << previewStall.worstMs() << " ms\n";
  EXPECT_GT(preview.framesShown(), 20u) << w.lastError().toStdString();
  EXPECT_EQ(preview.synthesizedShown(), preview.framesShown()) << w.lastError().toStdString();
  EXPECT_LT(previewStall.worstMs(), test::kStallBoundMs);

  // A LUT file that is not there is refused naming the file; the colour map stays.
  EXPECT_FALSE(preview.setColormap(QString::fromStdString(scratch + "/missing.lut")));
  EXPECT_NE(w.lastError().indexOf("missing.lut"), -1) << w.lastError().toStdString();
  EXPECT_EQ(preview.colormap(), "ice");
  const int errorsBefore = w.errorCount();

  // Export: a short MP4 of the steered flame, on a worker thread.
  const QString mp4 = QString::fromStdString(scratch + "/synth.mp4");
  QSignalSpy exported(&preview, &PreviewPage::exported);
  ASSERT_TRUE(preview.exportTo(mp4, 40)) << w.lastError().toStdString();
  EXPECT_TRUE(preview.exporting());
  ASSERT_TRUE(test::waitFor([&] { return exported.count() > 0; }, 120.0));
  EXPECT_TRUE(exported.at(0).at(0).toBool()) << w.lastError().toStdString();
  ASSERT_TRUE(std::filesystem::exists(mp4.toStdString()));
  EXPECT_GT(std::filesystem::file_size(mp4.toStdString()), 1000u);
  if (test::haveProgram("ffprobe")) {
    const auto probe = test::run({"ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
                                  "stream=codec_name,nb_frames", "-of", "csv=p=0", mp4.toStdString()});
    EXPECT_EQ(probe.exitCode, 0) << probe.err;
    EXPECT_NE(probe.out.find("h264"), std::string::npos) << probe.out;
    std::cout << "export: " << probe.out;
  }
  EXPECT_EQ(w.errorCount(), errorsBefore) << w.lastError().toStdString();

  // Side by side: input | reconstruction | synthesized, one frame per fitted frame, three panels wide.
  const QString sbs = QString::fromStdString(scratch + "/sidebyside.mp4");
  ASSERT_TRUE(preview.exportSideBySideTo(sbs)) << w.lastError().toStdString();
  ASSERT_TRUE(test::waitFor([&] { return exported.count() > 1; }, 180.0));
  EXPECT_TRUE(exported.at(1).at(0).toBool()) << w.lastError().toStdString();
  if (test::haveProgram("ffprobe")) {
    const auto probe = test::run({"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                                  "stream=codec_name,width,height,nb_read_frames", "-of", "json", sbs.toStdString()});
    ASSERT_EQ(probe.exitCode, 0) << probe.err;
    const auto j = nlohmann::json::parse(probe.out)["streams"][0];
    EXPECT_EQ(j["codec_name"], "h264");
    EXPECT_EQ(j["width"].get<int>(), 3 * model->width() + (3 * model->width()) % 2);
    EXPECT_EQ(std::stoul(j["nb_read_frames"].get<std::string>()), model->frameIds().size());
    std::cout << "side-by-side export: " << j.dump() << "\n";
  }
  EXPECT_EQ(w.errorCount(), errorsBefore) << w.lastError().toStdString();

  // The sliders and the colour map persist.
  {
    QSettings settings;
    preview.saveSettings(settings);
    PreviewPage restored(w.session());
    restored.loadSettings(settings);
    EXPECT_DOUBLE_EQ(restored.manipulation().windStrength, 1.5);
    EXPECT_DOUBLE_EQ(restored.manipulation().windDirectionDeg, 180.0);
    EXPECT_DOUBLE_EQ(restored.manipulation().heightScale, 1.2);
    EXPECT_DOUBLE_EQ(restored.manipulation().intensityScale, 0.8);
    EXPECT_EQ(restored.colormap(), "ice");
  }
}

// Export and play without a fitted model are refused with a message naming what is missing.
TEST(PreviewPage, RefusesWithoutAModel) {
  StudioSession session;
  PreviewPage preview(session);
  QSignalSpy errors(&preview, &PreviewPage::errorOccurred);
  EXPECT_FALSE(preview.exportTo(QString::fromStdString(test::scratchDir() + "/out.mp4"), 10));
  ASSERT_EQ(errors.count(), 1);
  EXPECT_NE(errors.at(0).at(0).toString().indexOf("export: fit a model"), -1) << errors.at(0).at(0).toString().toStdString();
  EXPECT_FALSE(preview.exporting());
  preview.play();
  EXPECT_FALSE(preview.playing());
  ASSERT_EQ(errors.count(), 2);
  EXPECT_NE(errors.at(1).at(0).toString().indexOf("preview: fit a model"), -1);
  EXPECT_FALSE(preview.setColormap("no-such-map"));
  ASSERT_EQ(errors.count(), 3);
  EXPECT_NE(errors.at(2).at(0).toString().indexOf("no-such-map"), -1) << errors.at(2).at(0).toString().toStdString();
  EXPECT_EQ(preview.colormap(), "flame");
}

}  // namespace
}  // namespace flame::gui
