// Studio workflow: dark wizard, curation, fit (the same model as flamectl fit), learn (no stall over 100 ms), preview —
// driven through widgets and signals.
#include <gtest/gtest.h>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QSignalSpy>
#include <QSpinBox>
#include <QStandardItemModel>
#include <QTest>

#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "StudioTestSupport.h"
#include "calibration/DarkFile.h"
#include "core/curation/Selection.h"
#include "core/model/ModelFile.h"
#include "core/synthesis/Manipulation.h"
#include "gui/CurationPage.h"
#include "gui/DarkPage.h"
#include "gui/FitPage.h"
#include "gui/FrameView.h"
#include "gui/MainWindow.h"
#include "gui/PreviewPage.h"
#include "gui/StudioSession.h"
#include "gui/TimelineView.h"
#include "support/TestSupport.h"

namespace flame::gui {
namespace {

using test::typePath;
using test::widget;

// The whole workflow through widgets and signals: the dark wizard, a recording opened on the
// Curation page, analysed and saved there, fitted, learned and previewed. No test code touches
// the session: the pages hand over among themselves. The studio's model is then compared with
// the one flamectl fit makes from the same files.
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
  ASSERT_TRUE(calibration::loadDark(darkPath.toStdString()).ok());

  // Curation: the recording opened on the Curation page by typing its path; verdicts for every
  // frame, a chosen run, saved next to the recording with the Save button.
  w.showPage(MainWindow::Curation);
  CurationPage& cur = w.curation();
  typePath(widget<QLineEdit>(cur, "recording"), recording);
  QSignalSpy analyzed(&cur, &CurationPage::analyzed);
  widget<QPushButton>(cur, "analyze")->click();
  ASSERT_TRUE(test::waitFor([&] { return analyzed.count() > 0 || (!cur.busy() && w.errorCount() > 0); }, 300.0));
  ASSERT_NE(cur.selection(), nullptr) << w.lastError().toStdString();
  EXPECT_EQ(cur.recording().toStdString(), recording);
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
  QSignalSpy savedSelection(&cur, &CurationPage::saved);
  auto* saveSelection = widget<QPushButton>(cur, "saveSelection");
  ASSERT_TRUE(saveSelection->isEnabled());
  saveSelection->click();
  ASSERT_EQ(savedSelection.count(), 1) << w.lastError().toStdString();
  const std::string selectionPath = savedSelection.at(0).at(0).toString().toStdString();
  EXPECT_EQ(selectionPath, scratch + "/steady.sel.json");
  ASSERT_TRUE(curation::Selection::load(selectionPath).ok());

  // Fit and learn with the page's buttons; the page says what it fits.
  w.showPage(MainWindow::Fit);
  FitPage& fit = w.fit();
  EXPECT_NE(fit.inputsText().indexOf(QString::fromStdString(recording)), -1) << fit.inputsText().toStdString();
  EXPECT_NE(fit.inputsText().indexOf(QString::fromStdString(selectionPath)), -1) << fit.inputsText().toStdString();
  EXPECT_NE(fit.inputsText().indexOf(darkPath), -1) << fit.inputsText().toStdString();
  QSignalSpy fitted(&fit, &FitPage::fitted);
  widget<QPushButton>(fit, "fit")->click();
  ASSERT_TRUE(test::waitFor([&] { return !fit.busy(); }, 600.0));
  ASSERT_EQ(fitted.count(), 1) << w.lastError().toStdString();
  const std::string studioModel = fitted.at(0).at(0).toString().toStdString();
  ASSERT_NE(fit.model(), nullptr);
  EXPECT_EQ(static_cast<std::size_t>(fit.model()->params().rows()), chosen.length());
  EXPECT_NE(fit.qualityText().indexOf("PSNR"), -1) << fit.qualityText().toStdString();
  std::cout << "reconstruction quality:\n" << fit.qualityText().toStdString() << "\n";
  // The model knows its recording: its rate and start time are set, so synthesis runs at the
  // recording's rate and flamectl report recognises the fitted frames.
  EXPECT_DOUBLE_EQ(fit.model()->source().fps, 40.0);
  EXPECT_FALSE(fit.model()->source().recordingStart.empty());

  // The same inputs through flamectl fit give the same model, to the last digit of params.csv.
  {
    const std::string cliModel = scratch + "/cli.flmodel";
    auto r = test::runFlamectl({"fit", "--in", recording, "--selection", selectionPath, "--dark",
                                darkPath.toStdString(), "--out", cliModel, "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const std::string studioCsv = test::readFile(studioModel + "/params.csv");
    EXPECT_FALSE(studioCsv.empty());
    EXPECT_TRUE(studioCsv == test::readFile(cliModel + "/params.csv")) << "params.csv differ";
    auto a = nlohmann::json::parse(test::readFile(studioModel + "/model.json"));
    auto b = nlohmann::json::parse(test::readFile(cliModel + "/model.json"));
    EXPECT_EQ(a["source"], b["source"]);
    EXPECT_EQ(a["config"], b["config"]);
    EXPECT_EQ(a["fps"], b["fps"]);
    EXPECT_EQ(a["pose"], b["pose"]);
    EXPECT_EQ(a["eigen"], b["eigen"]);
    EXPECT_EQ(test::readFile(studioModel + "/eigenflames.tif"), test::readFile(cliModel + "/eigenflames.tif"));
    auto report = test::runFlamectl(
        {"report", "--model", studioModel, "--in", recording, "--selection", selectionPath, "--json"});
    ASSERT_EQ(report.exitCode, 0) << report.err;
    auto j = nlohmann::json::parse(report.out);
    EXPECT_EQ(j["projected_frames"], 0) << "flamectl report recognises the studio's recording";
    EXPECT_EQ(j["fitted_frames"], chosen.length());
  }

  // Before learning, the preview plays input and reconstruction but cannot synthesize.
  {
    PreviewPage early(w.session());
    EXPECT_NE(early.sourceText().indexOf(QString::fromStdString(studioModel)), -1) << early.sourceText().toStdString();
    early.play();
    ASSERT_TRUE(early.playing()) << w.lastError().toStdString();
    EXPECT_TRUE(test::waitFor([&] { return early.framesShown() >= 5; }, 60.0)) << w.lastError().toStdString();
    early.pause();
    EXPECT_GE(early.framesShown(), 5u);
    EXPECT_EQ(early.synthesizedShown(), 0u);
  }

  fit.setMethod("em-kalman");
  fit.setIterations(15);
  // The order reads "auto" unless the user sets one: flamectl learn's defaults (model::LearnRequest::defaultOptions).
  auto* order = fit.findChild<QSpinBox*>("order");
  ASSERT_NE(order, nullptr);
  EXPECT_EQ(order->text().toStdString(), "auto");
  QSignalSpy learned(&fit, &FitPage::learned);
  QSignalSpy messages(&fit, &FitPage::message);
  test::StallMeter stall;
  widget<QPushButton>(fit, "learn")->click();
  ASSERT_TRUE(test::waitFor([&] { return !fit.busy(); }, 600.0));
  ASSERT_EQ(learned.count(), 1) << w.lastError().toStdString();
  // The page shows the realism report's goals, as flamectl evaluate prints them, and warns of each
  // one missed.
  ASSERT_GE(fit.realismGoalsMissed(), 0) << w.lastError().toStdString();
  auto* realism = fit.findChild<QLabel*>("realism");
  ASSERT_NE(realism, nullptr);
  EXPECT_NE(realism->text().indexOf("Realism goals"), -1) << realism->text().toStdString();
  EXPECT_NE(realism->text().indexOf("flicker"), -1) << realism->text().toStdString();
  int warned = 0;
  for (const auto& m : messages) warned += m.at(0).toString().startsWith("warning: realism goal missed") ? 1 : 0;
  EXPECT_EQ(warned, fit.realismGoalsMissed());
  EXPECT_EQ(realism->text().count("missed:"), fit.realismGoalsMissed());
  std::cout << "realism goals missed on the Fit page: " << fit.realismGoalsMissed() << "\n";
  std::cout << "longest event-loop stall while learning: " << stall.describe() << "\n";
  EXPECT_LT(stall.worstMs(), test::kStallBoundMs);
  // The likelihood chart: the training curve, one point per iteration, and the kept iteration.
  const auto curve = fit.likelihoodCurve();
  ASSERT_FALSE(curve.empty());
  EXPECT_EQ(fit.chartPoints("training"), static_cast<int>(curve.size()));
  EXPECT_GE(fit.keptIteration(), 1);
  EXPECT_LE(fit.keptIteration(), static_cast<int>(curve.size()));
  EXPECT_EQ(fit.chartPoints("kept"), 1);
  int heldOutPoints = 0;
  for (const auto& p : curve) heldOutPoints += p.heldOut ? 1 : 0;
  EXPECT_EQ(fit.chartPoints("held-out"), heldOutPoints);
  std::cout << "likelihood chart: " << curve.size() << " iterations, " << heldOutPoints
            << " held-out points, kept iteration " << fit.keptIteration() << "\n";
  auto model = model::ModelFile::load(studioModel);
  ASSERT_TRUE(model.ok()) << model.error();
  ASSERT_TRUE(model->dynamics().has_value());
  EXPECT_EQ(model->dynamics()->dim(), model->paramCount());
  // Learned as flamectl learn learns by default: K chosen among 2, 3 and 4, toward the light target; and the page
  // says which order it chose.
  EXPECT_EQ(model->dynamics()->regularisation.orders, (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(model->dynamics()->regularisation.target, "light");
  const std::string orderSaid = "learned an order-" + std::to_string(model->dynamics()->order()) +
                                " process (K chosen by cross-validation) toward the light target in ";
  int said = 0;
  for (const auto& m : messages) said += m.at(0).toString().toStdString().rfind(orderSaid, 0) == 0 ? 1 : 0;
  EXPECT_EQ(said, 1) << orderSaid;

  // Preview: the input beside its reconstruction and a synthesized flame, steered by the sliders
  // once it plays; it runs until enough frames were shown (not for a fixed time).
  w.showPage(MainWindow::Preview);
  PreviewPage& preview = w.preview();
  preview.play();
  ASSERT_TRUE(preview.playing()) << w.lastError().toStdString();
  test::StallMeter previewStall;
  EXPECT_TRUE(test::waitFor([&] { return preview.framesShown() >= 20 || !preview.playing(); }, 60.0));
  synthesis::Manipulation steer;
  steer.windStrength = 1.5;
  steer.windDirectionDeg = 180;
  steer.heightScale = 1.2;
  steer.intensityScale = 0.8;
  preview.setManipulation(steer);
  EXPECT_DOUBLE_EQ(preview.manipulation().windStrength, 1.5);
  EXPECT_DOUBLE_EQ(preview.manipulation().heightScale, 1.2);
  // A grey recording's model learned no colour: no "learned" entry, the flame map.
  EXPECT_FALSE(preview.modelHasColour());
  EXPECT_EQ(preview.colormap(), "flame");
  EXPECT_FALSE(preview.setColormap("learned"));
  EXPECT_NE(w.lastError().indexOf("has no learned colour"), -1) << w.lastError().toStdString();
  EXPECT_EQ(preview.colormap(), "flame");
  EXPECT_TRUE(preview.setColormap("ice"));
  const uint64_t steered = preview.framesShown();
  EXPECT_TRUE(test::waitFor([&] { return preview.framesShown() >= steered + 20 || !preview.playing(); }, 60.0));
  preview.pause();
  std::cout << "preview: " << preview.framesShown() << " frames shown (" << preview.synthesizedShown()
            << " synthesized), longest event-loop stall " << previewStall.describe() << "\n";
  EXPECT_GE(preview.framesShown(), 40u) << w.lastError().toStdString();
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
    // Titled as flamectl sidebyside titles it (the same synthesis::sideBySide): a strip above the
    // panels, and the display range in the MP4's comment tag.
    EXPECT_GT(j["height"].get<int>(), model->height() + 16);
    const auto tag = test::run({"ffprobe", "-v", "error", "-show_entries", "format_tags=comment", "-of",
                                "default=noprint_wrappers=1:nokey=1", sbs.toStdString()});
    const auto display = nlohmann::json::parse(tag.out, nullptr, false);
    EXPECT_EQ(display["display"]["mode"], "auto") << tag.out;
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

// Save writes only what the page computed: after an analysis of another recording fails, there
// is nothing to save, and the next pages no longer see the old recording's selection.
TEST(Workflow, SaveWritesOnlyWhatThePageComputed) {
  const std::string scratch = test::scratchDir();
  const std::string recording = scratch + "/steady.flrec";
  std::filesystem::copy(StudioSession::dataDir().toStdString() + "/steady.flrec", recording,
                        std::filesystem::copy_options::recursive);
  MainWindow w;
  w.show();
  w.showPage(MainWindow::Curation);
  CurationPage& cur = w.curation();
  QSignalSpy analyzed(&cur, &CurationPage::analyzed);
  QSignalSpy saved(&cur, &CurationPage::saved);
  typePath(widget<QLineEdit>(cur, "recording"), recording);
  widget<QPushButton>(cur, "analyze")->click();
  ASSERT_TRUE(test::waitFor([&] { return analyzed.count() > 0 || (!cur.busy() && w.errorCount() > 0); }, 300.0));
  ASSERT_NE(cur.selection(), nullptr) << w.lastError().toStdString();
  auto* save = widget<QPushButton>(cur, "saveSelection");
  save->click();
  ASSERT_EQ(saved.count(), 1);
  EXPECT_NE(w.fit().inputsText().indexOf("steady.sel.json"), -1) << w.fit().inputsText().toStdString();

  // Another recording, which cannot be analysed.
  const std::string broken = scratch + "/broken.flrec";
  std::filesystem::create_directories(broken);
  test::writeFile(broken + "/recording.json", "{ not json");
  const int errors = w.errorCount();
  typePath(widget<QLineEdit>(cur, "recording"), broken);
  widget<QPushButton>(cur, "analyze")->click();
  ASSERT_TRUE(test::waitFor([&] { return !cur.busy() && w.errorCount() > errors; }, 60.0));
  EXPECT_EQ(analyzed.count(), 1);
  EXPECT_EQ(cur.selection(), nullptr);
  EXPECT_FALSE(save->isEnabled());
  EXPECT_FALSE(cur.save());
  EXPECT_EQ(saved.count(), 1);
  EXPECT_FALSE(std::filesystem::exists(scratch + "/broken.sel.json"));
  // The Fit page follows: it works on the new recording, with no selection.
  EXPECT_NE(w.fit().inputsText().indexOf(QString::fromStdString(broken)), -1) << w.fit().inputsText().toStdString();
  EXPECT_EQ(w.fit().inputsText().indexOf("steady.sel.json"), -1) << w.fit().inputsText().toStdString();
  EXPECT_NE(w.preview().sourceText().indexOf(QString::fromStdString(broken)), -1)
      << w.preview().sourceText().toStdString();
}

// A model fitted on a colour video is previewed and exported in the colour it learned, as
// flamectl synth does by default, until the user chooses another map; a grey model offers no
// "learned" entry and keeps the flame map. Driven through the pages' widgets.
TEST(PreviewPage, AColourModelIsShownAndExportedInItsLearnedColourUntilTheUserChoosesAnother) {
  const std::string scratch = test::scratchDir();
  // The clipped fixture's colour video (an 8-bit camera, white clipped cores, orange edges).
  auto gen = test::runFlamectl({"fixtures", "generate", "--kind", "clipped", "--frames", "80", "--size", "128x128",
                                "--seed", "3", "--out", scratch + "/c.flrec", "--video", scratch + "/c.avi"});
  ASSERT_EQ(gen.exitCode, 0) << gen.err;
  MainWindow w;
  w.show();
  ASSERT_EQ(test::fitTypedRecording(w, scratch + "/c.avi"), "");
  FitPage& fit = w.fit();
  ASSERT_TRUE(fit.model()->colour().has_value()) << "the fit learned no colour from " << scratch << "/c.avi";
  fit.setMethod("least-squares");
  QSignalSpy learned(&fit, &FitPage::learned);
  widget<QPushButton>(fit, "learn")->click();
  ASSERT_TRUE(test::waitFor([&] { return !fit.busy(); }, 600.0));
  ASSERT_EQ(learned.count(), 1) << w.lastError().toStdString();

  w.showPage(MainWindow::Preview);
  PreviewPage& preview = w.preview();
  auto* box = preview.findChild<QComboBox*>("colormap");
  ASSERT_NE(box, nullptr);
  const int learnedItem = box->findText("learned");
  ASSERT_GE(learnedItem, 0);
  EXPECT_TRUE(preview.modelHasColour());
  EXPECT_TRUE(qobject_cast<QStandardItemModel*>(box->model())->item(learnedItem)->isEnabled());
  EXPECT_EQ(preview.colormap(), "learned");
  EXPECT_EQ(box->currentText(), "learned");

  // The synthesized panel in the learned colour: the flame's brightest pixels near white, its dim
  // ones orange (red over blue); the flame map at the same pixels is redder at the core.
  preview.play();
  ASSERT_TRUE(preview.playing()) << w.lastError().toStdString();
  ASSERT_TRUE(test::waitFor([&] { return preview.synthesizedShown() >= 10 || !preview.playing(); }, 60.0));
  auto* synthesized = preview.findChild<FrameView*>("synthesized");
  ASSERT_NE(synthesized, nullptr);
  auto coreAndEdge = [](const QImage& img) {
    std::vector<QRgb> px;
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x)
        if (const QRgb c = img.pixel(x, y); std::max({qRed(c), qGreen(c), qBlue(c)}) >= 40) px.push_back(c);
    std::sort(px.begin(), px.end(), [](QRgb a, QRgb b) { return qGray(a) < qGray(b); });
    return std::make_pair(px.empty() ? QRgb(0) : px.back(), px.empty() ? QRgb(0) : px[px.size() / 5]);
  };
  const auto [core, edge] = coreAndEdge(synthesized->image());
  std::printf("preview, learned colour: core RGB (%d, %d, %d), edge RGB (%d, %d, %d)\n", qRed(core), qGreen(core),
              qBlue(core), qRed(edge), qGreen(edge), qBlue(edge));
  EXPECT_GE(std::min({qRed(core), qGreen(core), qBlue(core)}), 180) << "a white core";
  EXPECT_GT(qRed(edge), qBlue(edge) + 40) << "an orange edge";

  // Exported in the learned colour, on the absolute range it was learned on.
  auto comment = [](const std::string& file) {
    const auto tag = test::run({"ffprobe", "-v", "error", "-show_entries", "format_tags=comment", "-of",
                                "default=noprint_wrappers=1:nokey=1", file});
    EXPECT_EQ(tag.exitCode, 0) << tag.err;
    return nlohmann::json::parse(tag.out, nullptr, false);
  };
  QSignalSpy exported(&preview, &PreviewPage::exported);
  const std::string learnedMp4 = scratch + "/learned.mp4", flameMp4 = scratch + "/flame.mp4";
  ASSERT_TRUE(preview.exportTo(QString::fromStdString(learnedMp4), 20)) << w.lastError().toStdString();
  ASSERT_TRUE(test::waitFor([&] { return exported.count() > 0; }, 120.0));
  EXPECT_TRUE(exported.at(0).at(0).toBool()) << w.lastError().toStdString();
  if (test::haveProgram("ffprobe")) {
    const auto j = comment(learnedMp4);
    EXPECT_EQ(j["colour"], "learned") << j;
    EXPECT_EQ(j["display"]["mode"], "absolute") << j;
  }

  // The user chooses the flame map in the box: the panel and the export follow.
  const uint64_t before = preview.synthesizedShown();
  box->setCurrentIndex(box->findText("flame"));
  emit box->activated(box->currentIndex());
  EXPECT_EQ(preview.colormap(), "flame");
  ASSERT_TRUE(test::waitFor([&] { return preview.synthesizedShown() >= before + 5 || !preview.playing(); }, 60.0));
  const auto [flameCore, flameEdge] = coreAndEdge(synthesized->image());
  std::printf("preview, flame map: core RGB (%d, %d, %d)\n", qRed(flameCore), qGreen(flameCore), qBlue(flameCore));
  EXPECT_NE(flameCore, core) << "the panel follows the box";
  preview.pause();
  ASSERT_TRUE(preview.exportTo(QString::fromStdString(flameMp4), 20)) << w.lastError().toStdString();
  ASSERT_TRUE(test::waitFor([&] { return exported.count() > 1; }, 120.0));
  EXPECT_TRUE(exported.at(1).at(0).toBool()) << w.lastError().toStdString();
  if (test::haveProgram("ffprobe")) EXPECT_EQ(comment(flameMp4)["colour"], "flame");

  // The user's choice is kept; "learned" again is the default, which persists as each model's own.
  EXPECT_TRUE(preview.setColormap("learned"));
  EXPECT_EQ(preview.colormap(), "learned");
  {
    QSettings settings;
    preview.saveSettings(settings);
    PreviewPage restored(w.session());
    restored.loadSettings(settings);
    EXPECT_EQ(restored.colormap(), "learned");
  }
}

// Export and play without a fitted model are refused with a message naming what is missing.
TEST(PreviewPage, RefusesWithoutAModel) {
  StudioSession session;
  PreviewPage preview(session);
  QSignalSpy errors(&preview, &PreviewPage::errorOccurred);
  EXPECT_FALSE(preview.exportTo(QString::fromStdString(test::scratchDir() + "/out.mp4"), 10));
  ASSERT_EQ(errors.count(), 1);
  EXPECT_NE(errors.at(0).at(0).toString().indexOf("export: fit a model"), -1)
      << errors.at(0).at(0).toString().toStdString();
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
