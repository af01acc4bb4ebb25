// Studio camera page: the feature browser lists the GenICam features of the demo camera and of arv-fake-gv-camera-0.8
// in their categories, searches them, edits them live (read back), refuses bad values and read-only features.
#include <gtest/gtest.h>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QLineEdit>
#include <QMessageBox>
#include <QSignalSpy>
#include <QTest>
#include <QTreeWidget>

#include <cmath>
#include <iostream>
#include <tuple>

#include "StudioTestSupport.h"
#include "capture/CaptureSource.h"
#include "gui/CameraPage.h"
#include "gui/FeatureBrowser.h"
#include "gui/MainWindow.h"
#include "gui/PreviewWorker.h"
#include "gui/SourceController.h"
#include "support/GigeFakes.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

namespace flame::gui {
namespace {

std::string text(const QTreeWidgetItem* item, int column) { return item->text(column).toStdString(); }

// The names of the rows the tree shows (not hidden, under shown parents), depth first.
std::vector<std::string> shownNames(QTreeWidget* tree) {
  std::vector<std::string> names;
  std::function<void(QTreeWidgetItem*)> walk = [&](QTreeWidgetItem* item) {
    if (item->isHidden()) return;
    names.push_back(text(item, FeatureBrowser::Name));
    for (int i = 0; i < item->childCount(); ++i) walk(item->child(i));
  };
  for (int i = 0; i < tree->topLevelItemCount(); ++i) walk(tree->topLevelItem(i));
  return names;
}

QWidget* openEditor(FeatureBrowser& browser) { return browser.tree()->findChild<QWidget*>("featureEditor"); }

// Double-clicks the Value cell of `name`, as a user opening its editor would (once the last
// editor is gone: a closed one is deleted later).
void doubleClickValue(FeatureBrowser& browser, const QString& name) {
  ASSERT_TRUE(test::waitFor([&] { return openEditor(browser) == nullptr; }, 5.0)) << "an editor stayed open";
  QTreeWidget* tree = browser.tree();
  QTreeWidgetItem* item = browser.item(name);
  ASSERT_NE(item, nullptr) << name.toStdString();
  const QModelIndex index = tree->indexFromItem(item, FeatureBrowser::Value);
  tree->scrollTo(index);
  const QRect cell = tree->visualRect(index);
  ASSERT_TRUE(tree->viewport()->rect().contains(cell.center())) << name.toStdString() << ": value cell not on screen";
  // As the window system sends a double-click: press, release, double-click, release.
  QTest::mouseClick(tree->viewport(), Qt::LeftButton, {}, cell.center());
  QTest::mouseDClick(tree->viewport(), Qt::LeftButton, {}, cell.center());
  QTest::mouseRelease(tree->viewport(), Qt::LeftButton, {}, cell.center());
}

/// Types `value` into a numeric feature's spin box, opened by a double-click, and presses Enter.
void typeNumber(FeatureBrowser& browser, const char* name, const char* value) {
  doubleClickValue(browser, name);
  auto* spin = qobject_cast<QDoubleSpinBox*>(openEditor(browser));
  ASSERT_NE(spin, nullptr) << "double-clicking " << name << " opened no spin box";
  spin->selectAll();
  QTest::keyClicks(spin, value);
  QTest::keyClick(spin, Qt::Key_Return);
}

// The studio with the demo camera live on the Camera page, its feature tree filled (open()), or
// arv-fake-gv-camera-0.8 in a process of its own (openExternal()).
struct DemoPage {
  void open() {
    lock.emplace();
    const std::string scratch = test::scratchDir();
    const std::string replay = scratch + "/demo-source.flrec";
    test::writeSyntheticRecording(replay, 128, 128, 40, 40.0);
    show(QString::fromStdString("fake:demo?recording=" + replay));
  }
  void openExternal() {
    lock.emplace();
    fake.emplace(0);
    ASSERT_EQ(fake->waitUntilUp(), "");
    show("aravis:127.0.0.1");
  }
  void show(const QString& source) {
    uri = source;
    window = std::make_unique<MainWindow>();
    window->resize(1800, 1000);  // every column of the tree on screen
    window->show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(window.get()));
    cam().openSource(uri);
    ASSERT_TRUE(test::waitFor([&] { return cam().framesShown() >= 3 && browser().item("Width") != nullptr; }, 30.0))
        << "no frames or no features from " << uri.toStdString()
        << "; last error: " << window->lastError().toStdString();
  }
  CameraPage& cam() { return window->camera(); }
  FeatureBrowser& browser() { return cam().features(); }
  // The source's own tree, read on its control thread after the last change (not the browser's copy).
  std::optional<capture::Feature> sourceFeature(const std::string& name) {
    const FeatureTree tree = cam().controller().featureTree();
    const capture::Feature* f = capture::findFeature(tree.features, name);
    return f ? std::optional<capture::Feature>(*f) : std::nullopt;
  }

  std::optional<test::LoopbackLock> lock;
  std::optional<test::ExternalFake> fake;  // outlives the window that holds its camera
  QString uri;
  std::unique_ptr<MainWindow> window;
};

// The controller's answers to feature writes as the GUI thread sees them: each after the page's own
// handling of it (the value shown, the error reported), which was connected first.
class AnswerSpy {
 public:
  explicit AnswerSpy(DemoPage& page) {
    connection_ = QObject::connect(&page.cam().controller(), &SourceController::featureSet, page.window.get(),
                                   [this](const QString& name, bool ok, const QString& text) {
                                     answers_.push_back({name, ok, text});
                                   });
  }
  ~AnswerSpy() { QObject::disconnect(connection_); }
  int count() const { return static_cast<int>(answers_.size()); }
  QVariantList at(int i) const {
    const Answer& a = answers_.at(static_cast<std::size_t>(i));
    return {a.name, a.ok, a.text};
  }

 private:
  struct Answer {
    QString name;
    bool ok;
    QString text;
  };
  std::vector<Answer> answers_;
  QMetaObject::Connection connection_;
};

// Skips without the demo camera; otherwise opens it on a studio's Camera page as `page`.
#define OPEN_DEMO_PAGE(page)                                                                  \
  if (!test::haveDemoCamera()) GTEST_SKIP() << "the demo camera (fake:demo) is not built in"; \
  DemoPage page;                                                                              \
  page.open();                                                                                \
  if (HasFatalFailure()) return

TEST(FeatureBrowser, TheTreeListsTheDemoCamerasFeaturesInTheirCategories) {
  OPEN_DEMO_PAGE(page);
  QTreeWidget* tree = page.browser().tree();
  struct Expect {
    const char* name;
    const char* category;
    const char* access;
  };
  for (const Expect& e :
       {Expect{"Width", "ImageFormatControl", "RW"}, Expect{"SensorWidth", "ImageFormatControl", "RO"},
        Expect{"PixelFormat", "ImageFormatControl", "RW"}, Expect{"ExposureTimeAbs", "AcquisitionControl", "RW"},
        Expect{"TriggerMode", "AcquisitionControl", "RW"}, Expect{"TriggerSoftware", "AcquisitionControl", "WO"}}) {
    QTreeWidgetItem* item = page.browser().item(e.name);
    ASSERT_NE(item, nullptr) << e.name;
    ASSERT_NE(item->parent(), nullptr) << e.name << " is not under a category";
    EXPECT_EQ(text(item->parent(), FeatureBrowser::Name), e.category) << e.name;
    EXPECT_EQ(text(item, FeatureBrowser::Access), e.access) << e.name;
  }
  EXPECT_EQ(tree->topLevelItemCount(), 5) << "DeviceControl, ImageFormatControl, AcquisitionControl, "
                                             "TransportLayerControl, Debug";
  // Values, ranges and display names as the camera reports them.
  const SourceSnapshot s = page.cam().controller().snapshot();
  QTreeWidgetItem* width = page.browser().item("Width");
  EXPECT_EQ(text(width, FeatureBrowser::Value), std::to_string(s.info.width));
  EXPECT_EQ(text(width, FeatureBrowser::Range), "[1, 2048]");
  QTreeWidgetItem* format = page.browser().item("PixelFormat");
  EXPECT_EQ(text(format, FeatureBrowser::Value), s.info.pixelFormat);
  EXPECT_EQ(text(format, FeatureBrowser::DisplayName), "Pixel format");
  EXPECT_NE(text(format, FeatureBrowser::Range).find("Mono16"), std::string::npos)
      << text(format, FeatureBrowser::Range);
  EXPECT_EQ(text(page.browser().item("ExposureTimeAbs"), FeatureBrowser::Range), "[10, 10000000]");
  EXPECT_EQ(text(page.browser().item("TriggerMode"), FeatureBrowser::Value), "Off");

  // Another source: a replay has no features, and the tree empties, saying why.
  const std::string replay = test::scratchDir() + "/plain.flrec";
  test::writeSyntheticRecording(replay, 64, 48, 20, 40.0);
  page.cam().openSource(QString::fromStdString("replay:" + replay));
  ASSERT_TRUE(test::waitFor([&] { return page.browser().features().empty(); }, 30.0));
  EXPECT_EQ(tree->topLevelItemCount(), 0);
  EXPECT_NE(page.browser().note()->text().indexOf("no camera features"), -1)
      << page.browser().note()->text().toStdString();
  // And fills again when the camera comes back.
  page.cam().openSource(page.uri);
  ASSERT_TRUE(test::waitFor([&] { return page.browser().item("Width") != nullptr; }, 30.0))
      << page.window->lastError().toStdString();
}

TEST(FeatureBrowser, TypingInTheSearchBoxLeavesOnlyTheMatchesAndTheirCategories) {
  OPEN_DEMO_PAGE(page);
  QLineEdit* search = page.browser().search();
  QTest::keyClicks(search, "expos");
  std::vector<std::string> names = shownNames(page.browser().tree());
  EXPECT_EQ(names, (std::vector<std::string>{"AcquisitionControl", "ExposureTimeAbs"}));
  // Case does not matter, and a display name matches as well as a name: "Vendor Name" is
  // DeviceVendorName's display name only.
  search->clear();
  QTest::keyClicks(search, "VENDOR name");
  names = shownNames(page.browser().tree());
  EXPECT_EQ(names, (std::vector<std::string>{"DeviceControl", "DeviceVendorName"}));
  search->clear();
  QTest::keyClicks(search, "width");
  names = shownNames(page.browser().tree());
  EXPECT_EQ(names, (std::vector<std::string>{"ImageFormatControl", "SensorWidth", "Width"}));
  QTest::keyClicks(search, "xyz");
  EXPECT_TRUE(shownNames(page.browser().tree()).empty());
  // Cleared, everything is back.
  search->clear();
  EXPECT_EQ(shownNames(page.browser().tree()).size(), page.browser().features().size());
}

TEST(FeatureBrowser, EditingAWritableFeatureChangesTheCameraAndShowsTheValueReadBack) {
  OPEN_DEMO_PAGE(page);
  FeatureBrowser& b = page.browser();
  AnswerSpy answers(page);
  test::StallMeter stall;  // the camera's round trips happen on the control thread, never here
  // ExposureTimeAbs through its spin box: 10000 → 20000 µs.
  typeNumber(b, "ExposureTimeAbs", "20000");
  ASSERT_TRUE(test::waitFor([&] { return answers.count() >= 1; }, 30.0));
  EXPECT_TRUE(answers.at(0).at(1).toBool()) << answers.at(0).at(2).toString().toStdString();
  EXPECT_EQ(answers.at(0).at(2).toString().toStdString(), "20000");
  EXPECT_EQ(text(b.item("ExposureTimeAbs"), FeatureBrowser::Value), "20000");
  // Independently: the source's exposure (arv_camera's own read) and a new read of its tree.
  ASSERT_TRUE(test::waitFor([&] { return page.cam().controller().snapshot().info.exposureUs == 20000.0; }, 10.0))
      << page.cam().controller().snapshot().info.exposureUs;
  ASSERT_TRUE(test::waitFor([&] { return page.sourceFeature("ExposureTimeAbs")->value == "20000"; }, 10.0));

  // Width through its spin box: the live view's frames become 96 pixels wide.
  typeNumber(b, "Width", "96");
  ASSERT_TRUE(test::waitFor([&] { return answers.count() >= 2; }, 30.0));
  EXPECT_TRUE(answers.at(1).at(1).toBool()) << answers.at(1).at(2).toString().toStdString();
  EXPECT_EQ(text(b.item("Width"), FeatureBrowser::Value), "96");
  ASSERT_TRUE(
      test::waitFor([&] { return page.cam().preview().latestRaw().image.cols == 96 && page.cam().isLive(); }, 30.0))
      << "the live view's frames are " << page.cam().preview().latestRaw().image.cols << " wide";
  // PayloadSize (read-only) follows it when the tree is read again: 96 × 128 in Mono12p's 1.5 bytes.
  ASSERT_TRUE(test::waitFor([&] { return text(b.item("PayloadSize"), FeatureBrowser::Value) == "18432"; }, 10.0))
      << text(b.item("PayloadSize"), FeatureBrowser::Value);

  // PixelFormat through its combo box of entries.
  doubleClickValue(b, "PixelFormat");
  auto* combo = qobject_cast<QComboBox*>(openEditor(b));
  ASSERT_NE(combo, nullptr) << "double-clicking an enumeration opened no combo box";
  EXPECT_GE(combo->findText("Mono16"), 0);
  combo->setCurrentText("Mono16");
  QTest::keyClick(combo, Qt::Key_Return);
  ASSERT_TRUE(test::waitFor([&] { return answers.count() >= 3; }, 30.0));
  EXPECT_TRUE(answers.at(2).at(1).toBool()) << answers.at(2).at(2).toString().toStdString();
  EXPECT_EQ(text(b.item("PixelFormat"), FeatureBrowser::Value), "Mono16");
  ASSERT_TRUE(test::waitFor([&] { return page.cam().controller().snapshot().info.pixelFormat == "Mono16"; }, 10.0));
  ASSERT_TRUE(
      test::waitFor([&] { return page.cam().isLive() && page.cam().preview().latestRaw().image.cols == 96; }, 30.0));
  EXPECT_EQ(page.window->errorCount(), 0) << page.window->lastError().toStdString();
  std::cout << "longest event-loop stall over three feature writes (each pausing the live view): " << stall.describe()
            << "\n";
  ::testing::Test::RecordProperty("stall_ms", std::to_string(stall.worstMs()));
  EXPECT_LT(stall.worstMs(), test::kStallBoundMs);
}

TEST(FeatureBrowser, AnOutOfRangeValueIsRefusedNamingTheFeatureAndTheOldValueStays) {
  OPEN_DEMO_PAGE(page);
  FeatureBrowser& b = page.browser();
  const std::string before = text(b.item("ExposureTimeAbs"), FeatureBrowser::Value);
  ASSERT_FALSE(before.empty());
  AnswerSpy answers(page);
  typeNumber(b, "ExposureTimeAbs", "5");  // below the camera's 10 µs
  ASSERT_TRUE(test::waitFor([&] { return answers.count() >= 1; }, 30.0));
  EXPECT_FALSE(answers.at(0).at(1).toBool());
  ASSERT_GE(page.window->errorCount(), 1);
  const std::string error = page.window->lastError().toStdString();
  EXPECT_NE(error.find("ExposureTimeAbs: 5 is out of range [10, 10000000]"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << "not one line: " << error;
  EXPECT_EQ(text(b.item("ExposureTimeAbs"), FeatureBrowser::Value), before);
  EXPECT_EQ(page.sourceFeature("ExposureTimeAbs")->value, before);
  EXPECT_FALSE(b.item("ExposureTimeAbs")->font(FeatureBrowser::Value).italic()) << "still shown as pending";
  // The message box says it too; the user closes it and goes back to the tree.
  auto* box = page.window->findChild<QMessageBox*>();
  ASSERT_NE(box, nullptr);
  EXPECT_TRUE(box->isVisible());
  EXPECT_EQ(box->text().toStdString(), error);
  box->close();
  page.window->activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(page.window.get()));
  // An integer out of range too: Width 100000.
  typeNumber(b, "Width", "100000");
  ASSERT_TRUE(test::waitFor([&] { return answers.count() >= 2; }, 30.0));
  EXPECT_FALSE(answers.at(1).at(1).toBool());
  EXPECT_NE(page.window->lastError().toStdString().find("Width: 100000 is out of range [1, 2048]"), std::string::npos)
      << page.window->lastError().toStdString();
  EXPECT_EQ(text(b.item("Width"), FeatureBrowser::Value), "128");
  EXPECT_EQ(page.cam().controller().snapshot().info.width, 128);
  // The live view goes on.
  const uint64_t shown = page.cam().framesShown();
  ASSERT_TRUE(test::waitFor([&] { return page.cam().framesShown() > shown + 3; }, 30.0));
}

TEST(FeatureBrowser, AReadOnlyFeatureOpensNoEditorAndNothingIsEditableWhileRecording) {
  OPEN_DEMO_PAGE(page);
  FeatureBrowser& b = page.browser();
  for (const char* name : {"SensorWidth", "PayloadSize", "DeviceVendorName"}) {
    EXPECT_FALSE(b.item(name)->flags() & Qt::ItemIsEditable) << name;
    doubleClickValue(b, name);
    EXPECT_EQ(openEditor(b), nullptr) << name << " opened an editor";
  }
  // A writable one does, and Escape closes it without a write.
  AnswerSpy answers(page);
  doubleClickValue(b, "Width");
  QWidget* editor = openEditor(b);
  ASSERT_NE(editor, nullptr);
  QTest::keyClick(editor, Qt::Key_Escape);
  ASSERT_TRUE(test::waitFor([&] { return openEditor(b) == nullptr; }, 5.0));
  // While a recording runs nothing can be edited (a write would wait for its end).
  page.cam().setRecordFolder(QString::fromStdString(test::scratchDir()));
  page.cam().setRecordName("take");
  page.cam().setRecordFrames(0);
  page.cam().startRecording();
  ASSERT_TRUE(page.cam().isRecording()) << page.window->lastError().toStdString();
  EXPECT_FALSE(b.editable());
  EXPECT_FALSE(b.item("Width")->flags() & Qt::ItemIsEditable);
  doubleClickValue(b, "Width");
  EXPECT_EQ(openEditor(b), nullptr) << "an editor opened while recording";
  QSignalSpy finished(&page.cam(), &CameraPage::recordingFinished);
  page.cam().stopRecording();
  ASSERT_TRUE(test::waitFor([&] { return finished.count() > 0; }, 60.0));
  EXPECT_TRUE(b.editable());
  EXPECT_TRUE(b.item("Width")->flags() & Qt::ItemIsEditable);
  EXPECT_EQ(answers.count(), 0) << "a write was sent";
}

// The editors the demo camera has no feature for, on a tree of its own: a boolean is a check box
// (Space toggles it; a refusal puts it back), a command executes on double-click, a string is a
// line edit, a feature another one locks is greyed and opens nothing.
TEST(FeatureBrowser, ABooleanIsACheckBoxACommandExecutesAndALockedFeatureIsGreyed) {
  using capture::Feature;
  using capture::FeatureAccess;
  using capture::FeatureType;
  auto feature = [](const char* name, FeatureType type, int depth, const char* value) {
    Feature f;
    f.name = name;
    f.displayName = name;
    f.type = type;
    f.depth = depth;
    f.value = value;
    f.category = depth > 0 ? "ImageFormatControl" : "";
    f.access = type == FeatureType::Category  ? FeatureAccess::None
               : type == FeatureType::Command ? FeatureAccess::WriteOnly
                                              : FeatureAccess::ReadWrite;
    return f;
  };
  std::vector<Feature> tree = {feature("ImageFormatControl", FeatureType::Category, 0, ""),
                               feature("ReverseX", FeatureType::Boolean, 1, "false"),
                               feature("UserSetLoad", FeatureType::Command, 1, ""),
                               feature("DeviceUserID", FeatureType::String, 1, "bench"),
                               feature("BinningHorizontal", FeatureType::Integer, 1, "1")};
  tree.back().available = false;
  FeatureBrowser b;
  b.resize(900, 400);
  b.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&b));
  b.setFeatures(tree);
  QSignalSpy asked(&b, &FeatureBrowser::setRequested);
  QTreeWidget* t = b.tree();

  // Space on ReverseX's value toggles its check box: one request for true.
  QTreeWidgetItem* reverse = b.item("ReverseX");
  ASSERT_TRUE(reverse->flags() & Qt::ItemIsUserCheckable);
  EXPECT_EQ(reverse->checkState(FeatureBrowser::Value), Qt::Unchecked);
  t->setFocus();
  t->setCurrentIndex(t->indexFromItem(reverse, FeatureBrowser::Value));
  QTest::keyClick(t, Qt::Key_Space);
  ASSERT_EQ(asked.count(), 1);
  EXPECT_EQ(asked.at(0).at(0).toString().toStdString(), "ReverseX");
  EXPECT_EQ(asked.at(0).at(1).toString().toStdString(), "true");
  // Refused: unchecked again. Accepted the next time: checked, as read back.
  b.setResult("ReverseX", false, "bench: ReverseX cannot be set: the camera said no");
  EXPECT_EQ(reverse->checkState(FeatureBrowser::Value), Qt::Unchecked);
  QTest::keyClick(t, Qt::Key_Space);
  ASSERT_EQ(asked.count(), 2);
  b.setResult("ReverseX", true, "true");
  EXPECT_EQ(reverse->checkState(FeatureBrowser::Value), Qt::Checked);
  EXPECT_EQ(b.features()[1].value, "true");

  // A command executes on double-click; it has no editor.
  doubleClickValue(b, "UserSetLoad");
  ASSERT_EQ(asked.count(), 3);
  EXPECT_EQ(asked.at(2).at(0).toString().toStdString(), "UserSetLoad");
  EXPECT_EQ(asked.at(2).at(1).toString().toStdString(), "execute");
  EXPECT_EQ(openEditor(b), nullptr);

  // A string: a line edit with the value; Enter asks for the new text.
  doubleClickValue(b, "DeviceUserID");
  auto* line = qobject_cast<QLineEdit*>(openEditor(b));
  ASSERT_NE(line, nullptr);
  EXPECT_EQ(line->text().toStdString(), "bench");
  line->selectAll();
  QTest::keyClicks(line, "bench-2");
  QTest::keyClick(line, Qt::Key_Return);  // the delegate commits from the event loop
  ASSERT_TRUE(test::waitFor([&] { return asked.count() == 4; }, 5.0)) << asked.count();
  EXPECT_EQ(asked.at(3).at(1).toString().toStdString(), "bench-2");
  EXPECT_EQ(text(b.item("DeviceUserID"), FeatureBrowser::Value), "bench") << "shown before the source answered";
  ASSERT_TRUE(test::waitFor([&] { return openEditor(b) == nullptr; }, 5.0)) << "the editor stayed open";

  // Locked by another feature: greyed, "(locked)", no editor, no request.
  QTreeWidgetItem* locked = b.item("BinningHorizontal");
  EXPECT_FALSE(locked->flags() & Qt::ItemIsEnabled);
  EXPECT_EQ(text(locked, FeatureBrowser::Access), "RW (locked)");
  doubleClickValue(b, "BinningHorizontal");
  EXPECT_EQ(openEditor(b), nullptr);
  EXPECT_EQ(asked.count(), 4);
}

// The same browser on arv-fake-gv-camera-0.8, over GVCP from another process: its tree, a write
// read back (and seen in the live view's frames), an out-of-range write refused with its one line
// while the old value stays, and a read-only feature with no editor.
TEST(FeatureBrowser, OnTheExternalFakeCameraTheTreeListsEditsReadsBackAndRefuses) {
  if (!test::haveProgram(test::kFakeTool)) GTEST_SKIP() << test::kFakeTool << " not installed";
  DemoPage page;
  page.openExternal();
  if (HasFatalFailure()) return;
  FeatureBrowser& b = page.browser();
  for (const auto& [name, category, access] :
       {std::tuple{"Width", "ImageFormatControl", "RW"}, std::tuple{"SensorWidth", "ImageFormatControl", "RO"},
        std::tuple{"ExposureTimeAbs", "AcquisitionControl", "RW"},
        std::tuple{"PayloadSize", "TransportLayerControl", "RO"}}) {
    QTreeWidgetItem* item = b.item(name);
    ASSERT_NE(item, nullptr) << name;
    ASSERT_NE(item->parent(), nullptr) << name;
    EXPECT_EQ(text(item->parent(), FeatureBrowser::Name), category) << name;
    EXPECT_EQ(text(item, FeatureBrowser::Access), access) << name;
  }
  const int width = page.cam().controller().snapshot().info.width;
  EXPECT_EQ(text(b.item("Width"), FeatureBrowser::Value), std::to_string(width));
  EXPECT_EQ(text(b.item("Width"), FeatureBrowser::Range), "[1, 2048]");

  AnswerSpy answers(page);
  typeNumber(b, "Width", "160");
  ASSERT_TRUE(test::waitFor([&] { return answers.count() >= 1; }, 30.0));
  EXPECT_TRUE(answers.at(0).at(1).toBool()) << answers.at(0).at(2).toString().toStdString();
  EXPECT_EQ(text(b.item("Width"), FeatureBrowser::Value), "160");
  ASSERT_TRUE(test::waitFor([&] { return page.sourceFeature("Width")->value == "160"; }, 10.0));
  ASSERT_TRUE(
      test::waitFor([&] { return page.cam().preview().latestRaw().image.cols == 160 && page.cam().isLive(); }, 30.0))
      << "the live view's frames are " << page.cam().preview().latestRaw().image.cols << " wide";

  typeNumber(b, "Width", "100000");
  ASSERT_TRUE(test::waitFor([&] { return answers.count() >= 2; }, 30.0));
  EXPECT_FALSE(answers.at(1).at(1).toBool());
  const std::string error = page.window->lastError().toStdString();
  EXPECT_NE(error.find("Width: 100000 is out of range [1, 2048]"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << "not one line: " << error;
  EXPECT_EQ(text(b.item("Width"), FeatureBrowser::Value), "160");
  if (auto* box = page.window->findChild<QMessageBox*>()) box->close();
  page.window->activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(page.window.get()));

  EXPECT_FALSE(b.item("SensorWidth")->flags() & Qt::ItemIsEditable);
  doubleClickValue(b, "SensorWidth");
  EXPECT_EQ(openEditor(b), nullptr) << "a read-only feature opened an editor";
}

}  // namespace
}  // namespace flame::gui
