// Studio camera page: frames arrive from a replay and the demo camera, recording 300 frames, no event-loop stall,
// recording while live keeps the camera open and live, software triggers from the Trigger box, errors shown.
#include <gtest/gtest.h>
#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFileInfo>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <iostream>

#include "StudioTestSupport.h"
#include "capture/AutoExposure.h"
#include "capture/CaptureSource.h"
#include "capture/RecordingReader.h"
#include "gui/CameraPage.h"
#include "gui/DisplayMapper.h"
#include "gui/FrameView.h"
#include "gui/MainWindow.h"
#include "gui/PreviewWorker.h"
#include "gui/SourceController.h"
#include "gui/StudioSession.h"
#include "support/GigeFakes.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

namespace flame::gui {
namespace {

TEST(DisplayMapper, StretchesHighlightsSaturationAndCountsEveryPixel) {
  capture::Frame f;
  f.info.bitDepth = 12;
  f.image = cv::Mat(4, 4, CV_16UC1, cv::Scalar(1000));
  f.image.at<uint16_t>(0, 0) = 4095;
  f.image.at<uint16_t>(1, 1) = 2000;
  DisplayRange manual;
  manual.autoStretch = false;
  manual.low = 1000;
  manual.high = 2000;
  const DisplayFrame d = mapForDisplay(f, manual);
  ASSERT_EQ(d.image.size(), QSize(4, 4));
  EXPECT_EQ(d.image.pixel(0, 0), qRgb(255, 0, 0));  // saturated: red
  EXPECT_EQ(d.image.pixel(1, 1), qRgb(255, 255, 255));
  EXPECT_EQ(d.image.pixel(2, 2), qRgb(0, 0, 0));
  EXPECT_EQ(d.saturated, 1u);
  uint64_t total = 0;
  for (uint32_t c : d.histogram) total += c;
  EXPECT_EQ(total, 16u);
  manual.markSaturated = false;
  EXPECT_EQ(mapForDisplay(f, manual).image.pixel(0, 0), qRgb(255, 255, 255));
  const DisplayFrame stretched = mapForDisplay(f, DisplayRange{});
  EXPECT_EQ(stretched.low, 1000);
  EXPECT_GT(stretched.high, stretched.low);
}

// Records 300 frames through the page and checks the recording on disk; the event loop must never
// stall for more than 100 ms meanwhile (the figure is printed).
void recordThroughPage(MainWindow& w, const QString& uri, const std::string& scratch) {
  CameraPage& cam = w.camera();
  cam.openSource(uri);
  ASSERT_TRUE(test::waitFor([&] { return cam.framesShown() >= 5; }, 30.0))
      << "no frames shown from " << uri.toStdString() << "; last error: " << w.lastError().toStdString();
  EXPECT_TRUE(cam.isLive());
  EXPECT_FALSE(cam.view().image().isNull());

  cam.setRecordFolder(QString::fromStdString(scratch));
  cam.setRecordName("take");
  cam.setRecordFrames(300);
  QSignalSpy finished(&cam, &CameraPage::recordingFinished);
  test::StallMeter stall;
  const uint64_t shownBefore = cam.framesShown();
  cam.startRecording();
  ASSERT_TRUE(cam.isRecording()) << w.lastError().toStdString();
  ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 90.0)) << "recording did not finish";
  EXPECT_TRUE(finished.at(0).at(0).toBool()) << w.lastError().toStdString();
  std::cout << uri.toStdString() << ": longest event-loop stall while recording at 40 fps: " << stall.describe()
            << "\n";
  ::testing::Test::RecordProperty("stall_ms", std::to_string(stall.worstMs()));
  EXPECT_LT(stall.worstMs(), test::kStallBoundMs);
  EXPECT_GT(cam.framesShown(), shownBefore + 50) << "the preview did not follow the recording";

  const std::string path = scratch + "/take.flrec";
  EXPECT_EQ(cam.lastRecording().toStdString(), path);
  EXPECT_EQ(w.session().recording().toStdString(), path);
  auto rec = capture::RecordingReader::open(path);
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->size(), 300u);
  EXPECT_FALSE((*rec)->interrupted());
  capture::Frame f;
  ASSERT_TRUE((*rec)->read(299, f).ok());
  EXPECT_EQ(f.image.type(), CV_16UC1);
  // The live view comes back after the recording.
  EXPECT_TRUE(test::waitFor([&] { return cam.isLive(); }, 20.0));
}

TEST(CameraPage, ReplayRecords300FramesWithoutStalling) {
  const std::string scratch = test::scratchDir();
  const std::string replay = scratch + "/source.flrec";
  test::writeSyntheticRecording(replay, 128, 128, 320, 40.0);
  MainWindow w;
  w.show();
  recordThroughPage(w, QString::fromStdString("replay:" + replay), scratch);
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

TEST(CameraPage, DemoCameraRecords300FramesWithoutStalling) {
  if (!test::haveDemoCamera()) GTEST_SKIP() << "the demo camera (fake:demo) is not built in";
  test::LoopbackLock lock;  // the demo camera binds 127.0.0.1:3956, as the other GigE tests' fakes do
  const std::string scratch = test::scratchDir();
  const std::string replay = scratch + "/demo-source.flrec";
  test::writeSyntheticRecording(replay, 128, 128, 40, 40.0);
  MainWindow w;
  w.show();
  recordThroughPage(w, QString::fromStdString("fake:demo?recording=" + replay), scratch);
  // 12-bit by default, as flamectl record: the page shows the demo camera's five formats with the
  // packed 12-bit one chosen, records it, and shows the measured rate.
  auto* format = w.camera().findChild<QComboBox*>("pixelFormat");
  ASSERT_NE(format, nullptr);
  EXPECT_EQ(format->currentText().toStdString(), "Mono12p");
  for (const char* f : {"Mono8", "Mono12", "Mono12Packed", "Mono12p", "Mono16"}) EXPECT_GE(format->findText(f), 0) << f;
  auto rec = capture::RecordingReader::open(scratch + "/take.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->info().pixelFormat, "Mono12p");
  EXPECT_EQ((*rec)->info().bitDepth, 12);
  auto* status = w.camera().findChild<QLabel*>("recordStatus");
  ASSERT_NE(status, nullptr);
  EXPECT_NE(status->text().indexOf("fps measured"), -1) << status->text().toStdString();
}

// The "Keep incomplete frames" box decides what a camera that loses packets records: with it
// unchecked, frames that lost packets are dropped (and counted); checked, they are kept with the
// lines that arrived. Against arv-fake-gv-camera-0.8 losing 2 % of its packets, through the box (a
// 512x512 frame is 16 of the large packets a loopback camera is given: 40 frames lose about 13).
TEST(CameraPage, KeepIncompleteFramesDecidesWhatALossyCameraRecords) {
  test::LoopbackLock lock;
  test::ExternalFake fake(20);
  ASSERT_EQ(fake.waitUntilUp(), "");
  const std::string scratch = test::scratchDir();
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  ASSERT_EQ(test::openLive(w, "aravis:127.0.0.1", 3), "");
  auto* keep = cam.findChild<QCheckBox*>("keepIncomplete");
  ASSERT_NE(keep, nullptr);
  EXPECT_TRUE(keep->isChecked()) << "keeping incomplete frames is the default";
  cam.setRecordFolder(QString::fromStdString(scratch));
  cam.setRecordFrames(40);
  for (const bool keepThem : {false, true}) {
    if (keep->isChecked() != keepThem) keep->click();
    ASSERT_EQ(keep->isChecked(), keepThem);
    const std::string name = keepThem ? "keep" : "drop";
    cam.setRecordName(QString::fromStdString(name));
    QSignalSpy finished(&cam, &CameraPage::recordingFinished);
    cam.startRecording();
    ASSERT_TRUE(cam.isRecording()) << w.lastError().toStdString();
    ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 120.0)) << name << ": the recording did not finish";
    ASSERT_TRUE(finished.at(0).at(0).toBool()) << name << ": " << w.lastError().toStdString();
    auto rec = capture::RecordingReader::open(scratch + "/" + name + ".flrec");
    ASSERT_TRUE(rec.ok()) << rec.error();
    const capture::RecordingInfo& info = (*rec)->info();
    EXPECT_EQ(info.incompleteFrames, name);
    EXPECT_EQ((*rec)->size(), 40u);
    uint64_t incompletePages = 0;
    for (const auto& page : (*rec)->frames()) incompletePages += page.info.status != capture::FrameStatus::Complete;
    EXPECT_EQ(incompletePages, info.framesIncomplete) << name;
    std::cout << name << ": " << (*rec)->size() << " pages, " << incompletePages << " incomplete, "
              << info.framesDropped << " dropped\n";
    if (keepThem) {
      EXPECT_GT(incompletePages, 0u) << "no frame lost a packet at 2 % loss: the test shows nothing";
    } else {
      EXPECT_EQ(incompletePages, 0u) << "an incomplete frame was recorded with the box unchecked";
      EXPECT_GT(info.framesDropped, 0u) << "the frames that lost packets were not counted as dropped";
    }
    ASSERT_TRUE(test::waitFor([&] { return cam.isLive(); }, 20.0));
  }
}

// Record on the Camera page while the demo camera is live: the live view goes on showing the
// camera throughout (never paused, its frame ids always rising: a reopened demo camera would
// count from the start again), the camera is opened once for two recordings, one stopped with
// Stop and one by its frame count, and each recording is an unbroken run of the camera's frames
// that starts after the last frame shown before Record and ends before the live view's next ones.
TEST(CameraPage, RecordingWhileLiveKeepsTheDemoCameraOpenAndLiveAndLosesNoFrame) {
  if (!test::haveDemoCamera()) GTEST_SKIP() << "the demo camera (fake:demo) is not built in";
  test::LoopbackLock lock;
  const std::string scratch = test::scratchDir();
  const std::string replay = scratch + "/demo-source.flrec";
  test::writeSyntheticRecording(replay, 128, 128, 40, 40.0);
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  QSignalSpy opened(&cam, &CameraPage::sourceOpened);
  QSignalSpy liveChanges(&cam.controller(), &SourceController::liveChanged);
  // The frame ids the live view shows ("frame N · …" above the image), in order, and how many
  // were shown while the page did not say it was live.
  std::vector<uint64_t> shown;
  int shownNotLive = 0;
  bool watchLive = false;
  QObject::connect(&cam.preview(), &PreviewWorker::frameReady, &cam, [&] {
    const QString title = cam.view().title();
    if (!title.startsWith("frame ")) return;
    bool ok = false;
    const uint64_t id = title.mid(6, title.indexOf(' ', 6) - 6).toULongLong(&ok);
    if (!ok || (!shown.empty() && shown.back() == id)) return;
    shown.push_back(id);
    if (watchLive && !cam.isLive()) ++shownNotLive;
  });
  cam.openSource(QString::fromStdString("fake:demo?recording=" + replay));
  ASSERT_TRUE(test::waitFor([&] { return shown.size() >= 10 && cam.isLive(); }, 30.0)) << w.lastError().toStdString();
  watchLive = true;
  cam.setRecordFolder(QString::fromStdString(scratch));

  // Until Stop, then 60 frames.
  struct Take {
    std::string name;
    int frames;
    uint64_t shownBefore = 0;
  };
  std::vector<Take> takes = {{"until-stop", 0}, {"sixty", 60}};
  for (Take& take : takes) {
    cam.setRecordName(QString::fromStdString(take.name));
    cam.setRecordFrames(take.frames);
    QSignalSpy finished(&cam, &CameraPage::recordingFinished);
    take.shownBefore = shown.back();
    cam.startRecording();
    ASSERT_TRUE(cam.isRecording()) << w.lastError().toStdString();
    if (take.frames == 0) {
      const std::size_t n = shown.size();
      ASSERT_TRUE(test::waitFor([&] { return shown.size() >= n + 30; }, 60.0)) << "the live view stopped recording";
      cam.stopRecording();
    }
    ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 90.0)) << take.name << " did not finish";
    EXPECT_TRUE(finished.at(0).at(0).toBool()) << take.name << ": " << w.lastError().toStdString();
    const std::size_t n = shown.size();
    ASSERT_TRUE(test::waitFor([&] { return shown.size() >= n + 10; }, 30.0)) << "no live view after " << take.name;
  }

  EXPECT_EQ(opened.count(), 1) << "the source was opened again";
  for (const QList<QVariant>& change : liveChanges) EXPECT_TRUE(change.at(0).toBool()) << "the live view paused";
  EXPECT_EQ(shownNotLive, 0);
  EXPECT_TRUE(std::is_sorted(shown.begin(), shown.end()) &&
              std::adjacent_find(shown.begin(), shown.end()) == shown.end())
      << "the frame ids shown went back: the camera restarted";
  uint64_t previousEnd = 0;
  for (const Take& take : takes) {
    const std::string path = scratch + "/" + take.name + ".flrec";
    const std::vector<uint64_t> ids = test::recordedIds(path);
    ASSERT_FALSE(ids.empty()) << take.name;
    EXPECT_TRUE(test::consecutive(ids)) << take.name << " has a gap";
    if (take.frames) EXPECT_EQ(ids.size(), static_cast<std::size_t>(take.frames));
    EXPECT_GT(ids.front(), take.shownBefore) << take.name << " starts before the frame shown when Record was pressed";
    EXPECT_GT(ids.front(), previousEnd);
    EXPECT_GT(shown.back(), ids.back()) << "nothing shown after " << take.name;
    const bool shownDuring =
        std::any_of(shown.begin(), shown.end(), [&](uint64_t id) { return id >= ids.front() && id <= ids.back(); });
    EXPECT_TRUE(shownDuring) << "the live view showed nothing while " << take.name << " recorded";
    auto rec = capture::RecordingReader::open(path);
    ASSERT_TRUE(rec.ok()) << rec.error();
    EXPECT_EQ((*rec)->info().framesDropped, 0u) << take.name;
    EXPECT_EQ((*rec)->info().framesReceived, ids.size()) << take.name;
    EXPECT_EQ((*rec)->info().stopReason, take.frames ? capture::kStopFrameCount : capture::kStopRequested);
    std::cout << take.name << ": frames " << ids.front() << "…" << ids.back() << ", the last shown before Record "
              << take.shownBefore << "\n";
    previousEnd = ids.back();
  }
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

// The Binning and Decimation boxes: disabled for a replay (it cannot bin), offered by the demo
// camera within its range; Apply bins the live frames, and Record records them binned.
TEST(CameraPage, TheBinningBoxIsEnabledOnlyForACameraThatBinsAndApplyShrinksTheLiveFrames) {
  test::LoopbackLock lock;
  const std::string scratch = test::scratchDir();
  const std::string replay = scratch + "/demo-source.flrec";
  test::writeSyntheticRecording(replay, 256, 192, 40, 40.0);  // binned, still above ~8 KB a frame
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  auto* binning = cam.findChild<QComboBox*>("binning");
  auto* decimation = cam.findChild<QComboBox*>("decimation");
  auto* apply = cam.findChild<QPushButton*>("apply");
  ASSERT_NE(binning, nullptr);
  ASSERT_NE(decimation, nullptr);
  QSignalSpy opened(&cam, &CameraPage::sourceOpened);
  cam.openSource(QString::fromStdString("replay:" + replay));
  ASSERT_TRUE(test::waitFor([&] { return opened.count() > 0 && cam.framesShown() >= 2; }, 30.0))
      << w.lastError().toStdString();
  EXPECT_FALSE(binning->isEnabled()) << "a replay cannot bin";
  EXPECT_FALSE(decimation->isEnabled());
  EXPECT_NE(binning->toolTip().indexOf("no BinningHorizontal"), -1) << binning->toolTip().toStdString();

  cam.openSource(QString::fromStdString("fake:demo?recording=" + replay));
  ASSERT_TRUE(test::waitFor(
      [&] { return opened.count() > 1 && cam.isLive() && binning->isEnabled() && cam.framesShown() >= 5; }, 30.0))
      << w.lastError().toStdString();
  EXPECT_EQ(binning->currentText(), "1x1");
  ASSERT_GE(binning->findText("2x2"), 0);
  EXPECT_TRUE(decimation->isEnabled());
  binning->setCurrentText("2x2");
  apply->click();
  ASSERT_TRUE(test::waitFor(
      [&] { return cam.controller().snapshot().info.width == 128 && cam.preview().latestRaw().image.cols == 128; },
      30.0))
      << "the live frames did not shrink: " << w.lastError().toStdString();
  EXPECT_EQ(cam.preview().latestRaw().image.rows, 96);
  EXPECT_EQ(binning->currentText(), "2x2") << "the box shows what the camera read back";

  cam.setRecordFolder(QString::fromStdString(scratch));
  cam.setRecordName("binned");
  cam.setRecordFrames(5);
  QSignalSpy finished(&cam, &CameraPage::recordingFinished);
  cam.startRecording();
  ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 60.0)) << w.lastError().toStdString();
  EXPECT_TRUE(finished.at(0).at(0).toBool()) << w.lastError().toStdString();
  auto rec = capture::RecordingReader::open(scratch + "/binned.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->info().binning, (capture::PixelFactor{2, 2}));
  EXPECT_EQ((*rec)->width(), 128);
  EXPECT_EQ((*rec)->info().framesIncomplete, 0u);
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

// The Takes box queues recordings NAME-001.flrec … with "take k of N" shown as they run; Stop
// during a run ends the take running (whole) and starts no other.
TEST(CameraPage, TakesQueueRecordingsShowWhichTakeRunsAndStopEndsTheRun) {
  test::LoopbackLock lock;
  const std::string scratch = test::scratchDir();
  const std::string replay = scratch + "/demo-source.flrec";
  test::writeSyntheticRecording(replay, 128, 96, 40, 40.0);
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  cam.openSource(QString::fromStdString("fake:demo?recording=" + replay));
  ASSERT_TRUE(test::waitFor([&] { return cam.isLive() && cam.framesShown() >= 3; }, 30.0))
      << w.lastError().toStdString();
  auto* status = cam.findChild<QLabel*>("recordStatus");
  auto* takes = cam.findChild<QSpinBox*>("takes");
  auto* record = cam.findChild<QPushButton*>("record");
  ASSERT_NE(takes, nullptr);
  ASSERT_NE(cam.findChild<QDoubleSpinBox*>("takeInterval"), nullptr);
  QStringList seen;
  QObject::connect(&cam.controller(), &SourceController::recordProgress, &cam,
                   [&] { seen << status->text(); });  // after the page's own slot: the text it shows
  cam.setRecordFolder(QString::fromStdString(scratch));
  cam.setRecordName("run");
  cam.setRecordFrames(5);
  cam.setRecordTakes(3, 0.5);
  {
    QSignalSpy finished(&cam, &CameraPage::recordingFinished);
    cam.startRecording();
    EXPECT_FALSE(takes->isEnabled()) << "the Takes box stays editable while takes run";
    ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 90.0)) << w.lastError().toStdString();
    EXPECT_TRUE(finished.at(0).at(0).toBool()) << w.lastError().toStdString();
  }
  for (int k = 1; k <= 3; ++k) {
    EXPECT_TRUE(seen.filter(QString("take %1 of 3").arg(k)).size() > 0) << "no 'take " << k << " of 3' shown";
    auto rec = capture::RecordingReader::open(scratch + "/run-00" + std::to_string(k) + ".flrec");
    ASSERT_TRUE(rec.ok()) << rec.error();
    EXPECT_EQ((*rec)->size(), 5u);
  }
  ASSERT_EQ(cam.lastTakes().size(), 3);
  EXPECT_EQ(cam.lastRecording().toStdString(), scratch + "/run-003.flrec");
  EXPECT_NE(status->text().indexOf("3 of 3 takes"), -1) << status->text().toStdString();
  EXPECT_TRUE(takes->isEnabled());

  // A minute apart: Stop once the first take is written ends the run there.
  cam.setRecordName("stopped");
  cam.setRecordTakes(3, 60.0);
  QSignalSpy finished(&cam, &CameraPage::recordingFinished);
  cam.startRecording();
  const std::string first = scratch + "/stopped-001.flrec";
  ASSERT_TRUE(test::waitFor(
      [&] {
        auto rec = capture::RecordingReader::open(first);
        return rec.ok() && (*rec)->info().complete;
      },
      60.0))
      << w.lastError().toStdString();
  ASSERT_TRUE(cam.isRecording()) << "the run ended after one take";
  record->click();  // Stop
  ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 10.0)) << "Stop did not end the wait for take 2";
  EXPECT_FALSE(QFileInfo::exists(QString::fromStdString(scratch + "/stopped-002.flrec")));
  EXPECT_EQ(cam.lastTakes().size(), 1);
  EXPECT_NE(status->text().indexOf("1 of 3 takes"), -1) << status->text().toStdString();
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

TEST(CameraPage, ErrorsAreShownNamingTheSource) {
  MainWindow w;
  w.show();
  w.camera().openSource("replay:/no/such/take.flrec");
  ASSERT_TRUE(test::waitFor([&] { return w.errorCount() > 0; }, 20.0));
  EXPECT_NE(w.lastError().toStdString().find("/no/such/take.flrec"), std::string::npos) << w.lastError().toStdString();
  w.camera().setRecordName("   ");
  w.camera().startRecording();
  EXPECT_FALSE(w.camera().isRecording());
  EXPECT_NE(w.lastError().toStdString().find("record:"), std::string::npos) << w.lastError().toStdString();
  EXPECT_TRUE(w.camera().snapshot().isEmpty());
  EXPECT_NE(w.lastError().toStdString().find("snapshot"), std::string::npos);
}

TEST(CameraPage, SnapshotWritesThe16BitFrame) {
  const std::string scratch = test::scratchDir();
  const std::string replay = scratch + "/source.flrec";
  test::writeSyntheticRecording(replay, 64, 48, 40, 40.0);
  MainWindow w;
  w.camera().setRecordFolder(QString::fromStdString(scratch));
  w.camera().openSource(QString::fromStdString("replay:" + replay));
  ASSERT_TRUE(test::waitFor([&] { return w.camera().framesShown() >= 2; }, 20.0)) << w.lastError().toStdString();
  const QString path = w.camera().snapshot();
  ASSERT_FALSE(path.isEmpty()) << w.lastError().toStdString();
  const cv::Mat png = cv::imread(path.toStdString(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(png.type(), CV_16UC1);
  EXPECT_EQ(png.cols, 64);
  EXPECT_EQ(png.rows, 48);
}

// The Trigger box on the Camera page, through its widgets, against the demo camera: software mode
// stops the free-running frames, each click of Trigger brings one frame to the live view and the
// counters count it against the trigger; Record in software mode sends its own triggers, one frame
// each; free-run again and the frames flow.
TEST(CameraPage, TheTriggerButtonBringsOneFrameInSoftwareModeAndTheCountersCountItAgainstTheTrigger) {
  if (!test::haveDemoCamera()) GTEST_SKIP() << "the demo camera (fake:demo) is not built in";
  test::LoopbackLock lock;
  const std::string scratch = test::scratchDir();
  const std::string replay = scratch + "/demo-source.flrec";
  test::writeSyntheticRecording(replay, 64, 48, 20, 40.0);
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  cam.openSource(QString::fromStdString("fake:demo?recording=" + replay));
  ASSERT_TRUE(test::waitFor([&] { return cam.framesShown() >= 3 && cam.isLive(); }, 30.0))
      << w.lastError().toStdString();
  auto* mode = cam.findChild<QComboBox*>("triggerMode");
  auto* activation = cam.findChild<QComboBox*>("triggerActivation");
  auto* button = cam.findChild<QPushButton*>("softwareTrigger");
  auto* counters = cam.findChild<QLabel*>("counters");
  ASSERT_TRUE(mode && activation && button && counters);
  EXPECT_EQ(mode->currentText().toStdString(), "free-run");
  EXPECT_GE(mode->findText("software"), 0);
  EXPECT_GE(mode->findText("Line0"), 0) << "the camera's trigger line is offered";
  EXPECT_FALSE(button->isEnabled()) << "Trigger is for software mode only";
  EXPECT_FALSE(activation->isEnabled()) << "an activation is for a line only";

  auto choose = [&](const QString& text) {
    const int i = mode->findText(text);
    ASSERT_GE(i, 0) << text.toStdString();
    mode->setCurrentIndex(i);
    emit mode->activated(i);
  };
  choose("software");
  ASSERT_TRUE(test::waitFor([&] { return button->isEnabled() && cam.isLive(); }, 20.0)) << w.lastError().toStdString();
  ASSERT_EQ(cam.controller().snapshot().info.trigger.mode, capture::TriggerMode::Software);
  ASSERT_TRUE(test::waitFor([&] { return counters->text().contains("triggers sent 0 · frames 0 · missed 0"); }, 10.0))
      << counters->text().toStdString();
  for (int n = 1; n <= 4; ++n) {
    const uint64_t shown = cam.framesShown();
    button->click();
    const QString want = QString("triggers sent %1 · frames %1 · missed 0").arg(n);
    ASSERT_TRUE(test::waitFor([&] { return counters->text().contains(want) && cam.framesShown() > shown; }, 10.0))
        << "trigger " << n << ": " << counters->text().toStdString() << "; " << w.lastError().toStdString();
  }
  const capture::TriggerCounts counts = cam.controller().snapshot().triggers;
  EXPECT_EQ(counts.answered, 4u);
  EXPECT_EQ(counts.extra, 0u) << "the camera sent frames no trigger asked for";
  std::cout << "Trigger button: " << counts.sent << " triggers, " << counts.answered << " frames, " << counts.missed
            << " missed\n";

  // Record 6 frames in software mode: the recorder sends 6 triggers at the Record rate.
  auto* rate = cam.findChild<QDoubleSpinBox*>("triggerRate");
  ASSERT_NE(rate, nullptr);
  EXPECT_TRUE(rate->isEnabled());
  const double cameraFps = cam.controller().snapshot().info.fps;
  EXPECT_GT(cameraFps, 10.0);
  EXPECT_NEAR(rate->value(), cameraFps, 0.01) << "the Record rate is not the camera's frame rate by default";
  rate->setValue(10.0);
  cam.setRecordFolder(QString::fromStdString(scratch));
  cam.setRecordName("triggered");
  cam.setRecordFrames(6);
  QSignalSpy finished(&cam, &CameraPage::recordingFinished);
  cam.startRecording();
  ASSERT_TRUE(cam.isRecording()) << w.lastError().toStdString();
  EXPECT_FALSE(button->isEnabled()) << "while recording, the recorder sends the triggers";
  ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 60.0)) << "the triggered recording did not finish";
  EXPECT_TRUE(finished.at(0).at(0).toBool()) << w.lastError().toStdString();
  auto rec = capture::RecordingReader::open(scratch + "/triggered.flrec");
  ASSERT_TRUE(rec.ok()) << rec.error();
  EXPECT_EQ((*rec)->size(), 6u);
  ASSERT_TRUE((*rec)->info().trigger.has_value());
  EXPECT_EQ((*rec)->info().trigger->settings.mode, capture::TriggerMode::Software);
  EXPECT_EQ((*rec)->info().trigger->sent, 6u);
  EXPECT_EQ((*rec)->info().trigger->missed, 0u);
  EXPECT_EQ((*rec)->info().framesDropped, 0u);

  // Free-run again: the button is off and the frames flow by themselves.
  ASSERT_TRUE(test::waitFor([&] { return cam.isLive() && !cam.isRecording(); }, 20.0));
  choose("free-run");
  ASSERT_TRUE(test::waitFor([&] { return !button->isEnabled() && cam.isLive(); }, 20.0)) << w.lastError().toStdString();
  const uint64_t shown = cam.framesShown();
  EXPECT_TRUE(test::waitFor([&] { return cam.framesShown() >= shown + 10; }, 20.0)) << "free-run did not resume";
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

// The same Trigger box against arv-fake-gv-camera-0.8, which takes its trigger settings and
// software triggers over GVCP from another process.
TEST(CameraPage, TheTriggerButtonWorksOnTheExternalFakeCamera) {
  test::LoopbackLock lock;
  test::ExternalFake fake(0);
  ASSERT_EQ(fake.waitUntilUp(), "");
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  ASSERT_EQ(test::openLive(w, "aravis:127.0.0.1", 3), "");
  auto* mode = cam.findChild<QComboBox*>("triggerMode");
  auto* button = cam.findChild<QPushButton*>("softwareTrigger");
  auto* counters = cam.findChild<QLabel*>("counters");
  ASSERT_TRUE(mode && button && counters);
  const int software = mode->findText("software");
  ASSERT_GE(software, 0);
  EXPECT_GE(mode->findText("Line0"), 0);
  mode->setCurrentIndex(software);
  emit mode->activated(software);
  ASSERT_TRUE(test::waitFor([&] { return button->isEnabled() && cam.isLive(); }, 20.0)) << w.lastError().toStdString();
  for (int n = 1; n <= 2; ++n) {
    const uint64_t shown = cam.framesShown();
    button->click();
    const QString want = QString("triggers sent %1 · frames %1 · missed 0").arg(n);
    ASSERT_TRUE(test::waitFor([&] { return counters->text().contains(want) && cam.framesShown() > shown; }, 10.0))
        << "trigger " << n << ": " << counters->text().toStdString() << "; " << w.lastError().toStdString();
  }
  EXPECT_EQ(cam.controller().snapshot().triggers.extra, 0u);
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

// The external arv-fake-gv-camera-0.8, driven from the studio's widgets: Binning where it has the
// features (it reads 2x2 back and streams the halved region; its pixels ignore binning) and
// Decimation disabled where it has none, Auto exposure converging on it, and queued takes.
TEST(CameraPage, OnTheExternalFakeCameraBinningAutoExposureAndTakesWorkFromTheStudio) {
  test::LoopbackLock lock;
  test::ExternalFake fake(0);
  ASSERT_EQ(fake.waitUntilUp(), "");
  const std::string scratch = test::scratchDir();
  MainWindow w;
  w.show();
  CameraPage& cam = w.camera();
  ASSERT_EQ(test::openLive(w, "aravis:127.0.0.1", 3), "");
  auto* binning = cam.findChild<QComboBox*>("binning");
  auto* decimation = cam.findChild<QComboBox*>("decimation");
  auto* apply = cam.findChild<QPushButton*>("apply");
  auto* toggle = cam.findChild<QCheckBox*>("autoExposure");
  ASSERT_TRUE(binning && decimation && apply && toggle);
  ASSERT_TRUE(test::waitFor([&] { return binning->isEnabled(); }, 30.0)) << w.lastError().toStdString();
  const int width = cam.controller().snapshot().info.width, height = cam.controller().snapshot().info.height;
  EXPECT_FALSE(decimation->isEnabled()) << "the external fake has no DecimationHorizontal";
  EXPECT_NE(decimation->toolTip().indexOf("no DecimationHorizontal"), -1) << decimation->toolTip().toStdString();

  binning->setCurrentText("2x2");
  apply->click();
  ASSERT_TRUE(test::waitFor(
      [&] {
        return cam.controller().snapshot().info.width == width / 2 && cam.preview().latestRaw().image.cols == width / 2;
      },
      30.0))
      << "the live frames did not shrink: " << w.lastError().toStdString();
  EXPECT_EQ(cam.preview().latestRaw().image.rows, height / 2);
  EXPECT_EQ(binning->currentText(), "2x2");

  toggle->click();
  ASSERT_EQ(test::waitForAutoExposure(w), "");
  std::printf("studio on the external fake: auto exposure converged after %llu frames at %.0f us (peak %.3f)\n",
              static_cast<unsigned long long>(cam.controller().snapshot().autoExposureReport.framesNeeded),
              cam.controller().snapshot().info.exposureUs, cam.controller().snapshot().autoExposureReport.peak);
  toggle->click();
  ASSERT_TRUE(test::waitFor([&] { return !cam.controller().snapshot().autoExposure; }, 10.0));

  cam.setRecordFolder(QString::fromStdString(scratch));
  cam.setRecordName("ext");
  cam.setRecordFrames(3);
  cam.setRecordTakes(2, 0.5);
  QSignalSpy finished(&cam, &CameraPage::recordingFinished);
  cam.startRecording();
  ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 90.0)) << w.lastError().toStdString();
  EXPECT_TRUE(finished.at(0).at(0).toBool()) << w.lastError().toStdString();
  for (int k = 1; k <= 2; ++k) {
    auto rec = capture::RecordingReader::open(scratch + "/ext-00" + std::to_string(k) + ".flrec");
    ASSERT_TRUE(rec.ok()) << rec.error();
    EXPECT_EQ((*rec)->size(), 3u);
    EXPECT_EQ((*rec)->width(), width / 2);
    EXPECT_EQ((*rec)->info().binning, (capture::PixelFactor{2, 2}));
  }
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

}  // namespace
}  // namespace flame::gui
